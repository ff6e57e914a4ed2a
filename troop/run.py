"""`python -m troop.run`: compose a scenario with Hydra, run it, log it to the run folder.

python -m troop.run scenario=two_groups seed=3
python -m troop.run -m seed='range(0,50)' planner.n_directions=36,72
"""

from __future__ import annotations

import importlib.util
import json
import logging
import os
import sys
from pathlib import Path
from typing import Any

import hydra
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from troop.config import Config
from troop.errors import UserError
from troop.record.mcap_log import McapRecorder
from troop.recorder import Recorders
from troop.scenario import build_scenario
from troop.seeding import stream
from troop.simulation import RunSummary, simulate
from troop.validate import validate

log = logging.getLogger("troop")
ConfigStore.instance().store(name="troop_schema", node=Config)
RUN_FILES = ("run.mcap",)


def config_path() -> str:
    """The shipped configs: the installed package's, else the checkout's `conf/`."""
    if importlib.util.find_spec("troop.conf") is not None:
        return "pkg://troop.conf"
    return str(Path(__file__).resolve().parent.parent / "conf")


class RefuseUsedRunFolder(Callback):
    """Stop before Hydra writes anything into a folder that already holds a run."""

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        folder = Path(config.hydra.run.dir)
        used = [name for name in RUN_FILES if (folder / name).exists()]
        if used:
            fail(f"run folder {folder} already holds {used[0]}; choose another hydra.run.dir")


def fail(message: str, code: int = 2) -> None:
    print(f"troop: error: {message}", file=sys.stderr)
    sys.exit(code)


def run(cfg: DictConfig, out_dir: Path) -> RunSummary:
    """Run the composed config `cfg` (without Hydra's own section), writing into `out_dir`."""
    config: Config = OmegaConf.to_object(cfg)
    validate(config)
    scenario = build_scenario(config.scenario, config.seed)
    resolved = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    recorders = []
    if config.record.mcap:
        path = out_dir / "run.mcap"
        if path.exists():
            raise UserError(f"{path} exists already; a run folder is never overwritten")
        recorders.append(McapRecorder(path, scenario, resolved))
    summary = simulate(
        scenario, config.planner, stream(config.seed, "perturbation"), Recorders(recorders)
    )
    write_timing(out_dir / "timing.json", summary)
    log.info(describe(summary))
    return summary


def write_timing(path: Path, summary: RunSummary) -> None:
    """Wall-clock planner time per step: a sidecar, so run.mcap stays byte-identical."""
    seconds = summary.planner_seconds
    data = {
        "steps": summary.steps,
        "planner_seconds_total": sum(seconds),
        "planner_ms_per_step": 1e3 * sum(seconds) / max(len(seconds), 1),
        "planner_seconds": seconds,
    }
    partial = path.with_suffix(".json.part")
    partial.write_text(json.dumps(data))
    os.replace(partial, path)


def describe(summary: RunSummary) -> str:
    """A short summary: steps, who arrived when, the smallest separation."""
    arrivals = summary.arrival_step
    arrived = int((arrivals >= 0).sum())
    lines = [
        f"steps: {summary.steps} ({summary.outcome.reason})",
        f"arrived: {arrived} of {len(arrivals)} vehicles",
    ]
    if len(arrivals) <= 20:
        lines += [
            f"  vehicle {i}: " + (f"step {a}" if a >= 0 else "did not arrive")
            for i, a in enumerate(arrivals.tolist())
        ]
    lines.append(f"smallest separation: {summary.min_separation:.3f}")
    return "\n".join(lines)


@hydra.main(version_base="1.3", config_path=config_path(), config_name="config")
def main(cfg: DictConfig) -> None:
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        run(cfg, out_dir)
    except UserError as error:
        fail(str(error))
    except KeyboardInterrupt:
        fail(f"interrupted; {out_dir / 'run.mcap'} is finished and marked incomplete", 130)


if __name__ == "__main__":
    main()
