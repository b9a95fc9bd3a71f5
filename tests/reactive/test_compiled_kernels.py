"""The compiled loops of the control period (``rip_opt/reactive/_kernels.c``) give the numpy code's floats.

The reference is the numpy code each loop replaces (range_sensor's edge and disk hits, distance's per-edge
query, local_freespace's clip), run on the same inputs with the loops switched off: every output must be the
same array, bit for bit, on random polygons (convex hulls, non-convex and multi-part shapes, walls), random
poses, disks the sensor may stand in, and query points on vertices.  Where the loops were not built the
tests are skipped, except under CI, whose install must build them.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

import rip_opt.reactive.distance as distance
import rip_opt.reactive.local_freespace as local_freespace
import rip_opt.reactive.range_sensor as range_sensor
from rip_opt.reactive.kernels import KERNELS, PURE_PYTHON_VARIABLE

compiled = pytest.mark.skipif(KERNELS is None and not os.environ.get("CI"),
                              reason="the compiled loops were not built (no C compiler at install)")


def test_ci_builds_the_compiled_loops() -> None:
    if not os.environ.get("CI"):
        pytest.skip("only CI promises a C compiler")
    assert KERNELS is not None, "the install did not build rip_opt.reactive._kernels"


def test_the_environment_variable_selects_the_numpy_code() -> None:
    probe = "from rip_opt.reactive.kernels import KERNELS; print(KERNELS is None)"
    env = {**os.environ, PURE_PYTHON_VARIABLE: "1"}
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"


def _polygons(rng: np.random.Generator) -> list[shapely.Geometry]:
    shapes: list[shapely.Geometry] = []
    for _ in range(int(rng.integers(1, 8))):
        centre, size = rng.uniform(-5, 5, 2), rng.uniform(0.2, 1.5)
        g = shapely.MultiPoint(centre + rng.normal(size=(7, 2)) * size).convex_hull
        if rng.random() < 0.3:  # non-convex, sometimes in parts
            g = g.buffer(0.3).difference(box(*centre, *(centre + rng.uniform(0.2, 1.2, 2))))
        if g.geom_type in ("Polygon", "MultiPolygon") and not g.is_empty:
            shapes.append(g)
    if rng.random() < 0.5:  # the room's walls: a thin ring around everything
        shapes.append(box(-6, -6, 6, 6).exterior.buffer(0.05))
    return shapes or [box(0, 0, 1, 1)]


def _both(module: object, call: object) -> tuple[object, object]:
    """``call()`` with the loops, then with the numpy code (the module's KERNELS switched off)."""
    assert callable(call)
    with_loops = call()
    saved = module.KERNELS  # type: ignore[attr-defined]
    module.KERNELS = None  # type: ignore[attr-defined]
    try:
        reference = call()
    finally:
        module.KERNELS = saved  # type: ignore[attr-defined]
    return with_loops, reference


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.array_equal(a, b)


@compiled
@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([8, 90, 360]), st.floats(0.5, 6.0))
def test_scans_are_the_numpy_floats(seed: int, n_rays: int, max_range: float) -> None:
    rng = np.random.default_rng(seed)
    sensor = range_sensor.RangeSensor(_polygons(rng))
    for _ in range(4):
        pose = np.array([*rng.uniform(-5, 5, 2), rng.uniform(-4, 4)])
        k = int(rng.integers(0, 4))
        centres = rng.uniform(-5, 5, (k, 2))
        if k and rng.random() < 0.3:
            centres[0] = pose[:2] + rng.normal(size=2) * 0.05  # the sensor inside a disk
        radii = rng.uniform(0.1, 0.5, k)
        got, want = _both(range_sensor, lambda pose=pose, centres=centres, radii=radii: sensor.scan(
            pose, n_rays, max_range, centres, radii))
        for name in ("angles", "ranges", "points", "hit", "hit_index"):
            assert _same(getattr(got, name), getattr(want, name)), name
        assert got.hit_geometries == want.hit_geometries


@compiled
@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4))
def test_signed_distances_are_the_numpy_floats(seed: int, n_points: int) -> None:
    rng = np.random.default_rng(seed)
    edges = distance.EdgeSet.from_geometries(_polygons(rng))
    points = rng.uniform(-6, 6, (n_points, 2))
    if rng.random() < 0.3:
        points[0] = edges.a[int(rng.integers(len(edges.a)))]  # on a vertex: distance 0, no direction
    got, want = _both(distance, lambda: (*edges.distances_and_gradients(points), *edges.signed_distance(points[0])))
    for a, b in zip(got, want, strict=True):  # type: ignore[call-overload]
        assert _same(a, b)


@compiled
@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 12), st.sampled_from([8, 32, 64]))
def test_local_free_spaces_are_the_numpy_floats(seed: int, n_obstacles: int, sides: int) -> None:
    rng = np.random.default_rng(seed)
    y = rng.uniform(-1, 1, 2)
    nearest = y + rng.normal(size=(n_obstacles, 2)) * rng.uniform(0.05, 3.0)
    if n_obstacles and rng.random() < 0.1:
        nearest[0] = y  # touching: empty
    got, want = _both(local_freespace, lambda: local_freespace.local_free_space(y, nearest, 3.0, sides))
    assert _same(got, want)  # type: ignore[arg-type]


@compiled
@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 12))
def test_unicycle_law_on_cells_is_the_numpy_floats(seed: int, n_obstacles: int) -> None:
    """The unicycle law's three projections on a local free space (the chord along the heading, the chord
    towards the goal, the projection of the goal, which may lie inside) with the loops and without."""
    import rip_opt.reactive.laws as laws

    rng = np.random.default_rng(seed)
    y = rng.uniform(-1, 1, 2)
    nearest = y + rng.normal(size=(n_obstacles, 2)) * rng.uniform(0.3, 3.0)
    lf = local_freespace.local_free_space(y, nearest, 3.0, 32)
    angle = rng.uniform(-np.pi, np.pi)
    heading = np.array([np.cos(angle), np.sin(angle)])
    goal = y + rng.normal(size=2) * rng.choice([0.05, 1.0, 5.0])
    if len(lf) and rng.random() < 0.3:  # on the cell's boundary: an edge's point, inside by the test's ≥ 0
        k = int(rng.integers(len(lf)))
        goal = lf[k] + rng.uniform(0, 1) * (lf[(k + 1) % len(lf)] - lf[k])

    def command() -> tuple[np.ndarray, ...]:
        cmd = laws.unicycle_model_command(lf, y, heading, goal, 1.0, 2.0)
        return np.array([cmd.v_hat, cmd.omega_hat]), cmd.linear_goal, cmd.angular_goal

    got, want = _both(local_freespace, command)
    for a, b in zip(got, want, strict=True):  # type: ignore[call-overload]
        assert _same(a, b)


@compiled
@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([1.0, 1.5, 2.0, 3.0, 8.0]), st.integers(3, 12))
def test_r_conjunctions_are_the_numpy_floats(seed: int, p: float, sides: int) -> None:
    """Rvachev's conjunction over a convex polygon's half-planes (value, gradient, Hessian) inside, outside,
    on an edge and on a vertex (where two half-planes vanish at once)."""
    import rip_opt.reactive.switches as switches
    from rip_opt.reactive.convex import inward_normals

    rng = np.random.default_rng(seed)
    hull = shapely.MultiPoint(rng.normal(size=(sides, 2))).convex_hull
    if hull.geom_type != "Polygon":
        return
    vertices = np.ascontiguousarray(np.asarray(shapely.orient_polygons(hull).exterior.coords)[:-1])
    normals = np.ascontiguousarray(inward_normals(vertices))
    k = int(rng.integers(len(vertices)))
    for x, y in (rng.normal(size=2) * 2.0, vertices[k], 0.5 * (vertices[k] + vertices[(k + 1) % len(vertices)])):
        got, want = _both(switches, lambda x=x, y=y: switches.r_conjunction_polygon(x, y, vertices, normals, p))
        assert got == want


@compiled
def test_the_loops_refuse_arrays_of_the_wrong_kind() -> None:
    assert KERNELS is not None
    vertices = np.zeros((4, 2))
    with pytest.raises(TypeError, match="float64"):
        KERNELS.clip_convex(vertices, np.zeros(4, dtype=np.float32), np.empty((8, 2)))
    with pytest.raises(ValueError, match="expected 8 items"):
        KERNELS.clip_convex(vertices[:, 0].copy(), np.zeros(4), np.empty((8, 2)))
    with pytest.raises(TypeError, match="C-contiguous"):
        KERNELS.clip_convex(vertices, np.zeros(8)[::2], np.empty((8, 2)))


@compiled
def test_ties_resolve_as_in_numpy() -> None:
    """Exact ties, which random inputs almost never make: a ray through the vertex two polygons share (both
    at t = 2: the polygon listed first wins) and a query point at the same distance from four edges (the
    first edge's nearest point)."""
    upper = shapely.Polygon([(2.0, 0.0), (3.0, 1.0), (3.0, 0.2)])
    lower = shapely.Polygon([(2.0, 0.0), (3.0, -0.2), (3.0, -1.0)])
    wall = box(-3.0, -0.5, -2.0, 0.5)
    sensor = range_sensor.RangeSensor([upper, lower, wall])
    got, want = _both(range_sensor, lambda: sensor.scan([0.0, 0.0, 0.0], 4, 5.0, [[0.0, -2.5]], [0.5]))
    assert want.hit_index.tolist() == [0, -1, 2, 3]  # the shared vertex: polygon 0, not 1
    for name in ("ranges", "points", "hit_index"):
        assert _same(getattr(got, name), getattr(want, name)), name
    square = box(1.0, -1.0, 3.0, 1.0)
    edges = distance.EdgeSet.from_geometries([square, lower])
    got_d, want_d = _both(distance, lambda: edges.signed_distance(np.array([2.0, 0.0])))
    for a, b in zip(got_d, want_d, strict=True):  # type: ignore[call-overload]
        assert _same(a, b)


@compiled
@pytest.mark.parametrize("scenario", ["front", "relay"])
def test_field_points_and_barriers_are_the_numpy_floats_along_a_mission(scenario: str,
                                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    """The field's nearest obstacle points (model disks, workspace edges, convex obstacles, movable disks) and
    the safety filter's barrier rows (teammates' shared disks in ``relay``) at every control period of a
    mission, with the loops and with the numpy code."""
    import rip_opt.reactive.controller as controller
    from rip_opt.sim import run_mission
    from rip_opt.world import load_scenario

    points_method = controller.ReactiveController._model_obstacle_points
    barriers_method = controller.ReactiveController.barriers
    calls: list[tuple[str, int, bool]] = []

    def points(self: controller.ReactiveController, *args: object) -> np.ndarray:
        got, want = _both(controller, lambda: points_method(self, *args))  # type: ignore[arg-type]
        calls.append(("points", len(got), _same(got, want)))  # type: ignore[arg-type]
        return got  # type: ignore[return-value]

    def barriers(self: controller.ReactiveController, *args: object) -> tuple[np.ndarray, np.ndarray]:
        got, want = _both(controller, lambda: barriers_method(self, *args))  # type: ignore[arg-type]
        same = all(_same(a, b) for a, b in zip(got, want, strict=True))  # type: ignore[call-overload]
        calls.append(("barriers", len(got[0]), same))  # type: ignore[index]
        return got  # type: ignore[return-value]

    monkeypatch.setattr(controller.ReactiveController, "_model_obstacle_points", points)
    monkeypatch.setattr(controller.ReactiveController, "barriers", barriers)
    result = run_mission(load_scenario(scenario), seed=0)
    assert result.status.value == "success"
    for kind in ("points", "barriers"):
        rows = [(n, same) for name, n, same in calls if name == kind]
        assert len(rows) > 500 and all(same for _, same in rows), kind
        assert min(n for n, _ in rows) >= (4 if kind == "points" else 1)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 70), st.integers(1, 4))
def test_ndarray_dot_gives_the_matrix_products_floats(seed: int, rows: int, disks: int) -> None:
    """The control period calls ``a.dot(b)`` where it called ``a @ b`` (the same BLAS routine without the
    ufunc dispatch): for the period's shapes — ``(m, 2)·(2,)`` side values and rates, 2-vector dots, ``2×2``
    products, ``(n, 2)·(2, k)`` with a transposed right factor — both give the same floats."""
    rng = np.random.default_rng(seed)
    scale = rng.choice([1e-3, 1.0, 1e3])
    pairs = [(rng.normal(size=(rows, 2)) * scale, rng.normal(size=2)), (rng.normal(size=2), rng.normal(size=2)),
             (rng.normal(size=(2, 2)), rng.normal(size=2)), (rng.normal(size=(2, 2)), rng.normal(size=(2, 2))),
             (rng.normal(size=(rows, 2)), rng.normal(size=(disks, 2)).T)]
    for a, b in pairs:
        assert _same(a.dot(b), a @ b)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 10))
def test_projections_on_cells_are_project_points_floats(seed: int, n_obstacles: int) -> None:
    """``project_on_lf`` goes through :class:`ConvexCell` (plain-float or compiled loops); the reference is
    ``convex.project_point``'s numpy arithmetic, for goals inside, outside and on the cell's boundary."""
    from rip_opt.reactive.convex import project_point

    rng = np.random.default_rng(seed)
    y = rng.uniform(-1, 1, 2)
    lf = local_freespace.local_free_space(y, y + rng.normal(size=(n_obstacles, 2)) * rng.uniform(0.3, 3.0), 3.0, 32)
    if not len(lf):
        return
    goal = y + rng.normal(size=2) * rng.choice([0.1, 1.0, 5.0])
    if rng.random() < 0.3:
        k = int(rng.integers(len(lf)))
        goal = lf[k] + rng.uniform(0, 1) * (lf[(k + 1) % len(lf)] - lf[k])
    want = project_point(lf, goal)
    got, numpy_loops = _both(local_freespace, lambda: local_freespace.project_on_lf(lf, goal))
    assert _same(got, want) and _same(numpy_loops, want)  # type: ignore[arg-type]


_MISSION_PROBE = """
import hashlib, json, logging, sys
logging.disable(logging.WARNING)
from rip_opt.sim import run_mission
from rip_opt.world import load_scenario
r = run_mission(load_scenario(sys.argv[1]), seed=int(sys.argv[2]))
t = r.trace
digest = hashlib.sha256(t.poses.tobytes() + t.object_positions.tobytes() + t.belief_means.tobytes()).hexdigest()
print(json.dumps({"status": str(r.status), "sim_time": r.sim_time, "trace": digest,
                  "clearance": sorted(r.min_clearance.items())}))
"""


@compiled
@pytest.mark.parametrize(("scenario", "seed"), [("front", 0), ("rearrangement", 1)])
def test_a_whole_mission_runs_the_same_with_and_without_the_loops(scenario: str, seed: int) -> None:
    """End to end: the mission with the compiled loops and with the numpy code (``RIP_OPT_PURE_PYTHON=1``, a
    fresh interpreter each) has the same status, simulated time, clearances and, bit for bit, the same sampled
    poses, object positions and belief means."""
    runs = []
    for pure in ("0", "1"):
        env = {**os.environ, PURE_PYTHON_VARIABLE: pure}
        out = subprocess.run([sys.executable, "-c", _MISSION_PROBE, scenario, str(seed)], env=env,
                             capture_output=True, text=True, check=True, timeout=600)
        runs.append(out.stdout.strip().splitlines()[-1])
    assert runs[0] == runs[1]
