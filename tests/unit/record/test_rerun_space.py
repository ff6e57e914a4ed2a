"""troop.record.rerun: an aerial run (scenario.dimensions 3) in run.rrd, read back with
`rr.chunk.RrdReader` and checked with `rerun rrd verify`.

The tiny aerial world: one vehicle from (0, -10, 4) toward (0, 10, 12), two obstacles at
(3, -4, 5) of width 1 and (-3, 4, 11) of width 2, cores of half their widths, in the aerial
workspace [-15, 15] x [-15, 15] x [0, 16]. It is drawn twice: in 3-D under /space and as its
top view (the x-y projection) under /world, the way a run in the plane is.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from support.rrd import blueprint_parts, entities, read, read_points, static_rows, verify
from support.runs import Run, composed, record

from troop.app.recorders import make_header
from troop.core.planners import make_planner
from troop.core.scenario import build_scenario
from troop.core.space import contour_angles, contour_directions
from troop.log_contract import RECORDING_FILE
from troop.record.recorder import RunHeader
from troop.record.rerun.decision import cost_axis
from troop.record.rerun.drawing import PLANE, SPACE, drawings
from troop.record.rerun.static import log_cost_styles, log_world

TINY = (
    "scenario=aerial",
    "scenario.starts=[[0,-10,4]]",
    "scenario.goals=[[0,10,12]]",
    "scenario.vehicle_goal=[0]",
    "scenario.obstacles.count=0",
    "scenario.obstacles.fixed=[{centre:[3,-4,5],weight:5,width:1},{centre:[-3,4,11],weight:6,width:2}]",
    "scenario.core_radius=0.5",
    "record.map_cells=20",
)
CENTRES = np.array([[3.0, -4.0, 5.0], [-3.0, 4.0, 11.0]])
NAMES = {"bounds", "obstacles", "obstacles/width", "obstacles/core", "goals", "goals/tolerance"}
PER_STEP = {"vehicles", "vehicles/heading", "trails", "contour/0", "contour/0/chosen"}
Logger = Callable[[rr.RecordingStream, RunHeader], None]


def rgba(r: int, g: int, b: int, a: int = 255) -> int:
    """A colour as Rerun stores it: 0xRRGGBBAA."""
    return (r << 24) | (g << 16) | (b << 8) | a


def header_of(*overrides: str) -> RunHeader:
    config, resolved = composed(*overrides)
    scenario = build_scenario(config.scenario, config.seed)
    return make_header(config, scenario, make_planner(config.planner, scenario), resolved, "test")


def logged(path: Path, header: RunHeader, *loggers: Logger) -> Path:
    """A recording of what `loggers` log of `header`, written to `path`."""
    stream = rr.RecordingStream("troop", recording_id="test")
    stream.save(str(path))
    for log in loggers:
        log(stream, header)
    stream.disconnect()
    return path


def static_of(path: Path, entity: str) -> dict[str, object]:
    """The last static row of `entity`, without its row id."""
    (*_, row) = static_rows(path, entity)
    return {key: value for key, value in row.items() if not key.startswith("rerun.")}


def drawn(path: Path) -> set[str]:
    """The entities of the two spatial roots."""
    return {e for e in entities(path) if e.split("/")[1] in ("world", "space")}


def rrd(run: Run) -> Path:
    assert run.folder is not None
    return run.folder / RECORDING_FILE


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """The tiny aerial world, 12 steps (none arrives) sent in blocks of 5."""
    config, resolved = composed(*TINY, "scenario.max_steps=12", "record.block_steps=5")
    return record(config, resolved, tmp_path_factory.mktemp("tiny"), rrd=True)


# --- the drawings --------------------------------------------------------------------------


def test_the_plane_has_one_drawing_an_aerial_run_its_top_view_and_3d() -> None:
    assert drawings(header_of("scenario.max_steps=3")) == (PLANE,)
    assert drawings(header_of(*TINY, "scenario.max_steps=3")) == (PLANE, SPACE)
    points = np.array([[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]])  # (1, 2, 3)
    np.testing.assert_array_equal(PLANE.at(points), [[[1.0, 2.0], [4.0, 5.0]]])
    np.testing.assert_array_equal(SPACE.at(points), points)
    assert PLANE.entity("trails") == "/world/trails" and SPACE.entity("trails") == "/space/trails"
    assert PLANE.order(30.0) == {"draw_order": 30.0} and SPACE.order(30.0) == {}


# --- the static world ----------------------------------------------------------------------


def test_a_tiny_aerial_world_is_logged_in_3d_and_as_its_top_view(tmp_path: Path) -> None:
    path = logged(tmp_path / "world.rrd", header_of(*TINY), log_world)
    assert drawn(path) == (
        {"/world", "/world/map", "/space"}
        | {f"/world/{name}" for name in NAMES}
        | {f"/space/{name}" for name in NAMES}
    )
    assert static_of(path, "/space") == {"ViewCoordinates:xyz": [[3, 5, 1]]}  # right-handed, z up
    assert static_of(path, "/world") == {"Transform3D:scale": [[1.0, -1.0, 1.0]]}
    space = static_of(path, "/space/obstacles")
    np.testing.assert_allclose(space["Points3D:positions"], CENTRES)
    assert space["Points3D:labels"] == ["c=5.0 v=1.0", "c=6.0 v=2.0"]
    assert space["Points3D:show_labels"] == [False]  # on hover: they would hide the spheres
    top = static_of(path, "/world/obstacles")
    np.testing.assert_allclose(top["Points2D:positions"], CENTRES[:, :2])
    assert "Points2D:show_labels" not in top
    for name, sizes, colour, alpha in (
        ("width", [1.0, 2.0], (180, 180, 180), 40),
        ("core", [0.5, 1.0], (255, 80, 80), 100),
    ):
        sphere = static_of(path, f"/space/obstacles/{name}")
        np.testing.assert_allclose(sphere["Ellipsoids3D:centers"], CENTRES)
        np.testing.assert_allclose(sphere["Ellipsoids3D:half_sizes"], np.repeat([sizes], 3, 0).T)
        assert sphere["Ellipsoids3D:colors"] == [rgba(*colour, alpha)]  # translucent
        assert sphere["Ellipsoids3D:fill_mode"] == [rr.components.FillMode.Solid.value]
        circle = static_of(path, f"/world/obstacles/{name}")
        np.testing.assert_allclose(circle["Ellipses2D:centers"], CENTRES[:, :2])
        np.testing.assert_allclose(circle["Ellipses2D:half_sizes"], np.repeat([sizes], 2, 0).T)
        assert circle["Ellipses2D:colors"] == [rgba(*colour)]
    box = static_of(path, "/space/bounds")
    assert box["Boxes3D:centers"] == [[0.0, 0.0, 8.0]] and box["Boxes3D:half_sizes"] == [
        [15.0, 15.0, 8.0]
    ]
    assert box["Boxes3D:fill_mode"] == [rr.components.FillMode.MajorWireframe.value]
    assert static_of(path, "/world/bounds")["Boxes2D:half_sizes"] == [[15.0, 15.0]]
    assert static_of(path, "/space/goals")["Points3D:positions"] == [[0.0, 10.0, 12.0]]
    assert static_of(path, "/world/goals")["Points2D:positions"] == [[0.0, 10.0]]
    tolerance = static_of(path, "/space/goals/tolerance")
    assert tolerance["Ellipsoids3D:half_sizes"] == [[1.0, 1.0, 1.0]]  # goal_tolerance, a sphere
    assert "Ellipsoids3D:fill_mode" not in tolerance  # the default: a wireframe


def test_a_world_in_the_plane_has_no_3d_drawing(tmp_path: Path) -> None:
    path = logged(tmp_path / "plane.rrd", header_of("scenario.max_steps=3"), log_world)
    assert drawn(path) == {"/world", "/world/map"} | {f"/world/{name}" for name in NAMES}
    assert "Boxes2D:half_sizes" in static_of(path, "/world/bounds")


def test_the_bar_charts_of_a_3d_contour_are_over_the_direction_index(tmp_path: Path) -> None:
    header = header_of(*TINY, "scenario.max_steps=3")
    assert header.contour is not None
    n = len(header.contour.headings)
    path = logged(tmp_path / "costs.rrd", header, log_cost_styles)
    abscissa = static_of(path, "/costs/0/goal")["BarChart:abscissa"]
    assert abscissa[0]["buffer"] == list(range(n))  # m = 0..N-1
    assert cost_axis(header)[1] == f" (direction index m = 0..{n - 1})"
    assert {"/world/contour/0", "/world/contour/0/chosen", "/space/contour/0/chosen"} <= drawn(path)
    plane = header_of("scenario.max_steps=3")
    assert cost_axis(plane)[1] == ""  # theta_m in degrees, as the paper's Fig. 8
    path = logged(tmp_path / "plane.rrd", plane, log_cost_styles)
    degrees = static_of(path, "/costs/0/goal")["BarChart:abscissa"][0]["buffer"]
    np.testing.assert_allclose(degrees, np.degrees(contour_angles(72)), rtol=1e-6)


# --- the steps -----------------------------------------------------------------------------


def test_the_tiny_run_is_drawn_in_both_views_every_step(tiny: Run) -> None:
    path = rrd(tiny)
    verify(path)
    names = NAMES | PER_STEP
    assert drawn(path) == {f"{d.root}/{name}" for d in (PLANE, SPACE) for name in names} | {
        "/world",
        "/space",
        "/world/map",
    }
    K, fed = tiny.tally.steps, tiny.kept.positions.astype(np.float32)  # (K+1, 1, 3)
    assert K == 12 and fed.shape == (13, 1, 3)
    steps, points = read(path, "/space/vehicles", "Points3D:positions")
    assert steps.tolist() == list(range(K + 1))
    np.testing.assert_array_equal(np.array([p.as_py() for p in points], np.float32), fed)
    _, top = read_points(path, "/world/vehicles", "Points2D:positions")
    np.testing.assert_array_equal(top, fed[..., :2])


def test_heading_arrows_are_the_unit_vectors_and_their_projections(tiny: Run) -> None:
    path, r = rrd(tiny), tiny.scenario.vehicle_radius
    headings = np.stack([step.headings for step in tiny.kept.steps])  # (K+1, 1, 3)
    np.testing.assert_allclose(np.linalg.norm(headings, axis=-1), 1.0)
    _, vectors = read(path, "/space/vehicles/heading", "Arrows3D:vectors")
    space = np.array([v.as_py() for v in vectors], np.float32)
    np.testing.assert_allclose(space, 3.0 * r * headings, rtol=1e-6)
    _, origins = read(path, "/space/vehicles/heading", "Arrows3D:origins")
    np.testing.assert_array_equal(
        np.array([o.as_py() for o in origins], np.float32), tiny.kept.positions.astype(np.float32)
    )
    _, flat = read_points(path, "/world/vehicles/heading", "Arrows2D:vectors")
    np.testing.assert_allclose(flat, 3.0 * r * headings[..., :2], rtol=1e-6)


def test_3d_trails_join_consecutive_poses_across_blocks(tiny: Run) -> None:
    path, fed = rrd(tiny), tiny.kept.positions.astype(np.float32)
    steps, strips = read(path, "/space/trails", "LineStrips3D:strips")
    assert steps.tolist() == list(range(1, len(fed)))  # none at k = 0
    for k in (1, 4, 5, 6, len(fed) - 1):  # blocks of 5: k = 5 starts the second
        segments = np.array(strips[k - 1].as_py(), dtype=np.float32)  # (1, 2, 3)
        np.testing.assert_array_equal(segments[:, 0], fed[k - 1])
        np.testing.assert_array_equal(segments[:, 1], fed[k])
    _, flat = read(path, "/world/trails", "LineStrips2D:strips")
    np.testing.assert_array_equal(np.array(flat[5].as_py())[:, 1], fed[6][:, :2])


def test_the_contour_is_a_sphere_of_lattice_points_around_the_vehicle(tiny: Run) -> None:
    path, planner = rrd(tiny), tiny.header.contour
    assert planner is not None
    n, r = len(planner.headings), planner.radius
    sphere = r * contour_directions(n, 3)  # (N, 3)
    steps, rows = read(path, "/space/contour/0", "Points3D:positions")
    _, flat = read(path, "/world/contour/0", "Points2D:positions")
    _, arrows = read(path, "/space/contour/0/chosen", "Arrows3D:vectors")
    assert steps.tolist() == list(range(tiny.tally.steps))  # none at the final pose
    for k in steps:
        centre = tiny.kept.positions[k, 0]
        points = np.array(rows[k].as_py())
        assert points.shape == (n, 3)
        np.testing.assert_allclose(points, centre + sphere, atol=1e-5)
        np.testing.assert_allclose(np.array(flat[k].as_py()), (centre + sphere)[:, :2], atol=1e-5)
        chosen = int(tiny.kept.costs[k].chosen[0])
        np.testing.assert_allclose(arrows[k].as_py(), [sphere[chosen]], atol=1e-5)


def test_the_3d_view_and_the_top_view_are_side_by_side(tiny: Run) -> None:
    views, containers = blueprint_parts(rrd(tiny))
    by_name = {view["display_name"][0]: key for key, view in views.items()}
    space = views[by_name["Troop in 3-D"]]
    assert (space["class_identifier"], space["space_origin"]) == (["3D"], ["/space"])
    top = "Top view (x-y) on the slice of M_p at z = 8"  # the map: M_p at mid-height
    assert views[by_name[top]]["class_identifier"] == ["2D"]
    assert "Troop on the obstacle map M_p" not in by_name
    horizontal = rr.blueprint.components.ContainerKind.Horizontal.value
    (root,) = [
        c
        for c in containers.values()
        if c["contents"][:2] == [by_name["Troop in 3-D"], by_name[top]]
    ]
    assert root["container_kind"] == [horizontal]
    n = len(tiny.header.contour.headings) if tiny.header.contour is not None else 0
    assert f"goal (direction index m = 0..{n - 1})" in by_name


# --- moving obstacles in 3-D ---------------------------------------------------------------


def test_moving_obstacles_move_their_spheres_and_leave_3d_trails(tmp_path: Path) -> None:
    moving = (
        "scenario.obstacles.motion=constant_velocity",
        "scenario.obstacles.speed_range=[0.1,0.1]",
    )
    config, resolved = composed(*TINY, *moving, "scenario.max_steps=8", "record.block_steps=3")
    run = record(config, resolved, tmp_path, rrd=True)
    path = rrd(run)
    verify(path)
    true = np.array(
        [step.obstacles.centres for step in run.kept.steps if step.obstacles is not None]
    )  # (K+1, 2, 3)
    assert true.shape == (9, 2, 3) and not np.allclose(true[0], true[-1])
    for entity, component in (
        ("/space/obstacles", "Points3D:positions"),
        ("/space/obstacles/width", "Ellipsoids3D:centers"),
        ("/space/obstacles/core", "Ellipsoids3D:centers"),
    ):
        steps, rows = read(path, entity, component)
        assert steps.tolist() == list(range(9)), entity
        got = np.array([row.as_py() for row in rows], np.float32)
        np.testing.assert_array_equal(got, true.astype(np.float32))
    _, flat = read_points(path, "/world/obstacles", "Points2D:positions")
    np.testing.assert_array_equal(flat, true[..., :2].astype(np.float32))
    sizes = static_of(path, "/space/obstacles/width")["Ellipsoids3D:half_sizes"]
    np.testing.assert_allclose(sizes, [[1.0] * 3, [2.0] * 3])  # static: only the centres move
    steps, strips = read(path, "/space/obstacles/trails", "LineStrips3D:strips")
    assert steps.tolist() == list(range(1, 9))
    segments = np.array(strips[3].as_py(), np.float32)  # k = 4, across the first block edge
    np.testing.assert_array_equal(segments[:, 0], true[3].astype(np.float32))
    np.testing.assert_array_equal(segments[:, 1], true[4].astype(np.float32))
