"""Success rate of a scenario over many seeds: arrivals, contacts, core entries, margins.

    python benchmarks/scenario_rates.py [--seeds 100] [--first 0] [override ...]
    python benchmarks/scenario_rates.py --curve sensing.range=1,2,4,8 scenario=unknown
    python benchmarks/scenario_rates.py --curve 'scenario.obstacles.speed_range=[0,0.01],[0,0.05]'

A run succeeds when every vehicle arrives, no two vehicles are ever closer than two radii and
no vehicle enters an obstacle's core (troop.core.judge: in memory, no files). Overrides are Hydra
overrides, e.g. planner.n_directions=36. `--curve KEY=V1,V2,...` (Hydra's sweep syntax) runs the
seeds once per value and prints one table row per value; "parked" counts the runs in which a
vehicle already at its goal (where it holds still) was inside a core.
"""

from __future__ import annotations

import argparse
import time

from hydra.core.override_parser.overrides_parser import OverridesParser

from troop.app.configs import compose_config
from troop.core.judge import Verdict, run_seeds


def run(overrides: list[str], seeds: range) -> tuple[list[Verdict], float]:
    """The verdicts of `seeds` under the config of `overrides` and the seconds they took."""
    config = compose_config(*overrides)
    started = time.perf_counter()
    verdicts = run_seeds(config, seeds)
    return verdicts, time.perf_counter() - started


def failed_seeds(verdicts: list[Verdict], seeds: range) -> list[int]:
    return [seed for seed, v in zip(seeds, verdicts, strict=True) if not v.success]


def listed(seeds: list[int], at_most: int = 10) -> str:
    """The first `at_most` seeds, and how many more."""
    more = f" and {len(seeds) - at_most} more" if len(seeds) > at_most else ""
    return " ".join(map(str, seeds[:at_most])) + more


def report(overrides: list[str], seeds: range) -> None:
    """The figures of one setting, one per line."""
    verdicts, seconds = run(overrides, seeds)
    n = len(verdicts)
    print(f"{' '.join(overrides)}: seeds {seeds.start}..{seeds.stop - 1} in {seconds:.1f} s")
    print(f"  success            {sum(v.success for v in verdicts)} of {n}")
    print(f"  all arrived        {sum(v.arrived for v in verdicts)} of {n}")
    print(f"  runs with contacts {sum(v.contacts > 0 for v in verdicts)} of {n}")
    print(f"  runs entering core {sum(v.core_entries > 0 for v in verdicts)} of {n}")
    print(f"  smallest separation   {min(v.min_separation for v in verdicts):.3f}")
    print(f"  smallest clearance    {min(v.min_core_clearance for v in verdicts):.3f} widths")
    failed = failed_seeds(verdicts, seeds)
    if failed:
        print(f"  failed seeds: {failed}")


def curve(sweep: str, overrides: list[str], seeds: range) -> None:
    """One row per value of the sweep override `sweep` (KEY=V1,V2,...): success against it."""
    parsed = OverridesParser.create().parse_override(sweep)
    key = parsed.get_key_element()
    if parsed.is_sweep_override():
        values = list(parsed.sweep_string_iterator())
    else:
        values = [parsed.get_value_element_as_str()]
    n = len(seeds)
    print(f"{' '.join(overrides)}: seeds {seeds.start}..{seeds.stop - 1}")
    print(
        f"| {key} | success | not all arrived | entering a core (of them parked) | contacts "
        "| failed seeds |"
    )
    print("|---|---|---|---|---|---|")
    for value in values:
        verdicts, _ = run([*overrides, f"{key}={value}"], seeds)
        parked = sum(v.parked_core_entries > 0 for v in verdicts)
        print(
            f"| {value} | {sum(v.success for v in verdicts)} of {n} "
            f"| {sum(not v.arrived for v in verdicts)} "
            f"| {sum(v.core_entries > 0 for v in verdicts)} ({parked}) "
            f"| {sum(v.contacts > 0 for v in verdicts)} "
            f"| {listed(failed_seeds(verdicts, seeds))} |",
            flush=True,
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=100, help="how many seeds")
    parser.add_argument("--first", type=int, default=0, help="the first seed")
    parser.add_argument("--curve", metavar="KEY=V1,V2,...", help="one row per value")
    parser.add_argument("overrides", nargs="*", default=["scenario=two_groups"])
    args = parser.parse_args()
    seeds = range(args.first, args.first + args.seeds)
    if args.curve:
        curve(args.curve, args.overrides, seeds)
    else:
        report(args.overrides, seeds)


if __name__ == "__main__":
    main()
