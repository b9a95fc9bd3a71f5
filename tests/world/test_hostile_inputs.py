"""Hostile and careless input (issue 14, points 3–5): one-line errors or failed results, never a traceback.

One regression per defect found on main, then property tests that feed random TOML-valued junk into
``load_scenario`` and ``run_mission`` and accept only ``ScenarioError`` (loader) or a failed result
(missions), each within a time bound.  References are independent of the code under test: numpy's
eigenvalues for the covariance check, ``Path.resolve`` for the output folder, ``tomllib`` reading
``pyproject.toml`` for the version.
"""

from __future__ import annotations

import copy
import datetime as dt
import json
import logging
import math
import sys
import time
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rip_opt.cli import main
from rip_opt.errors import ParameterError, RipOptError, ScenarioError, TaskError
from rip_opt.output_paths import MAX_STEM, safe_stem
from rip_opt.sim import MissionStatus, apply_overrides, run_mission
from rip_opt.world import load_scenario, parse_scenario
from rip_opt.world import scenario as loader

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

FRONT = resources.files("rip_opt.world.scenarios").joinpath("front.toml").read_text(encoding="utf-8")


def front_data() -> dict[str, Any]:
    return tomllib.loads(FRONT)


# --------------------------------------------------------------------------- a small TOML writer (tests only)

def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (dt.datetime, dt.date, dt.time)):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(str(k), ensure_ascii=False)} = {_toml_value(v)}"
                               for k, v in value.items()) + "}"
    raise TypeError(type(value))


def toml_dumps(data: dict[str, Any]) -> str:
    """TOML text of ``data`` with every table inline (enough for round trips through tomllib)."""
    return "\n".join(f"{json.dumps(str(k), ensure_ascii=False)} = {_toml_value(v)}" for k, v in data.items()) + "\n"


def test_toml_writer_round_trips_the_builtin() -> None:
    data = front_data()
    assert tomllib.loads(toml_dumps(data)) == data


def write(tmp_path: Path, text: str | bytes, name: str = "s.toml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def one_line_error(capsys: pytest.CaptureFixture[str]) -> str:
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err + captured.out
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("rip-opt: error: "), captured.err
    return lines[0]


# --------------------------------------------------------------------------- point 3: tracebacks


def test_non_utf8_file_is_a_scenario_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, b"\xff\xfe\x00 binary \x80")
    with pytest.raises(ScenarioError, match=r"not UTF-8 text \(byte 0xff at position 0\)"):
        load_scenario(path)
    assert main(["show", str(path), "-o", str(tmp_path / "x.png")]) == 2
    assert "not UTF-8" in one_line_error(capsys)
    result = run_mission(str(path))
    assert result.status == MissionStatus.INVALID_SCENARIO and "UTF-8" in result.reason


def test_a_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    assert load_scenario(write(tmp_path, b"\xef\xbb\xbf" + FRONT.encode("utf-8"))).name == "front"


@pytest.mark.parametrize(("old", "new", "fragment"), [
    ("radius = 0.25", "radius = " + "9" * 400, r"robot.radius: 400-digit integer is too large"),
    ("radius = 0.25", "radius = " + "9" * 5000, r"not valid TOML: ValueError"),
    ("[task]", "[planner]\nmax_iterations = " + "9" * 400 + "\n\n[task]", r"planner.max_iterations: .*too large"),
])
def test_huge_integers_are_scenario_errors(old: str, new: str, fragment: str) -> None:
    with pytest.raises(ScenarioError, match=fragment):
        loader.loads_scenario(FRONT.replace(old, new, 1))


def test_deeply_nested_toml_is_a_scenario_error() -> None:
    with pytest.raises(ScenarioError):  # tomllib's recursion limit, or (when it copes) the unknown key
        loader.loads_scenario("a = " + "[" * 5000 + "]" * 5000)


def test_huge_boundary_coordinates_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    text = FRONT.replace("[[0.0, 0.0], [10.0, 0.0], [10.0, 8.0], [0.0, 8.0]]",
                         "[[0.0, 0.0], [1e200, 0.0], [1e200, 1e200], [0.0, 1e200]]")
    with pytest.raises(ScenarioError, match=r"workspace.boundary\[1\]\[0\]: 1e\+200 is too large"):
        loader.loads_scenario(text)
    text = FRONT.replace("[[0.0, 0.0], [10.0, 0.0], [10.0, 8.0], [0.0, 8.0]]",
                         "[[0.0, 0.0], [500.0, 0.0], [500.0, 8.0], [0.0, 8.0]]")
    with pytest.raises(ScenarioError, match=r"workspace is 500 m x 8 m"):
        loader.loads_scenario(text)


@pytest.mark.parametrize(("overrides", "status", "fragment"), [
    ({"robot": {"radius": "x"}}, MissionStatus.INVALID_SCENARIO, "robot.radius: expected a number, got 'x'"),
    ({"robot": 5}, MissionStatus.INVALID_SCENARIO, "robot: expected a mapping"),
    ({"robot": {"start_pose": "abc"}}, MissionStatus.INVALID_SCENARIO, "robot.start: expected a list of 3"),
    ({"robot": {"radius": 10**400}}, MissionStatus.INVALID_SCENARIO, "401-digit integer is too large"),
    ({"planner": "abc"}, MissionStatus.INVALID_SCENARIO, "planner: expected a mapping"),
    ({"mission": [1, 2]}, MissionStatus.INVALID_SCENARIO, "mission: expected a mapping"),
    ({"controller": {"alpha": [1]}}, MissionStatus.INVALID_SCENARIO, "controller.alpha: expected a number"),
    ({"time_limit": "soon"}, MissionStatus.INVALID_SCENARIO, "mission.time_limit: expected a number"),
    ({"task": None}, MissionStatus.INVALID_TASK, "task: expected an LTL formula"),
    ({"task": 5}, MissionStatus.INVALID_TASK, "task: expected an LTL formula"),
])
def test_overrides_of_the_wrong_type_are_failed_results(overrides: dict[str, Any], status: MissionStatus,
                                                        fragment: str) -> None:
    result = run_mission("front", seed=0, **overrides)
    assert not result.success and result.status == status
    assert fragment in result.reason, result.reason
    with pytest.raises((ParameterError, ScenarioError, TaskError)):
        apply_overrides(load_scenario("front"), overrides)


def test_task_none_is_not_the_atom_none() -> None:
    result = run_mission("front", seed=0, task=None)
    assert result.status == MissionStatus.INVALID_TASK
    assert "'None'" not in result.reason and "got None" in result.reason


@pytest.mark.parametrize("argv_tail", [["-o", "{tmp}/missing/x.png"], ["-o", "{tmp}/x.xyz"], ["-o", "{tmp}/noext"],
                                       ["-o", "{tmp}/file.txt/x.png"]])
def test_show_output_problems_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                           argv_tail: list[str]) -> None:
    (tmp_path / "file.txt").write_text("not a folder")
    argv = ["show", "front", *(a.format(tmp=tmp_path) for a in argv_tail)]
    assert main(argv) == 2
    line = one_line_error(capsys)
    assert "does not exist" in line or ("use one of: " in line and ".png" in line)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]  # nothing written


@pytest.mark.parametrize("target", ["{tmp}/missing/a.dot", "{tmp}/file.txt/a.dot", "{tmp}"])
def test_ltl_dot_to_an_unwritable_path_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                   target: str) -> None:
    (tmp_path / "file.txt").write_text("not a folder")
    assert main(["ltl", "F(grasp(m1) & F release(m1, l1))", "--dot", target.format(tmp=tmp_path)]) == 2
    assert "--dot file" in one_line_error(capsys)


def test_a_300_character_name_is_refused_everywhere(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    long = "a" * 300
    with pytest.raises(ScenarioError, match="name: 300 characters, at most 100"):
        loader.loads_scenario(FRONT.replace('name = "front"', f'name = "{long}"'))
    with pytest.raises(ScenarioError, match="unknown scenario"):
        load_scenario(long)
    with pytest.raises(ScenarioError, match=r"cannot be read|does not exist"):
        load_scenario(tmp_path / f"{long}.toml")
    assert run_mission(long).status == MissionStatus.INVALID_SCENARIO
    assert main(["show", long]) == 2
    one_line_error(capsys)


def test_an_internal_error_in_the_planner_becomes_status_error(monkeypatch: pytest.MonkeyPatch,
                                                               caplog: pytest.LogCaptureFixture) -> None:
    import rip_opt.informative.planner as planner_module

    def singular(*args: object, **kwargs: object) -> None:
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(planner_module.InformativeTreePlanner, "plan", singular)
    with caplog.at_level(logging.ERROR, logger="rip_opt.sim.mission"):
        result = run_mission("front", seed=0)
    assert not result.success and result.status == MissionStatus.ERROR
    assert result.reason == "internal error: LinAlgError: Singular matrix"
    assert any(r.exc_info and r.exc_info[0] is np.linalg.LinAlgError for r in caplog.records)


def test_an_internal_error_in_a_command_is_one_line(monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    import rip_opt.world as world

    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(world, "load_scenario", broken)
    assert main(["show", "front"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("rip-opt: internal error: RuntimeError: boom second line")


@pytest.mark.parametrize("formula", ["X" * 900 + " p", " & ".join(f"F p{k}" for k in range(3000))])
def test_huge_formulas_are_one_line_errors(formula: str, capsys: pytest.CaptureFixture[str]) -> None:
    t0 = time.perf_counter()
    assert main(["ltl", formula]) == 2
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and captured.err.startswith("rip-opt: error: ")
    assert time.perf_counter() - t0 < 20.0


def test_huge_tasks_are_failed_results() -> None:
    deep = "F(" * 900 + "grasp(m1)" + ")" * 900
    result = run_mission("front", seed=0, task=deep)
    assert result.status == MissionStatus.INVALID_TASK and "nest" in result.reason
    with pytest.raises(ScenarioError, match=r"task\.ltl: 10001 characters"):
        loader.loads_scenario(FRONT.replace('ltl = "F(grasp(m1) & F release(m1, l1))"', f'ltl = "{"p" * 10_001}"'))


# --------------------------------------------------------------------------- point 4: output names


@pytest.mark.parametrize("name", ["../escaped_by_name", "../../x", "/etc/passwd", "..", ".hidden", "a/b\\c:d",
                                  "x" * 300, "", "   ", "名前", "\x00\n"])
def test_safe_stem_stays_inside_the_folder(tmp_path: Path, name: str) -> None:
    stem = safe_stem(name)
    assert stem and len(stem) <= MAX_STEM and not stem.startswith(".")
    assert (tmp_path / f"{stem}_seed0.png").resolve().parent == tmp_path.resolve()


@given(st.text(max_size=400))
def test_safe_stem_property(name: str) -> None:
    stem = safe_stem(name)
    folder = Path("/tmp/rip_opt_out")
    assert 0 < len(stem) <= MAX_STEM and set(stem) <= set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                                        "0123456789._-")
    assert (folder / f"{stem}.png").resolve().parent == folder.resolve()


def test_run_writes_inside_out_whatever_the_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # A 30 s time limit (the least the plausibility check allows here) ends the mission early (timeout, exit 1);
    # it still draws its figure.
    text = FRONT.replace('name = "front"', 'name = "../escaped_by_name"') + "\n[mission]\ntime_limit = 30.0\n"
    path = write(tmp_path, text, "evil.toml")
    out = tmp_path / "out" / "deeper"
    assert main(["run", str(path), "--out", str(out)]) == 1
    written = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*.png"))
    assert written == ["out/deeper/_escaped_by_name_seed0.png"]
    assert "Traceback" not in capsys.readouterr().err


# --------------------------------------------------------------------------- point 5: limits


def _eigen_ok(cov: np.ndarray) -> bool:
    values = np.linalg.eigvalsh(cov)
    return bool(values[0] >= loader.MIN_VARIANCE and values[-1] <= loader.MAX_VARIANCE)


@given(st.floats(-2.0, 4.0), st.floats(-2.0, 4.0), st.floats(-1.0, 1.0), st.floats(-13.0, 5.0))
@settings(max_examples=200)
def test_covariance_check_agrees_with_numpy_eigenvalues(la: float, lb: float, corr: float, scale: float) -> None:
    a, d = 10.0 ** (la + scale), 10.0 ** (lb + scale)
    b = corr * math.sqrt(a * d) * 1.2
    cov = np.array([[a, b], [b, d]])
    values = np.linalg.eigvalsh(cov)
    edges = (loader.MIN_VARIANCE, loader.MAX_VARIANCE, 0.0)
    rounding = 1e-9 * max(a, d)  # both computations lose this much to cancellation near a singular matrix
    if any(abs(v - e) <= 1e-9 * abs(e) + rounding for v in values for e in edges):
        return  # too close to a limit for either computation to be the reference
    try:
        loader._check_spd(((a, b), (b, d)), "cov")
        accepted = True
    except ScenarioError:
        accepted = False
    assert accepted == _eigen_ok(cov), (cov, values)


@pytest.mark.parametrize(("cov", "fragment"), [
    ("[[1e300, 0.0], [0.0, 1e300]]", r"prior_cov\[0\]\[0\]: 1e\+300 is too large"),
    ("[[1e5, 0.0], [0.0, 1e5]]", r"eigenvalues 100000 and 100000 m²; they must lie in \[1e-12, 10000\]"),
    ("[[1e-300, 0.0], [0.0, 1e-300]]", r"eigenvalues 1e-300 and 1e-300"),
    ("[[1.0, 1.0], [1.0, 1.0]]", r"positive definite, got \[\[1, 1\], \[1, 1\]\] \(smallest eigenvalue 0\)"),
    ("[[-0.3, 0.0], [0.0, 0.3]]", r"got \[\[-0.3, 0\], \[0, 0.3\]\]"),
])
def test_covariance_limits(cov: str, fragment: str) -> None:
    with pytest.raises(ScenarioError, match=fragment) as info:
        loader.loads_scenario(FRONT.replace("[[0.3, 0.0], [0.0, 0.3]]", cov))
    assert "np." not in str(info.value)


def test_the_figure_of_the_largest_allowed_covariance_is_quick(tmp_path: Path) -> None:
    text = FRONT.replace("[[0.3, 0.0], [0.0, 0.3]]", f"[[{loader.MAX_VARIANCE}, 0.0], [0.0, {loader.MAX_VARIANCE}]]")
    path = write(tmp_path, text)
    t0 = time.perf_counter()
    assert main(["show", str(path), "-o", str(tmp_path / "big.png")]) == 0
    assert time.perf_counter() - t0 < 30.0 and (tmp_path / "big.png").stat().st_size > 0


def test_run_with_a_task_the_scenario_cannot_take_is_bad_input(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, FRONT.replace("release(m1, l1)", "release(m1, l9)"))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "l9" in one_line_error(capsys)
    assert not list((tmp_path / "out").glob("*.png"))


def test_numbers_in_messages_are_plain() -> None:
    result = run_mission("front", robot={"radius": np.float64(-0.3)})
    assert "np." not in result.reason and "-0.3" in result.reason
    result = run_mission("front", controller={"alpha": np.float64("nan")})
    assert "np." not in result.reason and "nan" in result.reason


def test_tiny_and_large_steps_are_refused_by_the_loader() -> None:
    with pytest.raises(ScenarioError, match="time_limit / dt"):
        loader.loads_scenario(FRONT + "\n[mission]\ndt = 1e-9\n")
    with pytest.raises(ScenarioError, match=r"mission.dt: .*radius / v_max"):
        loader.loads_scenario(FRONT + "\n[mission]\ndt = 1.0\n")
    assert loader.loads_scenario(FRONT + "\n[mission]\ndt = 0.01\n").mission.dt == 0.01


def _circles(n: int) -> str:
    return "".join(f'\n[[unknown_obstacles]]\nname = "c{k}"\ntype = "circle"\n'
                   f"center = [{0.3 + (k % 100) * 0.094:.3f}, {7.85 - (k // 100) * 0.03:.3f}]\nradius = 0.01\n"
                   for k in range(n))


def _polygon(n: int, name: str = "big", cx: float = 5.0, cy: float = 2.5) -> str:
    angles = [2 * math.pi * k / n for k in range(n)]
    verts = ", ".join(f"[{cx + 0.3 * math.cos(t):.6f}, {cy + 0.3 * math.sin(t):.6f}]" for t in angles)
    return f'\n[[workspace.obstacles]]\nname = "{name}"\nvertices = [{verts}]\n'


@pytest.mark.parametrize(("extra", "fragment"), [
    (_circles(2000), r"unknown_obstacles: 2003 entries, at most 100 allowed"),
    (_polygon(20_000), r"workspace.obstacles\[2\].vertices: 20000 vertices, at most 1000 allowed"),
    ("".join(_polygon(900, f"p{k}", 1.0 + 1.5 * k, 2.2) for k in range(6)), r"5\d\d\d vertices together"),
    ('\n[[workspace.obstacles]]\nname = "far"\nvertices = [[20, 20], [21, 20], [21, 21], [20, 21]]\n',
     r"workspace.obstacles\[2\] \('far'\) lies entirely outside the workspace boundary \[0, 10\] x \[0, 8\]"),
    ('\n[[unknown_obstacles]]\nname = "far"\ntype = "circle"\ncenter = [-3.0, 4.0]\nradius = 1.0\n',
     r"unknown_obstacles\[3\] \('far'\) lies entirely outside"),
])
def test_sizes_have_limits_with_clear_errors(extra: str, fragment: str) -> None:
    text = FRONT.replace("[[regions]]", extra + "\n[[regions]]", 1)
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError, match=fragment):
        loader.loads_scenario(text)
    assert time.perf_counter() - t0 < 10.0


def test_an_obstacle_partly_outside_is_accepted() -> None:
    """A wall that crosses the boundary is fine: only one lying wholly outside is a mistake."""
    extra = '\n[[workspace.obstacles]]\nname = "edge"\nvertices = [[9.5, 0.5], [11.0, 0.5], [11.0, 1.0], [9.5, 1.0]]\n'
    scenario = loader.loads_scenario(FRONT.replace("[[regions]]", extra + "\n[[regions]]", 1))
    assert "edge" in [o.name for o in scenario.workspace.obstacles]


def test_the_limits_are_documented() -> None:
    import re

    doc = loader.__doc__ or ""
    documented = {m.group(1): float(m.group(2).replace(",", ""))
                  for m in re.finditer(r"``([A-Z_]+)`` = ([0-9][0-9,.e+-]*)", doc)}
    for name in ("MAX_FILE_BYTES", "MAX_COORDINATE", "MAX_WORKSPACE_SIZE", "MAX_MAGNITUDE", "MIN_VARIANCE",
                 "MAX_VARIANCE", "MAX_VERTICES", "MAX_TOTAL_VERTICES", "MAX_OBSTACLES", "MAX_OBJECTS", "MAX_REGIONS",
                 "MAX_SCENARIO_NAME", "MAX_NAME", "MAX_DESCRIPTION", "MAX_TASK_LENGTH"):
        assert documented.get(name) == getattr(loader, name), name
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    assert "eigenvalues in `[1e-12, 1e4]`" in readme and "≤ 1,000 vertices each, ≤ 5,000 in all" in readme


def test_oversized_files_are_refused(tmp_path: Path) -> None:
    path = write(tmp_path, FRONT + "#" * loader.MAX_FILE_BYTES)
    with pytest.raises(ScenarioError, match="bytes, at most 2000000 allowed"):
        load_scenario(path)


# --------------------------------------------------------------------------- property tests

FRONT_PATHS: list[tuple[Any, ...]] = []


def _collect(node: Any, path: tuple[Any, ...]) -> None:
    FRONT_PATHS.append(path)
    if isinstance(node, dict):
        for key, value in node.items():
            _collect(value, (*path, key))
    elif isinstance(node, list):
        for k, value in enumerate(node):
            _collect(value, (*path, k))


_collect(front_data(), ())
FRONT_PATHS.remove(())

scalars = (st.booleans() | st.integers() | st.sampled_from([10**400, -(10**30), 2**63])
           | st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from([1e300, -1e200, 5e-324, 1e-300])
           | st.text(max_size=12) | st.sampled_from(["", "../x", "a" * 300, "F(", "grasp(m1)", "\x00"])
           | st.datetimes(min_value=dt.datetime(1900, 1, 1), max_value=dt.datetime(2100, 1, 1)))
junk = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=8)


@st.composite
def mutated_front(draw: st.DrawFn) -> dict[str, Any]:
    data = front_data()
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(FRONT_PATHS))
        node: Any = data
        try:
            for key in path[:-1]:
                node = node[key]
            action = draw(st.sampled_from(["replace", "delete", "add"]))
            if action == "replace":
                node[path[-1]] = draw(junk)
            elif action == "delete":
                del node[path[-1]]
            elif isinstance(node, dict):
                node[draw(st.text(min_size=1, max_size=6))] = draw(junk)
            else:
                node.append(draw(junk))
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed or replaced this path
    return data


@given(mutated_front())
@settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture], deadline=None)
def test_junk_into_load_scenario_gives_a_scenario_or_a_scenario_error(tmp_path: Path, data: dict[str, Any]) -> None:
    path = tmp_path / "junk.toml"
    path.write_text(toml_dumps(data), encoding="utf-8")
    t0 = time.perf_counter()
    try:
        scenario = load_scenario(path)
    except ScenarioError as exc:
        assert str(exc) and "np." not in str(exc)
    else:
        assert scenario.objects
    assert time.perf_counter() - t0 < 5.0


@given(st.binary(max_size=300) | st.text(max_size=300).map(lambda t: t.encode("utf-8", "surrogatepass")))
@settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture], deadline=None)
def test_random_bytes_into_load_scenario(tmp_path: Path, raw: bytes) -> None:
    path = tmp_path / "bytes.toml"
    path.write_bytes(raw)
    with pytest.raises(ScenarioError):
        load_scenario(path)  # no random byte string is a whole valid scenario


ROBOT_FIELDS = ["start_pose", "radius", "v_max", "omega_max", "sensing_range", "sigma0", "kappa"]


@st.composite
def junk_overrides(draw: st.DrawFn) -> dict[str, Any]:
    key = draw(st.sampled_from(["robot", "planner", "refine", "controller", "mission", "task", "dt", "n_cycles",
                                "max_replans", "bogus"]))
    fields = {"robot": ROBOT_FIELDS, "planner": ["p_v", "max_iterations", "seed", "epsilon"],
              "refine": ["enabled", "max_iter"], "controller": ["alpha", "margin"],
              "mission": ["dt", "grasp_tolerance", "n_cycles"]}.get(key)
    if fields is not None and draw(st.booleans()):
        value: Any = {draw(st.sampled_from(fields)): draw(junk)}
    else:
        value = draw(junk)
    return {key: value}


@given(junk_overrides())
@settings(max_examples=30, suppress_health_check=[HealthCheck.too_slow], deadline=None)
def test_junk_overrides_into_run_mission_give_a_result(overrides: dict[str, Any]) -> None:
    t0 = time.perf_counter()
    result = run_mission("front", seed=0, time_limit=2.0, **overrides)  # a short mission if the junk is valid
    assert result.status is not MissionStatus.ERROR, result.reason
    if result.status in (MissionStatus.INVALID_SCENARIO, MissionStatus.INVALID_TASK):
        assert not result.success and result.reason and "np." not in result.reason
    assert time.perf_counter() - t0 < 60.0


@given(mutated_front())
@settings(max_examples=15, suppress_health_check=[HealthCheck.too_slow], deadline=None)
def test_junk_scenarios_into_run_mission_give_a_result(data: dict[str, Any]) -> None:
    try:
        scenario = parse_scenario(copy.deepcopy(data))
    except ScenarioError:
        return  # the loader's property test covers these
    t0 = time.perf_counter()
    result = run_mission(scenario, seed=0, time_limit=2.0)
    assert result.status is not MissionStatus.ERROR, result.reason
    assert time.perf_counter() - t0 < 60.0


def test_only_our_errors_escape_the_loader_for_non_strings() -> None:
    for bad in (None, 5, b"front", ["front"], "", "   ", "a\x00b"):
        with pytest.raises(RipOptError):
            load_scenario(bad)  # type: ignore[arg-type]
