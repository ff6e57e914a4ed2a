"""`run.rrd`: the run as a Rerun recording with a default blueprint (the paper's Figs. 6-9).

Timelines `step` (k) and `sim_time` (k dt). Static entities are logged once, the rest is sent as
columns, `block_steps` steps at a time; poses for every vehicle, costs for `cost_vehicles` only.

  /world                       flips y (2-D views draw y down): the space of the map view
  /world/map                   M_p (eq. 12) as a colour-mapped depth image in world units
  /world/bounds                the workspace
  /world/obstacles             centres labelled with c_i and v_i; /width and /core circles
  /world/goals                 goal points; /tolerance circles around each vehicle's target
  /world/vehicles              positions at step k, coloured by group; /heading arrows
  /world/trails                one segment per vehicle per step (drawn from the start to the cursor)
  /world/contour/{i}           vehicle i's N contour points coloured by composite cost (Step 5);
                               the chosen one larger, with an arrow /chosen to it
  /costs/{i}/{term}            the weighted terms at step k as bar charts over theta_m (Fig. 8)
  /chosen/{i}/{term}           the chosen direction's terms over the steps (Fig. 7)
  /separation/min              the smallest inter-vehicle distance; /safe_distance, /contact
  /events/arrivals             one text line per arrival
  /run/status                  complete or incomplete and why (also the recording property `status`)
"""

from __future__ import annotations

import logging
import shutil
import socket
import sys
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb

from troop.config import PlannerConfig, RecordConfig, Viewer
from troop.errors import UserError
from troop.planner import contour_angles, sample_contour, unit_vectors
from troop.record.palette import GROUP_COLOURS
from troop.recorder import RunOutcome, StepRecord
from troop.simulation import Scenario
from troop.world import map_grid, obstacle_map

logger = logging.getLogger("troop")
APPLICATION_ID = "troop"
MAP_COLORMAP = "magma"  # black where M_p is 0: group colours stand out
VIEWER_PORT = 9876  # where a spawned viewer listens
FLUSH_SECONDS = 30.0  # at close, how long a slow live viewer may take to receive the rest
TERMS = ("goal", "obstacle", "neighbour", "composite")  # the order of PendingStep.costs
TERM_COLOURS = {
    "goal": (44, 160, 44),
    "obstacle": (214, 39, 40),
    "neighbour": (148, 103, 189),
    "composite": (31, 119, 180),
}
COST_RAMP = np.array(  # contour colours from the cheapest to the dearest point (YlOrRd)
    [(255, 255, 178), (254, 204, 92), (253, 141, 60), (240, 59, 32), (189, 0, 38)], dtype=float
)
SMALL_TROOP = 20  # up to this size: labelled vehicles, bold trails and goal circles; beyond, faint
BLUEPRINT_VEHICLES = 8  # the default blueprint has cost views for at most this many vehicles
TENSOR_TYPE = rr.components.TensorDataBatch(np.zeros(1, np.float32)).as_arrow_array().type
STRIP_TYPE = rr.components.LineStrip2DBatch([[[0.0, 0.0], [1.0, 1.0]]]).as_arrow_array().type


@dataclass(frozen=True)
class PendingStep:
    """A step kept until its block is sent; costs of the recorded vehicles only."""

    step: int
    positions: np.ndarray  # (m, 2)
    headings: np.ndarray  # (m,)
    arrived: np.ndarray  # (m,) bool
    costs: np.ndarray | None  # (4, c, N) float32 in TERMS order; None at the final pose
    chosen: np.ndarray | None  # (c,)
    min_separation: float


class ArrowBatch:
    """A ready-made Arrow array where Rerun expects a component batch."""

    def __init__(self, array: pa.Array) -> None:
        self.array = array

    def as_arrow_array(self) -> pa.Array:
        return self.array


def tensor_rows(values: np.ndarray) -> pa.Array:
    """(rows, n) -> Arrow TensorData: `rows` 1-D float32 tensors of length n (bar chart values).

    `rr.BarChart.columns` takes a single tensor, so the column is built here directly.
    """
    rows, n = values.shape
    starts = np.arange(rows + 1, dtype=np.int32)
    shape = pa.ListArray.from_arrays(
        pa.array(starts), pa.array(np.full(rows, n, np.uint64)), type=TENSOR_TYPE["shape"].type
    )
    names = pa.nulls(rows, TENSOR_TYPE["names"].type)
    union = TENSOR_TYPE["buffer"].type
    f32 = [field.name for field in union].index("F32")
    children = [pa.nulls(0, type=field.type) for field in union]
    children[f32] = pa.ListArray.from_arrays(
        pa.array(starts * n),
        pa.array(np.ascontiguousarray(values, dtype=np.float32).ravel()),
        type=union[f32].type,
    )
    type_ids = pa.py_buffer(np.full(rows, union.type_codes[f32], np.int8))
    buffer = pa.Array.from_buffers(
        type=union,
        length=rows,
        buffers=[None, type_ids, pa.py_buffer(starts[:-1])],
        children=children,
    )
    return pa.StructArray.from_arrays([shape, names, buffer], fields=list(TENSOR_TYPE))


def segment_strips(segments: np.ndarray) -> pa.Array:
    """(n, 2, 2) -> Arrow LineStrip2D: n strips of two points (cheaper than the generic path)."""
    point_type = STRIP_TYPE.value_type
    points = pa.FixedSizeListArray.from_arrays(
        pa.array(np.ascontiguousarray(segments, dtype=np.float32).ravel()), type=point_type
    )
    offsets = pa.array(np.arange(0, 2 * len(segments) + 1, 2, dtype=np.int32))
    return pa.ListArray.from_arrays(offsets, points, type=STRIP_TYPE)


def column(
    descriptor: rr.ComponentDescriptor, array: pa.Array, lengths: np.ndarray | None = None
) -> rr.ComponentColumn:
    """A column of `array`'s rows split into `lengths` rows per step (default: one)."""
    return rr.ComponentColumn(descriptor, ArrowBatch(array), lengths=lengths)


def cost_colours(composite: np.ndarray) -> np.ndarray:
    """(..., N) composite costs -> (..., N, 3) uint8, each row ramped from cheapest to dearest."""
    low = composite.min(axis=-1, keepdims=True)
    span = np.maximum(composite.max(axis=-1, keepdims=True) - low, 1e-12)
    where = (composite - low) / span * (len(COST_RAMP) - 1)
    stops = np.arange(len(COST_RAMP))
    channels = [np.interp(where, stops, COST_RAMP[:, c]) for c in range(3)]
    return np.stack(channels, axis=-1).astype(np.uint8)


def group_colours(groups: np.ndarray, shade: float = 1.0) -> np.ndarray:
    """(m,) group indices -> (m, 3) uint8, darkened toward black by `shade` < 1.

    Darker, not translucent: the viewer draws lines and circles opaque.
    """
    return (GROUP_COLOURS[groups % len(GROUP_COLOURS)] * shade).astype(np.uint8)


def status_text(scenario: Scenario, outcome: RunOutcome | None) -> str:
    """Markdown: the scenario, and complete or incomplete with the reason."""
    head = (
        f"# troop: {scenario.name}\n\n"
        f"{scenario.n_vehicles} vehicles, {len(scenario.obstacles)} obstacles\n\n"
    )
    if outcome is None:
        return head + "**incomplete**: running, or stopped before the recording was closed"
    status = "complete" if outcome.complete else "incomplete"
    return head + f"**{status}** after {outcome.steps} steps ({outcome.reason})"


def blueprint(scenario: Scenario, cost_vehicles: np.ndarray) -> rrb.Blueprint:
    """The map large on the left; cost bar charts, chosen terms, separation and events beside it."""
    lower, upper = scenario.workspace.lower, scenario.workspace.upper
    margin = 0.03 * float(np.max(upper - lower))
    world = rrb.Spatial2DView(
        name="Troop on the obstacle map M_p",
        origin="/",
        contents="/world/**",
        visual_bounds=rrb.VisualBounds2D(
            x_range=[lower[0] - margin, upper[0] + margin],
            y_range=[-upper[1] - margin, -lower[1] + margin],  # /world flips y
        ),
        overrides={
            "/world/trails": rrb.VisibleTimeRanges(
                timeline="step",
                start=rrb.TimeRangeBoundary.infinite(),
                end=rrb.TimeRangeBoundary.cursor_relative(seq=0),
            )
        },
    )
    shown = [int(i) for i in cost_vehicles[:BLUEPRINT_VEHICLES]]
    plots: list[rrb.Container | rrb.View] = []
    shares: list[float] = []
    if shown:
        plots.append(rrb.Tabs(*[cost_bars(i) for i in shown]))
        plots.append(
            rrb.Tabs(
                *[
                    rrb.TimeSeriesView(name=f"Vehicle {i}: chosen direction", origin=f"/chosen/{i}")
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
        rrb.Horizontal(world, rrb.Vertical(*plots, row_shares=shares), column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline="step", play_state="playing"),
    )


def cost_bars(vehicle: int) -> rrb.Grid:
    """Vehicle i's four weighted terms over the contour at the cursor's step, one chart each."""
    return rrb.Grid(
        *[rrb.BarChartView(name=term, origin=f"/costs/{vehicle}/{term}") for term in TERMS],
        grid_columns=2,
        name=f"Vehicle {vehicle}: costs at the step",
    )


def viewer_executable() -> str | None:
    """The `rerun` beside this Python when PATH has none (a venv run without activating it)."""
    if shutil.which("rerun") is not None:
        return None
    beside = Path(sys.executable).parent / "rerun"
    return str(beside) if beside.exists() else None


def viewer_answers(url: str) -> bool:
    """Whether something accepts connections at the host and port of a `rerun+http://` URL."""
    address = urlsplit(url)
    try:
        with socket.create_connection((address.hostname, address.port or 80), timeout=2.0):
            return True
    except OSError:
        return False


def sinks(
    record: RecordConfig, path: Path | None, stream: rr.RecordingStream
) -> list[rr.FileSink | rr.GrpcSink]:
    """The file and/or the live viewer the recording goes to (spawning the viewer if asked).

    Raises UserError when the live viewer cannot be reached: streaming to nobody would hold
    the end of the run for the flush timeout.
    """
    targets: list[rr.FileSink | rr.GrpcSink] = []
    if path is not None:
        targets.append(rr.FileSink(str(path)))
    if record.viewer is Viewer.spawn:
        url = f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"
        rr.spawn(
            port=VIEWER_PORT, connect=False, executable_path=viewer_executable(), recording=stream
        )
        if not viewer_answers(url):
            raise UserError(
                f"record.viewer=spawn: the Rerun viewer did not start on port {VIEWER_PORT} "
                "(no display?); record.viewer=connect streams to one started elsewhere"
            )
        targets.append(rr.GrpcSink(url))
    elif record.viewer is Viewer.connect:
        if not viewer_answers(record.viewer_url):
            raise UserError(
                f"record.viewer_url: no Rerun viewer answers at {record.viewer_url}; "
                "start one with `rerun`, or use record.viewer=spawn"
            )
        targets.append(rr.GrpcSink(record.viewer_url))
    if not targets:
        raise ValueError("RerunRecorder needs a path or a live viewer (record.viewer)")
    return targets


class RerunRecorder:
    """Streams a run to `path` (an .rrd) and/or a live viewer; `close` finishes it."""

    def __init__(
        self,
        scenario: Scenario,
        planner: PlannerConfig,
        record: RecordConfig,
        cost_vehicles: np.ndarray,
        recording_id: str,
        path: Path | None,
    ) -> None:
        self.scenario = scenario
        self.planner = planner
        self.cost_vehicles = np.asarray(cost_vehicles, dtype=np.intp)
        self.block_steps = max(record.block_steps, 1)
        self.directions = unit_vectors(contour_angles(planner.n_directions))  # (N, 2)
        self.pending: list[PendingStep] = []
        self.previous: PendingStep | None = None  # the last step sent (for trails and arrivals)
        self.stream = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
        self.stream.set_sinks(
            *sinks(record, path, self.stream),
            default_blueprint=blueprint(scenario, self.cost_vehicles),
        )
        self.stream.send_recording_name(recording_id)
        self.log_world(record.map_cells)
        self.log_styles()
        self.log_cost_styles()
        self.log_status(None)

    # The static content ------------------------------------------------------------------------

    def log_world(self, cells: int) -> None:
        """The flip of /world, the map M_p, the bounds, obstacles and goals."""
        s, log = self.scenario, self.stream.log
        log("/world", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
        points, size = map_grid(s.workspace, cells)
        field = obstacle_map(points, s.obstacles, self.planner.obstacle_combine)
        field = field.astype(np.float32)  # row 0 at the lowest y, like the image's pixel row 0
        top = max(float(field.max()), 1e-6)
        log(
            "/world/map",
            rr.DepthImage(
                field, meter=1.0, colormap=MAP_COLORMAP, depth_range=[0.0, top], draw_order=-10.0
            ),
            rr.Transform3D(translation=[*s.workspace.lower, 0.0], scale=[*size, 1.0]),
            static=True,
        )
        extent = s.workspace.upper - s.workspace.lower
        log(
            "/world/bounds",
            rr.Boxes2D(mins=s.workspace.lower, sizes=extent, colors=(220, 220, 220)),
            static=True,
        )
        self.log_obstacles()
        self.log_goals()

    def log_obstacles(self) -> None:
        o, log = self.scenario.obstacles, self.stream.log
        labels = [f"c={c:.1f} v={v:.1f}" for c, v in zip(o.weights, o.widths, strict=True)]
        log(
            "/world/obstacles",
            rr.Points2D(o.centres, radii=-2.0, colors=(255, 255, 255), labels=labels),
            static=True,
        )
        rings = (
            ("width", 1.0, (180, 180, 180)),
            ("core", self.scenario.core_radius, (255, 80, 80)),
        )
        for name, scale, colour in rings:
            half = np.repeat(scale * o.widths[:, None], 2, axis=1)
            log(
                f"/world/obstacles/{name}",
                rr.Ellipses2D(centers=o.centres, half_sizes=half, colors=colour, line_radii=-1.0),
                static=True,
            )

    def log_goals(self) -> None:
        s, log = self.scenario, self.stream.log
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

    def log_styles(self) -> None:
        """Colours, sizes and names of the poses and separations sent per step: static, once."""
        s, log = self.scenario, self.stream.log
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

    def log_cost_styles(self) -> None:
        """Bar chart abscissae (theta_m in degrees) and colours, line names, contour draw order."""
        log = self.stream.log
        degrees = rr.components.TensorDataBatch(
            np.degrees(contour_angles(self.planner.n_directions)).astype(np.float32)
        ).described(rr.BarChart.descriptor_abscissa())
        bars = {
            term: [
                degrees,
                rr.components.ColorBatch(colour).described(rr.BarChart.descriptor_color()),
            ]
            for term, colour in TERM_COLOURS.items()
        }
        lines = {
            term: rr.SeriesLines(colors=colour, names=term) for term, colour in TERM_COLOURS.items()
        }
        contour = rr.Points2D.from_fields(draw_order=45.0)
        chosen = rr.Arrows2D.from_fields(colors=(255, 255, 255), radii=-1.0, draw_order=46.0)
        for i in self.cost_vehicles:
            log(f"/world/contour/{i}", contour, static=True)
            log(f"/world/contour/{i}/chosen", chosen, static=True)
            for term in TERMS:
                log(f"/costs/{i}/{term}", bars[term], static=True)
                log(f"/chosen/{i}/{term}", lines[term], static=True)

    def log_status(self, outcome: RunOutcome | None) -> None:
        """The status text and property: incomplete until `close` says otherwise."""
        text = rr.TextDocument(status_text(self.scenario, outcome), media_type="text/markdown")
        self.stream.log("/run/status", text, static=True)
        if outcome is None:
            values = {"status": "incomplete", "steps": -1, "reason": "running"}
        else:
            status = "complete" if outcome.complete else "incomplete"
            values = {"status": status, "steps": outcome.steps, "reason": outcome.reason}
        self.stream.send_property("status", rr.AnyValues(**values))

    # The steps ---------------------------------------------------------------------------------

    def record(self, step: StepRecord) -> None:
        costs = chosen = None
        if step.costs is not None:
            rows = self.cost_vehicles
            costs = np.stack([getattr(step.costs, term)[rows] for term in TERMS])
            costs = costs.astype(np.float32)
            chosen = step.costs.chosen[rows]
        pending = PendingStep(
            step.step,
            step.positions.copy(),
            step.headings.copy(),
            step.arrived.copy(),
            costs,
            chosen,
            step.min_separation,
        )
        self.pending.append(pending)
        if len(self.pending) >= self.block_steps:
            self.send_block()

    def close(self, outcome: RunOutcome) -> None:
        """Send what is pending and the final status, then finish the file and the stream."""
        try:
            self.send_block()
            self.log_status(outcome)
            self.stream.flush(timeout_sec=FLUSH_SECONDS)
        except RuntimeError as error:  # a live viewer that went away: the file is still finished
            logger.warning(f"the Rerun stream was not fully delivered: {error}")
        finally:
            self.stream.disconnect()

    def send_block(self) -> None:
        """Send the pending steps: one block of columns per entity."""
        block, self.pending = self.pending, []
        if not block:
            return
        steps = np.array([p.step for p in block])
        positions = np.stack([p.positions for p in block]).astype(np.float32)  # (s, m, 2)
        self.send_vehicles(steps, positions, np.stack([p.headings for p in block]))
        self.send_trails(steps, positions)
        self.send_separation(steps, np.array([p.min_separation for p in block]))
        arrived = np.stack([p.arrived for p in block])
        self.send_arrivals(steps, arrived)
        costed = [p.costs is not None for p in block]
        if any(costed) and len(self.cost_vehicles):
            self.send_costs(
                steps[costed],
                np.stack([p.costs for p in block if p.costs is not None]),
                np.stack([p.chosen for p in block if p.chosen is not None]),
                positions[costed][:, self.cost_vehicles],
                ~arrived[costed][:, self.cost_vehicles],
            )
        self.previous = block[-1]

    def send(self, entity: str, steps: np.ndarray, columns: list[rr.ComponentColumn]) -> None:
        times = [
            rr.TimeColumn("step", sequence=steps),
            rr.TimeColumn("sim_time", duration=steps * self.scenario.dt),
        ]
        self.stream.send_columns(entity, times, columns)

    def send_vehicles(self, steps: np.ndarray, positions: np.ndarray, headings: np.ndarray) -> None:
        """positions (s, m, 2), headings (s, m) of every vehicle."""
        s, m = positions.shape[:2]
        flat = positions.reshape(-1, 2)
        lengths = np.full(s, m)
        vectors = 3.0 * self.scenario.vehicle_radius * unit_vectors(headings.ravel())
        vehicles = rr.Points2D.columns(positions=flat).partition(lengths)
        heading = rr.Arrows2D.columns(origins=flat, vectors=vectors).partition(lengths)
        self.send("/world/vehicles", steps, list(vehicles))
        self.send("/world/vehicles/heading", steps, list(heading))

    def send_trails(self, steps: np.ndarray, positions: np.ndarray) -> None:
        """At step k one segment per vehicle from pose k-1 to pose k (none at k = 0)."""
        if self.previous is None:
            before, steps, positions = positions[:-1], steps[1:], positions[1:]
        else:
            before = np.concatenate([self.previous.positions[None], positions[:-1]])
        if len(steps) == 0:
            return
        segments = np.stack([before, positions], axis=2).reshape(-1, 2, 2)
        lengths = np.full(len(steps), positions.shape[1])
        strips = column(rr.LineStrips2D.descriptor_strips(), segment_strips(segments), lengths)
        self.send("/world/trails", steps, [strips])

    def send_separation(self, steps: np.ndarray, smallest: np.ndarray) -> None:
        """The smallest inter-vehicle distance per step, with the safe and contact distances."""
        if self.scenario.n_vehicles < 2:
            return
        self.send("/separation/min", steps, list(rr.Scalars.columns(scalars=smallest)))
        s = self.scenario
        for name, value in (("safe_distance", s.safe_distance), ("contact", 2 * s.vehicle_radius)):
            line = rr.Scalars.columns(scalars=np.full(len(steps), value))
            self.send(f"/separation/{name}", steps, list(line))

    def send_arrivals(self, steps: np.ndarray, arrived: np.ndarray) -> None:
        """A text line at the first step each vehicle is within tolerance of its goal."""
        if self.previous is None:
            before = np.zeros_like(arrived[:1])
        else:
            before = self.previous.arrived[None]
        rows, vehicles = np.nonzero(arrived & ~np.concatenate([before, arrived[:-1]]))
        if len(rows) == 0:
            return
        goals = self.scenario.vehicle_goal[vehicles]
        texts = [
            f"step {k}: vehicle {v} arrived at goal {g}"
            for k, v, g in zip(steps[rows], vehicles, goals, strict=True)
        ]
        lines = rr.TextLog.columns(text=texts, level=["INFO"] * len(texts))
        self.send("/events/arrivals", steps[rows], list(lines))

    def send_costs(
        self,
        steps: np.ndarray,
        costs: np.ndarray,
        chosen: np.ndarray,
        positions: np.ndarray,
        moving: np.ndarray,
    ) -> None:
        """Contours, bar charts and chosen terms of the c recorded vehicles.

        costs (s, 4, c, N), chosen (s, c), positions (s, c, 2), moving (s, c): not yet arrived.
        """
        picked = np.take_along_axis(costs, chosen[:, None, :, None], axis=3)[..., 0]  # (s, 4, c)
        composite = TERMS.index("composite")
        for j, i in enumerate(self.cost_vehicles):
            self.send_contour(
                i, steps, positions[:, j], costs[:, composite, j], chosen[:, j], moving[:, j]
            )
            for t, term in enumerate(TERMS):
                values = column(rr.BarChart.descriptor_values(), tensor_rows(costs[:, t, j]))
                self.send(f"/costs/{i}/{term}", steps, [values])
                scalars = rr.Scalars.columns(scalars=picked[:, t, j])
                self.send(f"/chosen/{i}/{term}", steps, list(scalars))

    def send_contour(
        self,
        vehicle: int,
        steps: np.ndarray,
        centre: np.ndarray,
        composite: np.ndarray,
        chosen: np.ndarray,
        moving: np.ndarray,
    ) -> None:
        """A vehicle's contour coloured by composite cost, the chosen point larger with an arrow.

        centre (s, 2), composite (s, N), chosen (s,), moving (s,): empty once it has arrived.
        """
        n, r = composite.shape[1], self.planner.contour_radius
        points = sample_contour(centre[moving], self.directions, r)  # (s', N, 2)
        radii = np.where(np.arange(n)[None] == chosen[moving, None], 0.12 * r, 0.05 * r)
        contour = rr.Points2D.columns(
            positions=points.reshape(-1, 2),
            colors=cost_colours(composite[moving]).reshape(-1, 3),
            radii=radii.ravel(),
        )
        self.send(f"/world/contour/{vehicle}", steps, list(contour.partition(moving * n)))
        arrow = rr.Arrows2D.columns(
            origins=centre[moving], vectors=r * self.directions[chosen[moving]]
        )
        self.send(f"/world/contour/{vehicle}/chosen", steps, list(arrow.partition(moving * 1)))
