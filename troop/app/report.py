"""What a run says when it ends: its summary lines and its timing sidecar."""

from __future__ import annotations

from pathlib import Path

from troop.atomic import write_json
from troop.core.loop import RunTally
from troop.record.recorder import RunOutcome


def write_timing(path: Path, tally: RunTally) -> None:
    """Wall-clock planner time per step: a sidecar, so run.mcap stays byte-identical."""
    seconds = tally.planner_seconds
    data = {
        "steps": tally.steps,
        "planner_seconds_total": sum(seconds),
        "planner_ms_per_step": 1e3 * sum(seconds) / max(len(seconds), 1),
        "planner_seconds": seconds,
    }
    write_json(path, data)


NOT_JUDGED = "no goal tolerance: arrival not judged"  # scenario.goal_tolerance=null (passino)


def describe_line(tally: RunTally, judged: bool = True) -> str:
    """The summary in one line, for a sweep's jobs (`judged`: the scenario has a goal tolerance)."""
    arrivals = tally.arrival_step
    if not judged:
        return f"{tally.steps} steps, {NOT_JUDGED}"
    return f"{int((arrivals >= 0).sum())}/{len(arrivals)} arrived in {tally.steps} steps"


def describe(tally: RunTally, outcome: RunOutcome, judged: bool = True) -> str:
    """A short summary: steps, who arrived when (`judged`: the scenario has a goal tolerance),
    the smallest separation."""
    arrivals = tally.arrival_step
    arrived = int((arrivals >= 0).sum())
    lines = [
        f"steps: {tally.steps} ({outcome.reason})",
        f"arrived: {arrived} of {len(arrivals)} vehicles" if judged else f"arrived: {NOT_JUDGED}",
    ]
    if len(arrivals) <= 20 and judged:
        lines += [
            f"  vehicle {i}: " + (f"step {a}" if a >= 0 else "did not arrive")
            for i, a in enumerate(arrivals.tolist())
        ]
    if len(arrivals) > 1:
        lines.append(f"smallest separation: {tally.min_separation:.3f}")
    return "\n".join(lines)
