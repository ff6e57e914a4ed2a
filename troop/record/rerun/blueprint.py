"""The default blueprint: the map large on the left (and what the troop knows of it beside it,
when sensing is on); cost bar charts, chosen terms, separation and events beside them."""

from __future__ import annotations

import numpy as np
import rerun.blueprint as rrb

from troop.log_contract import TERMS
from troop.record.recorder import RunHeader
from troop.record.rerun.decision import decision

BLUEPRINT_VEHICLES = 8  # the default blueprint has cost views for at most this many vehicles
KNOWN = [  # the known map's view: what the troop knows, its vehicles and what they sense
    "/known/**",
    "/world/bounds",
    "/world/goals/**",
    "/world/vehicles/**",
    "/world/trails",
    "/world/sensing/**",
]


def blueprint(header: RunHeader) -> rrb.Blueprint:
    """The map large on the left; cost bar charts, chosen terms, separation and events beside it."""
    scenario, cost_vehicles = header.scenario, header.cost_vehicles
    trails = ["/world/trails"]
    if scenario.world.moving:
        trails.append("/world/obstacles/trails")
    maps: list[rrb.View] = [
        map_view(header, "Troop on the obstacle map M_p", ["/world/**"], trails)
    ]
    if not header.sensing.full:
        maps.append(
            map_view(header, "What the troop knows: M_p of the sensed obstacles", KNOWN, trails)
        )
    shown = [int(i) for i in cost_vehicles[:BLUEPRINT_VEHICLES]]
    plots: list[rrb.Container | rrb.View] = []
    shares: list[float] = []
    if shown:
        plots.append(rrb.Tabs(*[cost_bars(header, i) for i in shown]))
        plots.append(
            rrb.Tabs(
                *[
                    rrb.TimeSeriesView(
                        name=f"Vehicle {i}: {chosen_name(header)}", origin=f"/chosen/{i}"
                    )
                    for i in shown
                ]
            )
        )
        shares += [2.0, 1.2]
    if scenario.n_vehicles > 1:
        plots.append(rrb.TimeSeriesView(name="Smallest separation", origin="/separation"))
        shares.append(1.0)
    plots.append(
        rrb.Horizontal(
            rrb.TextLogView(
                name="Arrivals",
                origin="/events",
                columns=rrb.TextLogColumns(
                    timeline_columns=[rrb.encodings.TimelineColumn("step")],
                    text_log_columns=["body"],
                ),
            ),
            rrb.TextDocumentView(name="Run", origin="/run"),
        )
    )
    shares.append(0.8)
    return rrb.Blueprint(
        rrb.Horizontal(
            *maps, rrb.Vertical(*plots, row_shares=shares), column_shares=[3] * len(maps) + [2]
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline="step", play_state="playing"),
    )


def map_view(header: RunHeader, name: str, contents: list[str], trails: list[str]) -> rrb.View:
    """A 2-D view of the workspace (y up: /world and /known flip it), trails from the start to
    the cursor."""
    lower, upper = header.scenario.world.workspace.lower, header.scenario.world.workspace.upper
    margin = 0.03 * float(np.max(upper - lower))
    since_start = rrb.VisibleTimeRanges(
        timeline="step",
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(seq=0),
    )
    return rrb.Spatial2DView(
        name=name,
        origin="/",
        contents=contents if len(contents) > 1 else contents[0],
        visual_bounds=rrb.VisualBounds2D(
            x_range=[lower[0] - margin, upper[0] + margin],
            y_range=[-upper[1] - margin, -lower[1] + margin],
        ),
        overrides={trail: since_start for trail in trails},
    )


def cost_bars(header: RunHeader, vehicle: int) -> rrb.Grid:
    """Vehicle i's four weighted terms over the contour (or the decision's entries, named in
    each chart's title) at the cursor's step, one chart each."""
    found = decision(header)
    entries = "" if found is None else f" ({', '.join(found['entries'])})"
    return rrb.Grid(
        *[
            rrb.BarChartView(name=f"{term}{entries}", origin=f"/costs/{vehicle}/{term}")
            for term in TERMS
        ],
        grid_columns=2,
        name=f"Vehicle {vehicle}: costs at the step",
    )


def chosen_name(header: RunHeader) -> str:
    """What the /chosen lines are (`decision.chosen_values`)."""
    found = decision(header)
    if found is None:
        return "chosen direction"
    return "potential U per term" if found["kind"] == "potential" else "speed per term"
