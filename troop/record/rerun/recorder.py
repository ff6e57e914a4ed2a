"""`run.rrd`: the run as a Rerun recording with a default blueprint (the paper's Figs. 6-9).

Timelines `step` (k) and `sim_time` (k dt). Static entities are logged once at the start
(`static`), the rest is sent as columns, a block of steps at a time (`scale`); poses for every
vehicle (a large troop's at every k-th step, trails of some: `scale`), costs for the header's
`cost_vehicles` only, at every step.

  /world                       flips y (2-D views draw y down): the space of the map view
  /world/map                   M_p (eq. 12) as a colour-mapped depth image in world units
  /world/bounds                the workspace
  /world/obstacles             centres labelled with c_i and v_i; /width and /core circles
  /world/goals                 goal points; /tolerance circles around each vehicle's target
  /world/vehicles              positions at step k, coloured by group; /heading arrows
  /world/trails                one segment per trailed vehicle per drawn step (from the start to
                               the cursor)
  /world/contour/{i}           vehicle i's N contour points coloured by composite cost (Step 5);
                               the chosen one larger, with an arrow /chosen to it
  /world/decision/{i}/{name}   a planner without a contour: its decision's arrows (`decision`)
  /costs/{i}/{term}            the weighted terms at step k as bar charts over theta_m (Fig. 8),
                               or over the decision's entries
  /chosen/{i}/{term}           the chosen direction's terms over the steps (Fig. 7), or what
                               `decision.chosen_values` takes of the entries
  /separation/min              the smallest inter-vehicle distance; /safe_distance, /contact
  /events/arrivals             one text line per arrival
  /run/status                  complete or incomplete and why (also the recording property `status`)

With moving obstacles, the sensing range or partial knowledge on, their layers add entities
(`moving`, `sensing`, `known`); with those options off the recording is as above.

An aerial run (scenario.dimensions 3) is drawn twice (`drawing`): /world is its top view, the
x-y projection of every point above (the map there is M_p's slice at z = ObstacleMap.height),
and /space is the 3-D view with the same entities (z up; bounds, obstacles as Ellipsoids3D
/width spheres, translucent, and /core ones, goals and /tolerance spheres, vehicles, /heading
Arrows3D, trails as LineStrips3D, contours on their spheres; moving obstacles per step). The
bar charts are then over the direction index m = 0..N-1 of the contour's lattice.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr

from troop.config.schema import RecordConfig
from troop.core.geometry import sample_contour
from troop.core.space import heading_vectors
from troop.core.state import StepRecord
from troop.log_contract import TERMS
from troop.record.recorder import RunHeader, RunOutcome
from troop.record.rerun.arrow import column, tensor_rows, trail_column
from troop.record.rerun.blueprint import blueprint
from troop.record.rerun.decision import chosen_values, decision_arrows
from troop.record.rerun.drawing import drawings
from troop.record.rerun.known import KnownLayer
from troop.record.rerun.layer import Layer, Send
from troop.record.rerun.moving import MovingLayer
from troop.record.rerun.scale import BLOCK_BYTES, block_full, filled_to, pose_every, trailed
from troop.record.rerun.sensing import RangeLayer
from troop.record.rerun.sinks import sinks
from troop.record.rerun.static import log_cost_styles, log_status, log_styles, log_world
from troop.record.rerun.style import cost_colours

logger = logging.getLogger("troop")
APPLICATION_ID = "troop"
FLUSH_SECONDS = 30.0  # at close, how long a slow live viewer may take to receive the rest


@dataclass(frozen=True)
class PendingStep:
    """A step kept until its block is sent; costs of the recorded vehicles only."""

    step: int
    positions: np.ndarray  # (m, D)
    headings: np.ndarray  # (m,) angles in the plane, (m, 3) unit vectors in 3-D
    arrived: np.ndarray  # (m,) bool
    costs: np.ndarray | None  # (4, c, N) float32 in TERMS order; None at the final pose
    chosen: np.ndarray | None  # (c,)
    min_separation: float

    @property
    def nbytes(self) -> int:
        """What holding it takes (its arrays)."""
        arrays = (self.positions, self.headings, self.arrived, self.costs, self.chosen)
        return sum(a.nbytes for a in arrays if a is not None)


def optional_layers(header: RunHeader, send: Send) -> list[Layer]:
    """The parts of the recording whose options are on (`layer`): moving obstacles, the sensing
    range, what the troop knows."""
    found: list[Layer] = []
    if header.scenario.world.moving:
        found.append(MovingLayer(header, send))
    if header.sensing.range is not None:
        found.append(RangeLayer(header, send))
    if not header.sensing.full:
        found.append(KnownLayer(header, send))
    return found


class RerunRecorder:
    """Streams a run to `path` (an .rrd) and/or a live viewer (`record.viewer`)."""

    def __init__(
        self, record: RecordConfig, path: Path | None, block_bytes: int = BLOCK_BYTES
    ) -> None:
        """`block_bytes`: what a block to a file alone fills up to (`scale`)."""
        self.settings = record
        self.path = path
        self.block_steps = max(record.block_steps, 1)
        self.block_bytes = filled_to(record, block_bytes)
        self.pending: list[PendingStep] = []
        self.held = 0  # the pending steps' bytes
        self.previous: PendingStep | None = None  # the last step sent (for arrivals)
        self.trail_end: np.ndarray | None = None  # (t, D) the trailed vehicles' last drawn pose
        self.layers: list[Layer] = []  # the optional parts (`optional_layers`), from start on
        self.timed: tuple[np.ndarray, list[rr.TimeColumn]] | None = None  # the last `times`

    def start(self, header: RunHeader) -> None:
        """Open the file and/or the viewer (UserError if a viewer cannot be reached) and log the
        static content."""
        self.header = header
        self.every = pose_every(self.settings.every, header.scenario.n_vehicles)
        self.trailed = trailed(header.scenario.n_vehicles)
        self.drawings = drawings(header)
        self.contour = header.contour
        if self.contour is not None:
            self.directions = self.contour.directions  # (N, D)
        self.stream = rr.RecordingStream(APPLICATION_ID, recording_id=header.recording_id)
        try:
            self.stream.set_sinks(
                *sinks(self.settings, self.path), default_blueprint=blueprint(header)
            )
            self.stream.send_recording_name(header.recording_id)
            log_world(self.stream, header)
            log_styles(self.stream, header)
            log_cost_styles(self.stream, header)
            log_status(self.stream, header, None)
            self.layers = optional_layers(header, self.send)
            for layer in self.layers:
                layer.start(self.stream)
        except BaseException:
            self.stream.disconnect()  # never closed by the lifecycle: start did not return
            raise

    def record(self, step: StepRecord) -> None:
        costs = chosen = None
        if step.costs is not None:
            rows = self.header.cost_vehicles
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
        self.held += pending.nbytes + sum(layer.keep(step) for layer in self.layers)
        if block_full(len(self.pending), self.held, self.block_steps, self.block_bytes):
            self.send_block()

    def close(self, outcome: RunOutcome) -> None:
        """Send what is pending and the final status, then finish the file and the stream."""
        try:
            self.send_block()
            if self.previous is not None and self.previous.step % self.every:
                self.draw([self.previous])  # the final pose, whatever `every` says
            log_status(self.stream, self.header, outcome)
            self.stream.flush(timeout_sec=FLUSH_SECONDS)
        except RuntimeError as error:  # a live viewer that went away: the file is still finished
            logger.warning(f"the Rerun stream was not fully delivered: {error}")
        finally:
            self.stream.disconnect()

    def send_block(self) -> None:
        """Send the pending steps: one block of columns per entity (the vehicles at the steps
        drawn, every `every`-th)."""
        block, self.pending, self.held = self.pending, [], 0
        if not block:
            return
        steps = np.array([p.step for p in block])
        positions = np.stack([p.positions for p in block]).astype(np.float32)  # (s, m, D)
        self.draw([p for p in block if p.step % self.every == 0])
        self.send_separation(steps, np.array([p.min_separation for p in block]))
        arrived = np.stack([p.arrived for p in block])
        self.send_arrivals(steps, arrived)
        costed = [p.costs is not None for p in block]
        if any(costed) and len(self.header.cost_vehicles):
            self.send_costs(
                steps[costed],
                np.stack([p.costs for p in block if p.costs is not None]),
                np.stack([p.chosen for p in block if p.chosen is not None]),
                positions[costed][:, self.header.cost_vehicles],
                ~arrived[costed][:, self.header.cost_vehicles],
            )
        for layer in self.layers:
            layer.send_block(steps, positions)
        self.previous = block[-1]

    def draw(self, shown: list[PendingStep]) -> None:
        """The vehicles and the trails at the steps of `shown`."""
        if not shown:
            return
        steps = np.array([p.step for p in shown])
        positions = np.stack([p.positions for p in shown]).astype(np.float32)  # (s, m, D)
        self.send_vehicles(steps, positions, np.stack([p.headings for p in shown]))
        self.send_trails(steps, positions[:, self.trailed])

    def send(self, entity: str, steps: np.ndarray, columns: list[rr.ComponentColumn]) -> None:
        self.stream.send_columns(entity, self.times(steps), columns)

    def times(self, steps: np.ndarray) -> list[rr.TimeColumn]:
        """The timelines of `steps`, built once for the sends of a block that share them."""
        if self.timed is None or not np.array_equal(self.timed[0], steps):
            times = [
                rr.TimeColumn("step", sequence=steps),
                rr.TimeColumn("sim_time", duration=steps * self.header.scenario.dt),
            ]
            self.timed = (steps.copy(), times)
        return self.timed[1]

    def send_vehicles(self, steps: np.ndarray, positions: np.ndarray, headings: np.ndarray) -> None:
        """positions (s, m, D), headings (s, m) or (s, m, 3) of every vehicle, in every drawing:
        points and heading arrows 3 vehicle radii long (their x-y projections in a top view)."""
        s, m = positions.shape[:2]
        lengths = np.full(s, m)
        units = heading_vectors(headings.reshape(s * m, *headings.shape[2:]))  # (s m, D)
        vectors = 3.0 * self.header.scenario.vehicle_radius * units
        for d in self.drawings:
            flat = d.at(positions).reshape(-1, d.dims)
            vehicles = d.points.columns(positions=flat).partition(lengths)
            heading = d.arrows.columns(origins=flat, vectors=d.at(vectors)).partition(lengths)
            self.send(d.entity("vehicles"), steps, list(vehicles))
            self.send(d.entity("vehicles/heading"), steps, list(heading))

    def send_trails(self, steps: np.ndarray, positions: np.ndarray) -> None:
        """At each drawn step one segment per trailed vehicle from its last drawn pose (none at
        the first), in every drawing. positions (s, t, D)."""
        for d in self.drawings:
            previous = None if self.trail_end is None else d.at(self.trail_end)
            trails = trail_column(previous, steps, d.at(positions))
            if trails is not None:
                self.send(d.entity("trails"), trails[0], [trails[1]])
        self.trail_end = positions[-1]

    def send_separation(self, steps: np.ndarray, smallest: np.ndarray) -> None:
        """The smallest inter-vehicle distance per step, with the safe and contact distances."""
        if self.header.scenario.n_vehicles < 2:
            return
        self.send("/separation/min", steps, list(rr.Scalars.columns(scalars=smallest)))
        s = self.header.scenario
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
        goals = self.header.scenario.vehicle_goal[vehicles]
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
        """Contours (or decision arrows), bar charts and chosen terms of the c recorded vehicles.

        costs (s, 4, c, L), chosen (s, c), positions (s, c, D), moving (s, c): not yet arrived.
        """
        picked = chosen_values(self.header, costs, chosen)  # (s, 4, c)
        composite = TERMS.index("composite")
        arrows = [] if self.contour is not None else decision_arrows(self.header, costs)
        for j, i in enumerate(self.header.cost_vehicles):
            if self.contour is not None:
                self.send_contour(
                    i, steps, positions[:, j], costs[:, composite, j], chosen[:, j], moving[:, j]
                )
            for name, vectors in arrows:
                self.send_arrows(
                    f"decision/{i}/{name}",
                    steps,
                    positions[:, j],
                    vectors[:, j],
                    moving[:, j],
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
        """A vehicle's contour coloured by composite cost, the chosen point larger with an arrow,
        in every drawing (the x-y projection of the contour's sphere in a top view).

        centre (s, D), composite (s, N), chosen (s,), moving (s,): empty once it has arrived.
        """
        assert self.contour is not None, "a sampling planner's contour"
        n, r = composite.shape[1], self.contour.radius
        points = sample_contour(centre[moving], self.directions, r)  # (s', N, D)
        radii = np.where(np.arange(n)[None] == chosen[moving, None], 0.12 * r, 0.05 * r)
        colours = cost_colours(composite[moving]).reshape(-1, 3)
        for d in self.drawings:
            contour = d.points.columns(
                positions=d.at(points).reshape(-1, d.dims), colors=colours, radii=radii.ravel()
            )
            self.send(d.entity(f"contour/{vehicle}"), steps, list(contour.partition(moving * n)))
        vectors = r * self.directions[chosen]
        self.send_arrows(f"contour/{vehicle}/chosen", steps, centre, vectors, moving)

    def send_arrows(
        self,
        name: str,
        steps: np.ndarray,
        origins: np.ndarray,
        vectors: np.ndarray,
        moving: np.ndarray,
    ) -> None:
        """One arrow per step from origins (s, D) along vectors (s, D) in every drawing (entity
        `name` under its root); none once arrived."""
        for d in self.drawings:
            arrow = d.arrows.columns(origins=d.at(origins[moving]), vectors=d.at(vectors[moving]))
            self.send(d.entity(name), steps, list(arrow.partition(moving * 1)))
