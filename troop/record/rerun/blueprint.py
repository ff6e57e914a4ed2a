"""The default blueprint: the map large on the left (and what the troop knows of it beside it,
when sensing is on; an aerial run's 3-D view and its top view side by side); cost bar charts,
chosen terms, separation and events beside them."""

from __future__ import annotations

import numpy as np
import rerun.blueprint as rrb

from troop.log_contract import TERMS
from troop.record.recorder import RunHeader
from troop.record.rerun.decision import cost_axis, decision
from troop.record.rerun.drawing import PLANE, SPACE, Drawing

BLUEPRINT_VEHICLES = 8  # the default blueprint has cost views for at most this many vehicles
MAP_NAME = "Troop on the obstacle map M_p"
SPACE_NAME = "Troop in 3-D"
EYE = np.array([-1.7, -1.0, 1.0])  # the 3-D view's eye: off the workspace's centre, in
# multiples of its longest side (beside the low-x side, a little before the low-y one, above)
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
    trails = trail_entities(header, PLANE)
    maps = map_views(header)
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


def trail_entities(header: RunHeader, drawing: Drawing) -> list[str]:
    """The trails of a drawing: the vehicles', and the moving obstacles'."""
    trails = [drawing.entity("trails")]
    if header.scenario.world.moving:
        trails.append(drawing.entity("obstacles/trails"))
    return trails


def map_views(header: RunHeader) -> list[rrb.View]:
    """The troop on the map; in 3-D the 3-D view, and beside it the top view: the x-y
    projection on the map's slice at z = ObstacleMap.height."""
    trails = trail_entities(header, PLANE)
    if header.scenario.dims == 2:
        return [map_view(header, MAP_NAME, ["/world/**"], trails)]
    top = f"Top view (x-y) on the slice of M_p at z = {header.obstacle_map.height:g}"
    return [space_view(header), map_view(header, top, ["/world/**"], trails)]


def since_start() -> rrb.VisibleTimeRanges:
    """Trails drawn from the start to the cursor."""
    return rrb.VisibleTimeRanges(
        timeline="step",
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(seq=0),
    )


def space_view(header: RunHeader) -> rrb.View:
    """The 3-D view of /space (z up), trails from the start to the cursor, its eye `EYE` off
    the workspace's centre."""
    lower, upper = header.scenario.world.workspace.lower, header.scenario.world.workspace.upper
    centre = (lower + upper) / 2.0
    eye = centre + EYE * float(np.max(upper - lower))
    return rrb.Spatial3DView(
        name=SPACE_NAME,
        origin=SPACE.root,
        contents=f"{SPACE.root}/**",
        overrides={trail: since_start() for trail in trail_entities(header, SPACE)},
        eye_controls=rrb.EyeControls3D(
            kind="Orbital", position=eye, look_target=centre, eye_up=[0.0, 0.0, 1.0]
        ),
    )


def map_view(header: RunHeader, name: str, contents: list[str], trails: list[str]) -> rrb.View:
    """A 2-D view of the workspace (y up: /world and /known flip it; the x-y projection of a
    3-D one), trails from the start to the cursor."""
    lower, upper = header.scenario.world.workspace.lower, header.scenario.world.workspace.upper
    margin = 0.03 * float(np.max(upper[:2] - lower[:2]))
    return rrb.Spatial2DView(
        name=name,
        origin="/",
        contents=contents if len(contents) > 1 else contents[0],
        visual_bounds=rrb.VisualBounds2D(
            x_range=[lower[0] - margin, upper[0] + margin],
            y_range=[-upper[1] - margin, -lower[1] + margin],
        ),
        overrides={trail: since_start() for trail in trails},
    )


def cost_bars(header: RunHeader, vehicle: int) -> rrb.Grid:
    """Vehicle i's four weighted terms over the contour (or the decision's entries; either
    named in each chart's title unless they are theta_m) at the cursor's step, one chart each."""
    axis = cost_axis(header)[1]
    return rrb.Grid(
        *[
            rrb.BarChartView(name=f"{term}{axis}", origin=f"/costs/{vehicle}/{term}")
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
