"""Success rate of a scenario over many seeds: arrivals, contacts, core entries, margins.

    python benchmarks/two_groups_rate.py [--seeds 100] [override ...]

A run succeeds when every vehicle arrives, no two vehicles are ever closer than two radii and
no vehicle enters an obstacle's core. Overrides are Hydra overrides, e.g. planner.n_directions=36.
"""

from __future__ import annotations

import argparse
import time

from troop.app.configs import compose_config
from troop.core.judge import run_seeds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100, help="seeds 0..SEEDS-1")
    parser.add_argument("overrides", nargs="*", default=["scenario=two_groups"])
    args = parser.parse_args()
    config = compose_config(*args.overrides)
    started = time.perf_counter()
    verdicts = run_seeds(config, range(args.seeds))
    seconds = time.perf_counter() - started
    n = len(verdicts)
    print(f"{' '.join(args.overrides)}: seeds 0..{n - 1} in {seconds:.1f} s")
    print(f"  success            {sum(v.success for v in verdicts)} of {n}")
    print(f"  all arrived        {sum(v.arrived for v in verdicts)} of {n}")
    print(f"  runs with contacts {sum(v.contacts > 0 for v in verdicts)} of {n}")
    print(f"  runs entering core {sum(v.core_entries > 0 for v in verdicts)} of {n}")
    print(f"  smallest separation   {min(v.min_separation for v in verdicts):.3f}")
    print(f"  smallest clearance    {min(v.min_core_clearance for v in verdicts):.3f} widths")
    failed = [i for i, v in enumerate(verdicts) if not v.success]
    if failed:
        print(f"  failed seeds: {failed}")


if __name__ == "__main__":
    main()
