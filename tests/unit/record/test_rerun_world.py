"""troop.record.rerun: the unknown, changing world in run.rrd (sensing range, what the troop
knows, moving obstacles), read back with `rr.chunk.RrdReader` and `rerun rrd verify`.

The hand-made run: one vehicle going straight north from (0, -10) at 0.5 per step (w_obstacle
0, no perturbation: pose k is (0, -10 + k/2)) past two obstacles at (3, -4) and (-3, 4), with a
sensing range of 4 (eq. 13: in range while 9 + (y - y_j)^2 <= 16, |y - y_j| <= sqrt 7). So the
first is in range at steps 7..17 (y = -6.5..-1.5), the second at 23..33 (y = 1.5..6.5), and
the vehicle arrives within 1.0 of (0, 10) at step 38.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support.rrd import entities, read, read_points, static_rows, verify
from support.runs import Run, composed, record

from troop.core.sensing import KnownObstacles
from troop.core.world import Obstacles
from troop.log_contract import RECORDING_FILE
from troop.record.rerun.known import troop_view
from troop.record.rerun.maps import DRIFT
from troop.record.rerun.sensing import IN_RANGE_COLOUR

HAND = (
    "scenario=unknown",
    "scenario.starts=[[0,-10]]",
    "scenario.goals=[[0,10]]",
    "scenario.vehicle_goal=[0]",
    "scenario.obstacles.count=0",
    "scenario.obstacles.fixed=[{centre:[3,-4],weight:5,width:1},{centre:[-3,4],weight:6,width:1.5}]",
    "scenario.step_range=[0.5,0.5]",
    "planner.w_obstacle=0",
    "planner.perturbation.enabled=false",
    "record.map_cells=40",
    "record.block_steps=10",
)
FIRST_SEEN, SECOND_SEEN, ARRIVAL = 7, 23, 38
SENSING = {"/world/sensing/range", "/world/sensing/in_range"}
KNOWN = {"/known", "/known/map", "/known/obstacles", "/known/obstacles/width"}
MOVING = {"/world/obstacles/trails"}


def rrd(run: Run) -> Path:
    assert run.folder is not None
    return run.folder / RECORDING_FILE


def run_of(folder: Path, *overrides: str) -> Run:
    config, resolved = composed(*overrides)
    return record(config, resolved, folder, rrd=True)


def images(path: Path, entity: str, shape: tuple[int, int]) -> tuple[list[int], np.ndarray]:
    """The steps at which a map image was logged and the (images, rows, cols) float32 fields."""
    steps, rows = read(path, entity, "DepthImage:buffer")
    fields = [np.frombuffer(bytes(row.values[0].as_py()), np.float32) for row in rows]
    return steps.tolist(), np.array(fields).reshape(len(rows), *shape)


def true_obstacles(run: Run) -> list[Obstacles]:
    """The obstacles (true centres) at every pose the loop handed out."""
    found = [step.obstacles for step in run.kept.steps]
    assert all(obstacles is not None for obstacles in found)
    return [obstacles for obstacles in found if obstacles is not None]


@pytest.fixture(scope="module")
def hand(tmp_path_factory: pytest.TempPathFactory) -> Run:
    return run_of(tmp_path_factory.mktemp("hand"), *HAND)


@pytest.fixture(scope="module")
def moving(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """two_groups' obstacles moving, 60 steps in blocks of 7, a coarse map."""
    overrides = ("scenario=moving", "seed=3", "scenario.max_steps=60", "record.block_steps=7")
    return run_of(tmp_path_factory.mktemp("moving"), *overrides, "record.map_cells=50")


# --- which entities exist ------------------------------------------------------------------


def test_the_new_entities_exist_exactly_when_their_options_are_on(tmp_path: Path) -> None:
    short = ("seed=3", "scenario.max_steps=4", "record.map_cells=20")
    found = {
        name: entities(rrd(run_of(tmp_path / name, *short, *overrides)))
        for name, overrides in {
            "full": (),
            "unknown": ("scenario=unknown",),
            "moving": ("scenario=moving",),
            "noise": ("sensing.position_noise=0.3",),
            "own": ("sensing=local", "sensing.memory=own", "sensing.position_noise=0.3"),
        }.items()
    }
    new = SENSING | KNOWN | MOVING
    assert found["full"] & new == set()
    assert found["unknown"] & new == SENSING | KNOWN
    assert found["moving"] & new == MOVING
    assert found["noise"] & new == KNOWN  # no range: nothing to circle, no M_l
    assert found["own"] & new == SENSING | KNOWN
    assert found["full"] == found["moving"] - MOVING  # the same paths, moving ones per step
    both = ("scenario=unknown", "scenario.obstacles.motion=constant_velocity")
    path = rrd(run_of(tmp_path / "both", *short, *both))
    assert entities(path) & new == new
    verify(path)


def test_a_static_world_keeps_its_obstacles_and_map_static(tmp_path: Path) -> None:
    run = run_of(tmp_path, "seed=3", "scenario.max_steps=4", "record.map_cells=20")
    (obstacles,) = static_rows(rrd(run), "/world/obstacles")
    np.testing.assert_allclose(
        obstacles["Points2D:positions"], run.scenario.world.obstacles.centres, rtol=1e-6
    )
    assert len(static_rows(rrd(run), "/world/map")) == 1  # once, at the start


# --- the hand-made run: sensing range, M_l, the known map -----------------------------------


def test_the_hand_made_run_goes_straight_north(hand: Run) -> None:
    k = np.arange(ARRIVAL + 1)
    assert hand.tally.steps == ARRIVAL and hand.tally.all_arrived
    np.testing.assert_allclose(hand.kept.positions[:, 0, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(hand.kept.positions[:, 0, 1], -10 + 0.5 * k, atol=1e-12)
    verify(rrd(hand))


def test_sensing_circles_follow_the_vehicle_and_m_l_joins_it_to_the_obstacles_in_range(
    hand: Run,
) -> None:
    path, positions = rrd(hand), hand.kept.positions.astype(np.float32)
    steps, centres = read_points(path, "/world/sensing/range", "Ellipses2D:centers")
    assert steps.tolist() == list(range(ARRIVAL + 1))
    np.testing.assert_array_equal(centres[:, 0], positions[:, 0])
    (style,) = static_rows(path, "/world/sensing/range")
    assert style["Ellipses2D:half_sizes"] == [[4.0, 4.0]]  # sensing.range, one per vehicle
    steps, strips = read(path, "/world/sensing/in_range", "LineStrips2D:strips")
    assert steps.tolist() == list(range(ARRIVAL + 1))
    first, second = [3.0, -4.0], [-3.0, 4.0]
    for k, row in zip(steps, strips, strict=True):
        expected = [first] if 7 <= k <= 17 else [second] if 23 <= k <= 33 else []
        segments = row.as_py()
        assert [end for _, end in segments] == expected, k
        for start, _ in segments:
            np.testing.assert_array_equal(start, positions[k, 0])


def test_the_known_map_changes_at_each_discovery_and_ends_as_the_true_map(hand: Run) -> None:
    path, header = rrd(hand), hand.header
    true_map = header.obstacle_map.values
    steps, fields = images(path, "/known/map", true_map.shape)
    assert steps == [0, FIRST_SEEN, SECOND_SEEN]  # logged only when the known set changed
    o = hand.scenario.world.obstacles
    first = Obstacles(o.centres[:1], o.weights[:1], o.widths[:1])
    assert not fields[0].any()  # nothing known at step 0
    np.testing.assert_array_equal(fields[1], header.field_of(first))
    # the peak c = 5, v = 1 at (3, -4) alone: cell centres are at -14.625 + 0.75 i, the nearest
    # ones 0.375 off in x and 0.125 in y
    assert fields[1].max() == pytest.approx(5.0 * np.exp(-(0.375**2 + 0.125**2)), rel=1e-6)
    assert np.abs(fields[1] - true_map).max() > 1.0  # the second peak is missing
    np.testing.assert_array_equal(fields[2], true_map)  # everything known: the true map
    (style,) = static_rows(path, "/known/map")
    assert style["DepthImage:depth_range"] == [[0.0, float(true_map.max())]]  # the true colours


def test_known_obstacles_are_marked_cyan_while_sensed_and_white_once_remembered(
    hand: Run,
) -> None:
    path = rrd(hand)
    steps, rows = read(path, "/known/obstacles", "Points2D:positions")
    _, colours = read(path, "/known/obstacles", "Points2D:colors")
    cyan, white = (int.from_bytes(bytes([*c, 255]), "big") for c in (IN_RANGE_COLOUR, (255,) * 3))
    for k, row, colour in zip(steps, rows, colours, strict=True):
        known = [] if k < FIRST_SEEN else [[3.0, -4.0]] if k < SECOND_SEEN else [[3, -4], [-3, 4]]
        assert row.as_py() == known, k
        sensed = [7 <= k <= 17, 23 <= k <= 33][: len(known)]
        assert colour.as_py() == [cyan if now else white for now in sensed], k
    _, half_sizes = read(path, "/known/obstacles/width", "Ellipses2D:half_sizes")
    assert half_sizes[-1].as_py() == [[1.0, 1.0], [1.5, 1.5]]  # v_i, no noise: not widened


def test_the_troop_view_averages_the_estimates_of_the_vehicles_that_know_an_obstacle() -> None:
    known = KnownObstacles(
        known=np.array([[True, False, False], [True, True, False]]),
        centres=np.array([[[0.0, 0.0], [9.0, 9.0], [5.0, 5.0]], [[2.0, 4.0], [1.0, 1.0], [7, 7]]]),
        widths=np.array([[1.0, 9.0, 2.0], [2.0, 3.0, 4.0]]),
        weights=np.array([1.0, 2.0, 3.0]),
    )
    shown, obstacles = troop_view(known)
    assert shown.tolist() == [True, True, False]
    np.testing.assert_array_equal(obstacles.centres[shown], [[1.0, 2.0], [1.0, 1.0]])
    np.testing.assert_array_equal(obstacles.widths[shown], [1.5, 3.0])
    shared = KnownObstacles(known.known, known.centres[1], known.widths[1], known.weights)
    _, same = troop_view(shared)  # one estimate for the troop: as it is
    np.testing.assert_array_equal(same.centres, known.centres[1])


# --- moving obstacles ------------------------------------------------------------------------


def test_moving_obstacles_are_drawn_at_every_step_with_their_trails(moving: Run) -> None:
    path = rrd(moving)
    verify(path)
    true = np.stack([obstacles.centres for obstacles in true_obstacles(moving)])
    assert len(true) == 61 and np.abs(true[-1] - true[0]).max() > 0.5  # they moved
    for entity, component in (
        ("/world/obstacles", "Points2D:positions"),
        ("/world/obstacles/core", "Ellipses2D:centers"),
        ("/world/obstacles/width", "Ellipses2D:centers"),
    ):
        steps, centres = read_points(path, entity, component)
        assert steps.tolist() == list(range(61))
        np.testing.assert_array_equal(centres, true.astype(np.float32))
    steps, strips = read(path, "/world/obstacles/trails", "LineStrips2D:strips")
    assert steps.tolist() == list(range(1, 61))  # none at k = 0
    for k in (1, 7, 8, 60):  # inside a block and across block edges
        segments = np.array(strips[k - 1].as_py(), dtype=np.float32)  # (n, 2, 2)
        np.testing.assert_array_equal(segments[:, 0], true[k - 1].astype(np.float32))
        np.testing.assert_array_equal(segments[:, 1], true[k].astype(np.float32))


def test_the_true_map_is_redrawn_once_an_obstacle_has_drifted_a_quarter_width(
    moving: Run,
) -> None:
    header = moving.header
    steps, fields = images(rrd(moving), "/world/map", header.obstacle_map.values.shape)
    true = true_obstacles(moving)
    widths = header.scenario.world.obstacles.widths
    assert steps[0] == 0 and 2 < len(steps) < 61
    drawn = 0
    for k, obstacles in enumerate(true):
        moved = np.linalg.norm(obstacles.centres - true[steps[drawn]].centres, axis=1)
        if drawn + 1 < len(steps) and k == steps[drawn + 1]:
            assert np.any(moved > DRIFT * widths), k
            drawn += 1
        else:
            assert np.all(moved <= DRIFT * widths), k
    for k, field in zip(steps, fields, strict=True):
        np.testing.assert_array_equal(field, header.field_of(true[k]))
