"""The `crossing` layout (scenario=crowd): groups start in columns along the bottom and swap
columns on the way to their goal areas along the top, so that neighbouring flows cross.

Geometry (s: start spacing, s_g: goal spacing, n = ceil(m / g) vehicles per group):
  each group's block is c = ceil(sqrt(n)) slots wide and ceil(n / c) deep, at s (starts) or s_g
  (goal area); a column is c * max(s, s_g) wide, g columns side by side;
  bottom to top: a margin s, the start band, a crossing band a block deep (where random
  obstacles fall unless scenario.obstacles.region says otherwise), the goal band, a margin s.
Group i starts in column i and parks in column `partner(i)` (i xor 1; an odd g rotates its last
three): every pair of neighbouring groups crosses. Within its goal area a group's slots are
dealt in order of expected arrival, distance / lambda_i: the first c to arrive take the top row
(the farthest from the start), the next c the row below, and so on, so that later vehicles reach
their slots without passing parked ones; within a row, left to right in the order of their
starts' x, so that vehicles of one row never cross each other's paths.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from troop.config.schema import LayoutConfig
from troop.core.world import Workspace


@dataclass(frozen=True)
class Blocks:
    """The layout's dimensions, from its config alone (no arrays: the budget reads it)."""

    per_group: int  # n
    cols: int  # c: slots across a block
    rows: int  # slots deep
    column: float  # width of a group's column
    start_depth: float  # depth of the start band
    goal_depth: float  # depth of the goal band
    gap: float  # depth of the crossing band
    groups: int  # g

    @property
    def width(self) -> float:
        return self.groups * self.column

    @property
    def height(self) -> float:
        return self.start_depth + self.gap + self.goal_depth + 2 * self.margin

    @property
    def margin(self) -> float:
        return self.start_depth / self.rows  # one start spacing

    def longest(self) -> float:
        """An upper bound on any vehicle's start-to-target distance: the diagonal between the
        far corners of a start block and its goal block (columns at most two apart)."""
        dx = (2 + 1) * self.column
        return math.hypot(dx, self.height)


def crossing_band(b: Blocks) -> Workspace:
    """The box between the start band and the goal band, the workspace's full width."""
    bottom = -b.height / 2 + b.margin + b.start_depth
    return Workspace(np.array([-b.width / 2, bottom]), np.array([b.width / 2, bottom + b.gap]))


def blocks(layout: LayoutConfig) -> Blocks:
    m, g, s = layout.n_vehicles, layout.n_groups, layout.spacing
    s_goal = s if layout.goal_spacing is None else layout.goal_spacing
    per_group = math.ceil(m / g)
    cols = math.ceil(math.sqrt(per_group))
    rows = math.ceil(per_group / cols)
    depth = max(rows * s, rows * s_goal)
    return Blocks(
        per_group=per_group,
        cols=cols,
        rows=rows,
        column=cols * max(s, s_goal),
        start_depth=rows * s,
        goal_depth=rows * s_goal,
        gap=depth,
        groups=g,
    )


def partner(g: int) -> np.ndarray:
    """(g,) the column each group parks in: neighbours swap (i xor 1); with an odd g the last
    three rotate (g - 3 -> g - 2 -> g - 1 -> g - 3); a single group keeps its column."""
    column = np.arange(g) ^ 1
    if g % 2:
        column[-1] = g - 1
        if g >= 3:
            column[-3:] = [g - 2, g - 1, g - 3]
    return column


def grid(cols: int, rows: int, spacing: float) -> np.ndarray:
    """(cols * rows, 2) slots `spacing` apart, centred on x = 0, rows upward from y = 0."""
    x = (np.arange(cols) - (cols - 1) / 2) * spacing
    y = np.arange(rows) * spacing
    return np.stack(np.meshgrid(x, y), -1).reshape(-1, 2)


def crossing_layout(
    layout: LayoutConfig, steps: np.ndarray, rng: np.random.Generator
) -> tuple[Workspace, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(m,) steps lambda_i -> (workspace, starts, goals (area centres), vehicle_goal, targets).

    Vehicle i belongs to group i % g, starts in a slot of its group's start block drawn by
    `rng` and parks in the goal slot its expected arrival deals it.
    """
    b = blocks(layout)
    m, g, s = layout.n_vehicles, layout.n_groups, layout.spacing
    s_goal = s if layout.goal_spacing is None else layout.goal_spacing
    lower = -np.array([b.width, b.height]) / 2
    workspace = Workspace(lower, -lower)
    group = np.arange(m) % g
    centres_x = lower[0] + (np.arange(g) + 0.5) * b.column
    start_y = lower[1] + b.margin + s / 2
    goal_y = start_y - s / 2 + b.start_depth + b.gap + s_goal / 2
    starts = np.empty((m, 2))
    targets = np.empty((m, 2))
    start_slots = grid(b.cols, b.rows, s)
    goal_slots = grid(b.cols, b.rows, s_goal)
    top_first = np.lexsort((goal_slots[:, 0], -goal_slots[:, 1]))  # rows from the top, left first
    goals = np.stack([centres_x[partner(g)], np.full(g, goal_y + goal_slots[:, 1].mean())], 1)
    for i in range(g):  # a loop over groups, never over vehicles
        members = np.flatnonzero(group == i)
        drawn = rng.permutation(len(start_slots))[: len(members)]
        starts[members] = start_slots[drawn] + np.array([centres_x[i], start_y])
        eta = np.linalg.norm(goals[i] - starts[members], axis=1) / steps[members]
        row = np.empty(len(members), dtype=np.intp)
        row[np.argsort(eta, kind="stable")] = np.arange(len(members)) // b.cols  # 0: top row
        dealt = members[np.lexsort((starts[members, 0], row))]
        targets[dealt] = goal_slots[top_first[: len(members)]] + np.array([goals[i, 0], goal_y])
    return workspace, starts, goals, group, targets
