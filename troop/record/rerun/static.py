"""The static content of the recording, logged once at the start: the world (map, bounds,
obstacles, goals) in each drawing (`drawing`: the plane, or 3-D and its top view), the styles
of what is sent per step, and the run's status."""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr

from troop.core.world import Obstacles
from troop.log_contract import COMPLETE, INCOMPLETE, STATUS_FIELDS, TERMS
from troop.record.recorder import RunHeader, RunOutcome
from troop.record.rerun.decision import ARROWS, cost_axis, decision
from troop.record.rerun.drawing import Drawing, drawings
from troop.record.rerun.style import (
    MAP_COLORMAP,
    SMALL_TROOP,
    TERM_COLOURS,
    group_colours,
    status_text,
)


def log_world(stream: rr.RecordingStream, header: RunHeader) -> None:
    """Per drawing (`drawing`) its frame, the bounds and goals, the obstacles of a static world
    (moving ones are `moving`'s, per step); in the plane (the top view in 3-D) the map M_p."""
    for drawing in drawings(header):
        log_drawing(stream, header, drawing)


def log_drawing(stream: rr.RecordingStream, header: RunHeader, drawing: Drawing) -> None:
    """One drawing's static world: the flip of /world or z up at /space, the map (2-D), the
    bounds, the static obstacles and the goals."""
    workspace, static = header.scenario.world.workspace, not header.scenario.world.moving
    stream.log(drawing.root, drawing.frame, static=True)
    if static and drawing.dims == 2:
        log_map(stream, header)
    lower, upper = drawing.at(workspace.lower), drawing.at(workspace.upper)
    stream.log(
        drawing.entity("bounds"),
        drawing.boxes(mins=lower, sizes=upper - lower, colors=(220, 220, 220), **drawing.outlined),
        static=True,
    )
    if static:
        log_obstacles(stream, header, drawing)
    log_goals(stream, header, drawing)


def log_map(stream: rr.RecordingStream, header: RunHeader) -> None:
    """M_p as a colour-mapped depth image in world units (in 3-D the slice at z =
    `ObstacleMap.height`)."""
    grid = header.obstacle_map
    field = grid.values  # row 0 at the lowest y, like the image's pixel row 0
    top = max(float(field.max()), 1e-6)
    stream.log(
        "/world/map",
        rr.DepthImage(
            field, meter=1.0, colormap=MAP_COLORMAP, depth_range=[0.0, top], draw_order=-10.0
        ),
        rr.Transform3D(translation=[*grid.lower, 0.0], scale=[*grid.cell_size, 1.0]),
        static=True,
    )


def log_obstacles(stream: rr.RecordingStream, header: RunHeader, drawing: Drawing) -> None:
    """Centres labelled with c_i and v_i, their width and core circles (spheres in 3-D)."""
    o, log = header.scenario.world.obstacles, stream.log
    centres = drawing.at(o.centres)
    log(
        drawing.entity("obstacles"),
        drawing.points(
            centres,
            radii=-2.0,
            colors=(255, 255, 255),
            labels=obstacle_labels(o),
            **drawing.quiet,
        ),
        static=True,
    )
    for name, half, style in obstacle_rings(o, header.scenario.core_radius, drawing):
        log(
            drawing.entity(f"obstacles/{name}"),
            drawing.rings(centers=centres, half_sizes=half, line_radii=-1.0, **style),
            static=True,
        )


def obstacle_labels(obstacles: Obstacles) -> list[str]:
    """c_i and v_i of each obstacle."""
    pairs = zip(obstacles.weights, obstacles.widths, strict=True)
    return [f"c={c:.1f} v={v:.1f}" for c, v in pairs]


def obstacle_rings(
    obstacles: Obstacles, core_radius: float, drawing: Drawing
) -> list[tuple[str, np.ndarray, dict[str, Any]]]:
    """The width (v_i) and core (core_radius v_i) circles, or spheres: name, (n, dims) half
    sizes, their style (the colour; in 3-D filled, the width sphere translucent and the core
    more opaque)."""
    rings = (("width", 1.0, (180, 180, 180), 40), ("core", core_radius, (255, 80, 80), 100))
    return [
        (
            name,
            np.repeat(scale * obstacles.widths[:, None], drawing.dims, axis=1),
            {"colors": (*colour, alpha), **drawing.filled}
            if drawing.filled
            else {"colors": colour},
        )
        for name, scale, colour, alpha in rings
    ]


def log_goals(stream: rr.RecordingStream, header: RunHeader, drawing: Drawing) -> None:
    """Goal points in their group's colour; each vehicle target's tolerance circle (sphere)."""
    s, log = header.scenario, stream.log
    g = len(s.goals)
    log(
        drawing.entity("goals"),
        drawing.points(
            drawing.at(s.goals),
            radii=-4.0,
            colors=group_colours(np.arange(g)),
            labels=[f"goal {k}" for k in range(g)],
            **drawing.order(35.0),
        ),
        static=True,
    )
    if s.goal_tolerance is not None:
        small = s.n_vehicles <= SMALL_TROOP
        targets, first = np.unique(s.targets, axis=0, return_index=True)
        log(
            drawing.entity("goals/tolerance"),
            drawing.rings(
                centers=drawing.at(targets),
                half_sizes=np.full_like(drawing.at(targets), s.goal_tolerance),
                colors=group_colours(s.vehicle_group[first], shade=0.7 if small else 0.35),
                line_radii=-0.75,
            ),
            static=True,
        )


def log_styles(stream: rr.RecordingStream, header: RunHeader) -> None:
    """Colours, sizes and names of the poses (per drawing) and separations sent per step:
    static, once."""
    for drawing in drawings(header):
        log_pose_styles(stream, header, drawing)
    for name, colour, label in (
        ("min", (31, 119, 180), "smallest separation"),
        ("safe_distance", (44, 160, 44), "safe distance"),
        ("contact", (214, 39, 40), "contact (2 radii)"),
    ):
        stream.log(f"/separation/{name}", rr.SeriesLines(colors=colour, names=label), static=True)


def log_pose_styles(stream: rr.RecordingStream, header: RunHeader, drawing: Drawing) -> None:
    """The vehicles', their headings' and the trails' styles in one drawing."""
    s, log = header.scenario, stream.log
    colours = group_colours(s.vehicle_group)
    small = s.n_vehicles <= SMALL_TROOP
    labels = [str(i) for i in range(s.n_vehicles)] if small else None
    log(
        drawing.entity("vehicles"),
        drawing.points.from_fields(
            radii=s.vehicle_radius,
            colors=colours,
            labels=labels,
            show_labels=small,
            **drawing.order(40.0),
        ),
        static=True,
    )
    log(
        drawing.entity("vehicles/heading"),
        drawing.arrows.from_fields(colors=colours, radii=-1.0, **drawing.order(41.0)),
        static=True,
    )
    log(
        drawing.entity("trails"),
        drawing.strips.from_fields(
            colors=group_colours(s.vehicle_group, shade=1.0 if small else 0.45),
            radii=-1.0 if small else -0.5,
            **drawing.order(30.0),
        ),
        static=True,
    )


def log_cost_styles(stream: rr.RecordingStream, header: RunHeader) -> None:
    """Bar chart abscissae (`decision.cost_axis`) and colours, line names, the contour's or the
    decision arrows' styles."""
    log = stream.log
    positions = rr.components.TensorDataBatch(cost_axis(header)[0].astype(np.float32)).described(
        rr.BarChart.descriptor_abscissa()
    )
    bars = {
        term: [
            positions,
            rr.components.ColorBatch(colour).described(rr.BarChart.descriptor_color()),
        ]
        for term, colour in TERM_COLOURS.items()
    }
    lines = {
        term: rr.SeriesLines(colors=colour, names=term) for term, colour in TERM_COLOURS.items()
    }
    for i in header.cost_vehicles:
        for drawing in drawings(header):
            for entity, style in drawn_styles(header, i, drawing):
                log(entity, style, static=True)
        for term in TERMS:
            log(f"/costs/{i}/{term}", bars[term], static=True)
            log(f"/chosen/{i}/{term}", lines[term], static=True)


def drawn_styles(header: RunHeader, vehicle: int, drawing: Drawing) -> list[tuple[str, Any]]:
    """(entity, style) of what a cost vehicle's decision draws in a drawing: its contour and
    chosen arrow, or the decision's arrows (white: the composite; green: the goal term)."""
    found = decision(header)
    if found is None:
        order = drawing.order(45.0)  # the contour's only style (none in 3-D: nothing to log)
        contour = [(drawing.entity(f"contour/{vehicle}"), drawing.points.from_fields(**order))]
        chosen = drawing.arrows.from_fields(
            colors=(255, 255, 255), radii=-1.0, **drawing.order(46.0)
        )
        return [*(contour if order else []), (drawing.entity(f"contour/{vehicle}/chosen"), chosen)]
    colours = {"composite": (255, 255, 255), "goal": TERM_COLOURS["goal"]}
    return [
        (
            drawing.entity(f"decision/{vehicle}/{name}"),
            drawing.arrows.from_fields(colors=colours[term], radii=-1.0, **drawing.order(46.0)),
        )
        for name, term in ARROWS[found["kind"]]
    ]


def log_status(stream: rr.RecordingStream, header: RunHeader, outcome: RunOutcome | None) -> None:
    """The status text and property: incomplete until the recorder closes with an outcome."""
    text = rr.TextDocument(status_text(header, outcome), media_type="text/markdown")
    stream.log("/run/status", text, static=True)
    values: dict[str, Any]  # AnyValues' keyword arguments
    if outcome is None:
        fields: tuple[object, ...] = (INCOMPLETE, -1, "running")
    else:
        fields = (COMPLETE if outcome.complete else INCOMPLETE, outcome.steps, outcome.reason)
    values = dict(zip(STATUS_FIELDS, fields, strict=True))
    stream.send_property("status", rr.AnyValues(**values))
