"""`run.rrd`: the run as a Rerun recording, with a default blueprint (the paper's Figs. 6-9).

Entities (timelines `step` and `sim_time` = k dt; static ones logged once):
  /world                      static flip y -> -y (2-D views draw y down); the map view's space
  /world/map                  M_p (eq. 12) as a colour-mapped depth image in world units
  /world/bounds, /world/obstacles(/width, /core), /world/goals(/tolerance)   static scene
  /world/vehicles(/heading)   every vehicle's position and heading arrow at step k
  /world/trails               one segment per vehicle per step (the view shows them up to the cursor)
  /world/contour/{i}(/chosen) vehicle i's N contour points coloured by composite cost, the argmin
  /costs/{i}/{term}           bar charts of the weighted terms at step k (Fig. 8), x = theta_m in degrees
  /chosen/{i}/{term}          the chosen direction's terms over the steps (Fig. 7)
  /separation/min, /separation/safe_distance, /separation/contact    time series
  /events/arrivals            a text log line per arrival
  /run/status                 static text, rewritten at close: complete or incomplete, and why
Poses are sent for every vehicle, costs only for `cost_vehicles`; everything is sent as columns,
`block_steps` steps at a time.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb

from troop.config import PlannerConfig, RecordConfig, Viewer
from troop.planner import contour_angles, unit_vectors
from troop.recorder import RunOutcome, StepRecord
from troop.simulation import Scenario, min_separation
from troop.world import map_grid, obstacle_map

APPLICATION_ID = "troop"
TERMS = ("goal", "obstacle", "neighbour", "composite")
TERM_COLOURS = {
    "goal": (44, 160, 44),
    "obstacle": (214, 39, 40),
    "neighbour": (148, 103, 189),
    "composite": (31, 119, 180),
}
GROUP_COLOURS = np.array(  # tab10
    [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ],
    dtype=np.uint8,
)
COST_COLOURS = np.array(  # the contour colours, cheapest first (plasma reversed)
    [(240, 249, 33), (248, 149, 64), (204, 71, 120), (126, 3, 168), (13, 8, 135)], dtype=float
)
LABELLED_VEHICLES = 20  # vehicles are labelled with their index in troops up to this size
BLUEPRINT_VEHICLES = 8  # the default blueprint has cost views for at most this many vehicles
TENSOR_TYPE = rr.components.TensorDataBatch(np.zeros(1, np.float32)).as_arrow_array().type
VIEWER_PORT = 9876  # where a spawned viewer listens


@dataclass(frozen=True)
class PendingStep:
    """One step kept until its block is sent; costs only for the recorded vehicles."""

    step: int
    positions: np.ndarray  # (m, 2)
    headings: np.ndarray  # (m,)
    arrived: np.ndarray  # (m,) bool
    costs: np.ndarray | None  # (4, c, N) float32 in TERMS order, None at the final pose
    chosen: np.ndarray | None  # (c,)


class ArrowBatch:
    """A ready-made Arrow array where Rerun expects a component batch."""

    def __init__(self, array: pa.Array) -> None:
        self.array = array

    def as_arrow_array(self) -> pa.Array:
        return self.array


def tensor_rows(values: np.ndarray) -> pa.Array:
    """(rows, n) -> an Arrow TensorData array of `rows` 1-D float32 tensors of length n.

    `rr.BarChart.columns` takes one tensor only, so the column is built here directly.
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
    buffer = pa.Array.from_buffers(
        type=union,
        length=rows,
        buffers=[None, pa.py_buffer(np.full(rows, union.type_codes[f32], np.int8)), pa.py_buffer(starts[:-1])],
        children=children,
    )
    return pa.StructArray.from_arrays([shape, names, buffer], fields=list(TENSOR_TYPE))


def cost_colours(composite: np.ndarray) -> np.ndarray:
    """(..., N) composite costs -> (..., N, 3) uint8, each row scaled from its cheapest to dearest."""
    low = composite.min(axis=-1, keepdims=True)
    span = np.maximum(composite.max(axis=-1, keepdims=True) - low, 1e-12)
    where = (composite - low) / span * (len(COST_COLOURS) - 1)
    stops = np.arange(len(COST_COLOURS))
    channels = [np.interp(where, stops, COST_COLOURS[:, c]) for c in range(3)]
    return np.stack(channels, axis=-1).astype(np.uint8)


def group_colours(groups: np.ndarray) -> np.ndarray:
    """(m,) group indices -> (m, 3) uint8."""
    return GROUP_COLOURS[groups % len(GROUP_COLOURS)]


def time_columns(steps: np.ndarray, dt: float) -> list[rr.TimeColumn]:
    return [
        rr.TimeColumn("step", sequence=steps),
        rr.TimeColumn("sim_time", duration=steps * dt),
    ]


def status_text(scenario: Scenario, outcome: RunOutcome | None) -> str:
    """The run's status as Markdown: running, complete or incomplete (with the reason)."""
    head = f"# troop: {scenario.name}\n\n{scenario.n_vehicles} vehicles, {len(scenario.obstacles)} obstacles\n\n"
    if outcome is None:
        return head + "**status: incomplete** (running, or stopped before the recording was closed)"
    status = "complete" if outcome.complete else "incomplete"
    return head + f"**status: {status}** after {outcome.steps} steps ({outcome.reason})"


def blueprint(scenario: Scenario, cost_vehicles: np.ndarray) -> rrb.Blueprint:
    """The map large on the left; cost bar charts, chosen terms, separation and events beside it."""
    lower, upper = scenario.workspace.lower, scenario.workspace.upper
    margin = 0.03 * float(np.max(upper - lower))
    shown = [int(i) for i in cost_vehicles[:BLUEPRINT_VEHICLES]]
    trails = rrb.VisibleTimeRanges(
        timeline="step",
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(seq=0),
    )
    world = rrb.Spatial2DView(
        name="Troop on the obstacle map M_p",
        origin="/",
        contents="/world/**",
        visual_bounds=rrb.VisualBounds2D(
            x_range=[lower[0] - margin, upper[0] + margin],
            y_range=[-upper[1] - margin, -lower[1] + margin],  # /world flips y
        ),
        overrides={"/world/trails": trails},
    )
    plots: list[rrb.Container | rrb.View] = []
    if shown:
        plots.append(
            rrb.Tabs(
                *[rrb.BarChartView(name=f"Costs of vehicle {i} at the step", origin=f"/costs/{i}") for i in shown]
            )
        )
        plots.append(
            rrb.Tabs(
                *[
                    rrb.TimeSeriesView(name=f"Chosen direction of vehicle {i}", origin=f"/chosen/{i}")
                    for i in shown
                ]
            )
        )
    plots.append(rrb.TimeSeriesView(name="Smallest separation", origin="/separation"))
    plots.append(
        rrb.Horizontal(
            rrb.TextLogView(name="Arrivals", origin="/events"),
            rrb.TextDocumentView(name="Run", origin="/run"),
        )
    )
    return rrb.Blueprint(
        rrb.Horizontal(world, rrb.Vertical(*plots), column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline="step", play_state="playing"),
    )


def sinks(record: RecordConfig, path: Path | None) -> list[rr.FileSink | rr.GrpcSink]:
    """The file and/or the live viewer the recording goes to (spawning the viewer if asked)."""
    targets: list[rr.FileSink | rr.GrpcSink] = []
    if path is not None:
        targets.append(rr.FileSink(str(path)))
    if record.viewer is Viewer.spawn:
        rr.spawn(port=VIEWER_PORT, connect=False)
        targets.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"))
    elif record.viewer is Viewer.connect:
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
        self.previous: PendingStep | None = None  # the last step sent (trails, arrivals)
        self.stream = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
        self.stream.set_sinks(*sinks(record, path), default_blueprint=blueprint(scenario, self.cost_vehicles))
        self.stream.send_recording_name(f"{scenario.name} {recording_id}")
        self.log_world(record.map_cells)
        self.log_styles()
        self.log_status(None)

    # -- static content ------------------------------------------------------------------------

    def log_world(self, cells: int) -> None:
        """The flip of /world, the map M_p, bounds, obstacles and goals: once, static."""
        s, log = self.scenario, self.stream.log
        log("/world", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
        points, size = map_grid(s.workspace, cells)
        field = obstacle_map(points, s.obstacles, self.planner.obstacle_combine).astype(np.float32)
        log(
            "/world/map",
            rr.DepthImage(field, meter=1.0, colormap="viridis", depth_range=[0.0, max(float(field.max()), 1e-6)], draw_order=-10.0),
            rr.Transform3D(translation=[*s.workspace.lower, 0.0], scale=[size[0], size[1], 1.0]),
            static=True,
        )
        log(
            "/world/bounds",
            rr.Boxes2D(mins=s.workspace.lower, sizes=s.workspace.upper - s.workspace.lower, colors=(200, 200, 200), draw_order=5.0),
            static=True,
        )
        self.log_obstacles()
        self.log_goals()

    def log_obstacles(self) -> None:
        o, log = self.scenario.obstacles, self.stream.log
        labels = [f"c={c:.1f} v={v:.1f}" for c, v in zip(o.weights, o.widths, strict=True)]
        log("/world/obstacles", rr.Points2D(o.centres, radii=0.1, colors=(255, 255, 255), labels=labels), static=True)
        for name, scale, colour in (("width", 1.0, (255, 255, 255, 90)), ("core", self.scenario.core_radius, (255, 80, 80))):
            half = np.repeat(scale * o.widths[:, None], 2, axis=1)
            log("/world/obstacles/" + name, rr.Ellipses2D(centers=o.centres, half_sizes=half, colors=colour, draw_order=6.0), static=True)

    def log_goals(self) -> None:
        s, log = self.scenario, self.stream.log
        colours = group_colours(np.arange(len(s.goals)))
        labels = [f"goal {g}" for g in range(len(s.goals))]
        log("/world/goals", rr.Points2D(s.goals, radii=0.3, colors=colours, labels=labels, draw_order=20.0), static=True)
        if s.goal_tolerance is not None:
            targets, first = np.unique(s.targets, axis=0, return_index=True)
            half = np.full_like(targets, s.goal_tolerance)
            colours = group_colours(s.vehicle_group[first])
            log("/world/goals/tolerance", rr.Ellipses2D(centers=targets, half_sizes=half, colors=colours, draw_order=7.0), static=True)

    def log_styles(self) -> None:
        """Static colours, sizes and names of everything sent per step."""
        s, log = self.scenario, self.stream.log
        colours = group_colours(s.vehicle_group)
        labelled = s.n_vehicles <= LABELLED_VEHICLES
        log(
            "/world/vehicles",
            rr.Points2D.from_fields(
                radii=s.vehicle_radius,
                colors=colours,
                labels=[str(i) for i in range(s.n_vehicles)] if labelled else None,
                show_labels=labelled,
                draw_order=30.0,
            ),
            static=True,
        )
        log("/world/vehicles/heading", rr.Arrows2D.from_fields(colors=colours, radii=0.3 * s.vehicle_radius, draw_order=31.0), static=True)
        log("/world/trails", rr.LineStrips2D.from_fields(colors=colours, radii=0.25 * s.vehicle_radius, draw_order=25.0), static=True)
        degrees = np.degrees(contour_angles(self.planner.n_directions)).astype(np.float32)
        for i in self.cost_vehicles:
            for term in TERMS:
                log(
                    f"/costs/{i}/{term}",
                    [
                        rr.components.TensorDataBatch(degrees).described(rr.BarChart.descriptor_abscissa()),
                        rr.components.ColorBatch(TERM_COLOURS[term]).described(rr.BarChart.descriptor_color()),
                    ],
                    static=True,
                )
                log(f"/chosen/{i}/{term}", rr.SeriesLines(colors=TERM_COLOURS[term], names=term), static=True)
            log(f"/world/contour/{i}/chosen", rr.Arrows2D.from_fields(colors=(255, 255, 255), radii=0.02, draw_order=41.0), static=True)
        log("/separation/min", rr.SeriesLines(colors=(31, 119, 180), names="smallest separation"), static=True)
        log("/separation/safe_distance", rr.SeriesLines(colors=(44, 160, 44), names="safe distance"), static=True)
        log("/separation/contact", rr.SeriesLines(colors=(214, 39, 40), names="contact (2 radii)"), static=True)

    def log_status(self, outcome: RunOutcome | None) -> None:
        """Static status text and recording property: incomplete until `close` says otherwise."""
        text = status_text(self.scenario, outcome)
        self.stream.log("/run/status", rr.TextDocument(text, media_type="text/markdown"), static=True)
        values = {"status": "incomplete", "steps": -1, "reason": "running"}
        if outcome is not None:
            values = {
                "status": "complete" if outcome.complete else "incomplete",
                "steps": outcome.steps,
                "reason": outcome.reason,
            }
        self.stream.send_property("run", rr.AnyValues(**values))

    # -- the steps -----------------------------------------------------------------------------

    def record(self, step: StepRecord) -> None:
        costs = chosen = None
        if step.costs is not None:
            rows = self.cost_vehicles
            c = step.costs
            costs = np.stack([getattr(c, term)[rows] for term in TERMS]).astype(np.float32)
            chosen = c.chosen[rows]
        self.pending.append(
            PendingStep(step.step, step.positions.copy(), step.headings.copy(), step.arrived.copy(), costs, chosen)
        )
        if len(self.pending) >= self.block_steps:
            self.send_block()

    def close(self, outcome: RunOutcome) -> None:
        try:
            self.send_block()
            self.log_status(outcome)
            self.stream.flush(timeout_sec=30.0)
        finally:
            self.stream.disconnect()

    def send_block(self) -> None:
        """Send the pending steps as one block of columns per entity."""
        block, self.pending = self.pending, []
        if not block:
            return
        steps = np.array([p.step for p in block])
        positions = np.stack([p.positions for p in block]).astype(np.float32)  # (s, m, 2)
        headings = np.stack([p.headings for p in block])
        self.send_vehicles(steps, positions, headings)
        self.send_trails(steps, positions)
        self.send_separation(steps, positions)
        self.send_arrivals(steps, np.stack([p.arrived for p in block]))
        costed = np.array([p.costs is not None for p in block])
        if costed.any() and len(self.cost_vehicles):
            self.send_costs(
                steps[costed],
                np.stack([p.costs for p in block if p.costs is not None]),
                np.stack([p.chosen for p in block if p.chosen is not None]),
                positions[costed][:, self.cost_vehicles],
            )
        self.previous = block[-1]

    def send(self, entity: str, steps: np.ndarray, columns: rr.ComponentColumnList | list[rr.ComponentColumn]) -> None:
        self.stream.send_columns(entity, time_columns(steps, self.scenario.dt), columns)

    def send_vehicles(self, steps: np.ndarray, positions: np.ndarray, headings: np.ndarray) -> None:
        s, m = positions.shape[:2]
        lengths = np.full(s, m)
        self.send("/world/vehicles", steps, rr.Points2D.columns(positions=positions.reshape(-1, 2)).partition(lengths))
        vectors = 3.0 * self.scenario.vehicle_radius * unit_vectors(headings.reshape(-1))
        self.send(
            "/world/vehicles/heading",
            steps,
            rr.Arrows2D.columns(origins=positions.reshape(-1, 2), vectors=vectors).partition(lengths),
        )

    def send_trails(self, steps: np.ndarray, positions: np.ndarray) -> None:
        """One segment per vehicle from pose k-1 to pose k, at step k (none at k = 0)."""
        before = positions[:-1]
        if self.previous is not None:
            before = np.concatenate([self.previous.positions[None].astype(np.float32), before])
        else:
            steps, positions = steps[1:], positions[1:]
        if len(steps) == 0:
            return
        segments = np.stack([before, positions], axis=2).reshape(-1, 2, 2)
        lengths = np.full(len(steps), positions.shape[1])
        self.send("/world/trails", steps, rr.LineStrips2D.columns(strips=segments).partition(lengths))

    def send_separation(self, steps: np.ndarray, positions: np.ndarray) -> None:
        if positions.shape[1] < 2:
            return
        smallest = np.array([min_separation(p) for p in positions])
        self.send("/separation/min", steps, rr.Scalars.columns(scalars=smallest))
        for entity, value in (
            ("/separation/safe_distance", self.scenario.safe_distance),
            ("/separation/contact", 2.0 * self.scenario.vehicle_radius),
        ):
            self.send(entity, steps, rr.Scalars.columns(scalars=np.full(len(steps), value)))

    def send_arrivals(self, steps: np.ndarray, arrived: np.ndarray) -> None:
        """A text line at the step each vehicle is first within tolerance of its goal."""
        before = np.zeros_like(arrived[:1]) if self.previous is None else self.previous.arrived[None]
        new = arrived & ~np.concatenate([before, arrived[:-1]])
        rows, vehicles = np.nonzero(new)
        if len(rows) == 0:
            return
        goals = self.scenario.vehicle_goal[vehicles]
        texts = [f"vehicle {v} arrived at goal {g}" for v, g in zip(vehicles, goals, strict=True)]
        self.send("/events/arrivals", steps[rows], rr.TextLog.columns(text=texts, level=["INFO"] * len(texts)))

    def send_costs(self, steps: np.ndarray, costs: np.ndarray, chosen: np.ndarray, positions: np.ndarray) -> None:
        """Contours, bar charts and chosen terms of the recorded vehicles.

        costs (s, 4, c, N), chosen (s, c), positions (s, c, 2) of the c recorded vehicles.
        """
        s, _, c, n = costs.shape
        radius = self.planner.contour_radius
        picked = np.take_along_axis(costs, chosen[:, None, :, None], axis=3)[..., 0]  # (s, 4, c)
        for j, i in enumerate(self.cost_vehicles):
            centre = positions[:, j]  # (s, 2)
            points = centre[:, None, :] + radius * self.directions[None]  # (s, N, 2)
            composite = costs[:, 3, j]  # (s, N)
            radii = np.where(np.arange(n)[None] == chosen[:, j, None], 0.12, 0.06) * radius
            self.send(
                f"/world/contour/{i}",
                steps,
                rr.Points2D.columns(
                    positions=points.reshape(-1, 2), colors=cost_colours(composite).reshape(-1, 3), radii=radii.ravel()
                ).partition(np.full(s, n)),
            )
            self.send(
                f"/world/contour/{i}/chosen",
                steps,
                rr.Arrows2D.columns(origins=centre, vectors=radius * self.directions[chosen[:, j]]),
            )
            for t, term in enumerate(TERMS):
                values = rr.ComponentColumn(rr.BarChart.descriptor_values(), ArrowBatch(tensor_rows(costs[:, t, j])))
                self.send(f"/costs/{i}/{term}", steps, [values])
                self.send(f"/chosen/{i}/{term}", steps, rr.Scalars.columns(scalars=picked[:, t, j]))
