"""The static content of the recording, logged once at the start: the world (map, bounds,
obstacles, goals), the styles of what is sent per step, and the run's status."""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr

from troop.core.world import Obstacles
from troop.log_contract import COMPLETE, INCOMPLETE, STATUS_FIELDS, TERMS
from troop.record.recorder import RunHeader, RunOutcome
from troop.record.rerun.decision import ARROWS, decision
from troop.record.rerun.style import (
    MAP_COLORMAP,
    SMALL_TROOP,
    TERM_COLOURS,
    group_colours,
    status_text,
)


def log_world(stream: rr.RecordingStream, header: RunHeader) -> None:
    """The flip of /world, the bounds and goals; the map M_p and the obstacles of a static world
    (moving ones are `moving`'s, per step)."""
    workspace, log = header.scenario.world.workspace, stream.log
    log("/world", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
    if not header.scenario.world.moving:
        log_map(stream, header)
    extent = workspace.upper - workspace.lower
    log(
        "/world/bounds",
        rr.Boxes2D(mins=workspace.lower, sizes=extent, colors=(220, 220, 220)),
        static=True,
    )
    if not header.scenario.world.moving:
        log_obstacles(stream, header)
    log_goals(stream, header)


def log_map(stream: rr.RecordingStream, header: RunHeader) -> None:
    """M_p as a colour-mapped depth image in world units."""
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


def log_obstacles(stream: rr.RecordingStream, header: RunHeader) -> None:
    """Centres labelled with c_i and v_i, their width and core circles."""
    o, log = header.scenario.world.obstacles, stream.log
    log(
        "/world/obstacles",
        rr.Points2D(o.centres, radii=-2.0, colors=(255, 255, 255), labels=obstacle_labels(o)),
        static=True,
    )
    for name, half, colour in obstacle_rings(o, header.scenario.core_radius):
        log(
            f"/world/obstacles/{name}",
            rr.Ellipses2D(centers=o.centres, half_sizes=half, colors=colour, line_radii=-1.0),
            static=True,
        )


def obstacle_labels(obstacles: Obstacles) -> list[str]:
    """c_i and v_i of each obstacle."""
    pairs = zip(obstacles.weights, obstacles.widths, strict=True)
    return [f"c={c:.1f} v={v:.1f}" for c, v in pairs]


def obstacle_rings(
    obstacles: Obstacles, core_radius: float
) -> list[tuple[str, np.ndarray, tuple[int, int, int]]]:
    """The width (v_i) and core (core_radius v_i) circles: name, (n, 2) half sizes, colour."""
    rings = (("width", 1.0, (180, 180, 180)), ("core", core_radius, (255, 80, 80)))
    return [
        (name, np.repeat(scale * obstacles.widths[:, None], 2, axis=1), colour)
        for name, scale, colour in rings
    ]


def log_goals(stream: rr.RecordingStream, header: RunHeader) -> None:
    """Goal points in their group's colour; each vehicle target's tolerance circle."""
    s, log = header.scenario, stream.log
    g = len(s.goals)
    log(
        "/world/goals",
        rr.Points2D(
            s.goals,
            radii=-4.0,
            colors=group_colours(np.arange(g)),
            labels=[f"goal {k}" for k in range(g)],
            draw_order=35.0,
        ),
        static=True,
    )
    if s.goal_tolerance is not None:
        small = s.n_vehicles <= SMALL_TROOP
        targets, first = np.unique(s.targets, axis=0, return_index=True)
        log(
            "/world/goals/tolerance",
            rr.Ellipses2D(
                centers=targets,
                half_sizes=np.full_like(targets, s.goal_tolerance),
                colors=group_colours(s.vehicle_group[first], shade=0.7 if small else 0.35),
                line_radii=-0.75,
            ),
            static=True,
        )


def log_styles(stream: rr.RecordingStream, header: RunHeader) -> None:
    """Colours, sizes and names of the poses and separations sent per step: static, once."""
    s, log = header.scenario, stream.log
    colours = group_colours(s.vehicle_group)
    small = s.n_vehicles <= SMALL_TROOP
    labels = [str(i) for i in range(s.n_vehicles)] if small else None
    log(
        "/world/vehicles",
        rr.Points2D.from_fields(
            radii=s.vehicle_radius,
            colors=colours,
            labels=labels,
            show_labels=small,
            draw_order=40.0,
        ),
        static=True,
    )
    log(
        "/world/vehicles/heading",
        rr.Arrows2D.from_fields(colors=colours, radii=-1.0, draw_order=41.0),
        static=True,
    )
    log(
        "/world/trails",
        rr.LineStrips2D.from_fields(
            colors=group_colours(s.vehicle_group, shade=1.0 if small else 0.45),
            radii=-1.0 if small else -0.5,
            draw_order=30.0,
        ),
        static=True,
    )
    for name, colour, label in (
        ("min", (31, 119, 180), "smallest separation"),
        ("safe_distance", (44, 160, 44), "safe distance"),
        ("contact", (214, 39, 40), "contact (2 radii)"),
    ):
        log(f"/separation/{name}", rr.SeriesLines(colors=colour, names=label), static=True)


def log_cost_styles(stream: rr.RecordingStream, header: RunHeader) -> None:
    """Bar chart abscissae (theta_m in degrees, or the decision's entry index) and colours,
    line names, the contour's or the decision arrows' styles."""
    log = stream.log
    found = decision(header)
    if found is None:
        assert header.contour is not None
        abscissa = np.degrees(header.contour.headings)
    else:
        abscissa = np.arange(len(found["entries"]))
    positions = rr.components.TensorDataBatch(abscissa.astype(np.float32)).described(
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
        for entity, style in drawn_styles(header, i):
            log(entity, style, static=True)
        for term in TERMS:
            log(f"/costs/{i}/{term}", bars[term], static=True)
            log(f"/chosen/{i}/{term}", lines[term], static=True)


def drawn_styles(header: RunHeader, vehicle: int) -> list[tuple[str, Any]]:
    """(entity, style) of what a cost vehicle's decision draws on the map: its contour and
    chosen arrow, or the decision's arrows (white: the composite; green: the goal term)."""
    found = decision(header)
    if found is None:
        contour = rr.Points2D.from_fields(draw_order=45.0)
        chosen = rr.Arrows2D.from_fields(colors=(255, 255, 255), radii=-1.0, draw_order=46.0)
        return [
            (f"/world/contour/{vehicle}", contour),
            (f"/world/contour/{vehicle}/chosen", chosen),
        ]
    colours = {"composite": (255, 255, 255), "goal": TERM_COLOURS["goal"]}
    return [
        (
            f"/world/decision/{vehicle}/{name}",
            rr.Arrows2D.from_fields(colors=colours[term], radii=-1.0, draw_order=46.0),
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
