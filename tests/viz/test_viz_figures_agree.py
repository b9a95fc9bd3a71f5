"""The figures say what the printed summary says, and explain what they draw.

References: the result itself (its Fix events, replans, actions and trace), the README (its words for
Fix mode and its library snippet), the CLI's printed plan, and matplotlib's own layout (legend and
axes extents in display coordinates, the robot disk's centre and radius).
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

import rip_opt
from rip_opt.cli import main
from rip_opt.sim.result import MissionResult
from rip_opt.viz import plot_mission

README = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def rearrangement() -> tuple[rip_opt.Scenario, MissionResult]:
    scenario = rip_opt.load_scenario("rearrangement")
    return scenario, rip_opt.run_mission(scenario, seed=0)


@pytest.fixture(scope="module")
def front() -> tuple[rip_opt.Scenario, MissionResult]:
    scenario = rip_opt.load_scenario("front")
    return scenario, rip_opt.run_mission(scenario, seed=0)


def _legend(fig: plt.Figure) -> list[str]:
    legend = fig.axes[0].get_legend()
    return [t.get_text() for t in legend.get_texts()]


def test_title_and_summary_count_fix_moves_alike(rearrangement: tuple[rip_opt.Scenario, MissionResult]) -> None:
    scenario, result = rearrangement
    moved = len(result.fixes)  # one Fix event per object Fix mode carried away and put down
    assert moved > 0 and result.fix_moves == moved
    fig = plot_mission(scenario, result)
    title = " ".join(fig.axes[0].get_title().split())
    assert f"{moved} Fix-mode moves" in title
    assert f"{len(result.replans)} replans" in title
    assert f"Fix-mode moves: {moved}," in result.summary()
    assert "Fix actions" not in result.summary()
    assert "Fix-mode moves" in README  # the legend's word is the README's
    assert "Fix-mode moves" in _legend(fig) and not any("disassemble" in t for t in _legend(fig))
    plt.close(fig)


def test_legend_lists_only_what_is_drawn(front: tuple[rip_opt.Scenario, MissionResult]) -> None:
    scenario, result = front
    assert not any(a.fix for a in result.actions)
    fig = plot_mission(scenario, result)
    labels = _legend(fig)
    assert "Fix-mode moves" not in labels
    assert ("replanning" in labels) == bool(result.replans)
    # The dotted and dashed circles and the filled disks have their entries.
    for words in ("prior belief, 3σ", "final belief, 3σ", "object at the start (true, dashed)",
                  "object at the end (true)", "robot at the end"):
        assert words in labels
    plt.close(fig)


def test_legend_covers_no_part_of_the_map(rearrangement: tuple[rip_opt.Scenario, MissionResult]) -> None:
    scenario, result = rearrangement
    fig = plot_mission(scenario, result)
    fig.canvas.draw()
    ax = fig.axes[0]
    legend = ax.get_legend().get_window_extent()
    axes = ax.get_window_extent()
    assert legend.x0 >= axes.x1  # right of the map, whatever furniture the world has
    plt.close(fig)


def test_labels_are_not_under_the_robot_disk(rearrangement: tuple[rip_opt.Scenario, MissionResult]) -> None:
    scenario, result = rearrangement
    fig = plot_mission(scenario, result)
    ax = fig.axes[0]
    x, y = result.trace.poses[-1, :2]
    names = {r.name for r in scenario.workspace.regions} | set(scenario.object_names)
    labels = [t for t in ax.texts if t.get_text() in names]
    assert {t.get_text() for t in labels} == names
    for text in labels:
        tx, ty = text.get_position()
        assert np.hypot(tx - x, ty - y) > scenario.robot.radius, text.get_text()
    plt.close(fig)


def test_summary_names_the_gripper_contact_apart(rearrangement: tuple[rip_opt.Scenario, MissionResult]) -> None:
    _, result = rearrangement
    line = next(s for s in result.summary().splitlines() if s.startswith("minimum clearance"))
    world = {k: v for k, v in result.min_clearance.items() if k not in result.trace.object_names}
    objects = {k: v for k, v in result.min_clearance.items() if k in result.trace.object_names}
    assert f"{min(world.values()):.3f} m to the world (to {min(world, key=world.__getitem__)})" in line
    assert f"{min(objects.values()):.3f} m to the movable objects" in line
    assert "gripper touching the object it grasps" in line


def test_plan_prints_the_cost_once_and_explains_its_figure(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    figure = tmp_path / "plan.png"
    original = plt.close
    kept: list[plt.Figure] = []
    try:
        plt.close = kept.append  # type: ignore[assignment]  # keep the figure the command draws
        assert main(["plan", "front", "--object", "m1", "-o", str(figure)]) == 0
    finally:
        plt.close = original  # type: ignore[assignment]
    out = capsys.readouterr().out
    assert out.count("cost J =") == 1
    assert figure.read_bytes()[:4] == b"\x89PNG"
    labels = [t.get_text() for t in kept[0].axes[0].get_legend().get_texts()]
    scenario = rip_opt.load_scenario("front")
    for words in ("prior 2σ ellipse Σ_i(0)", "2σ ellipse at the end Σ_i(F+1)", "informative path",
                  f"start: planning disk, r = {scenario.planning_radius:g} m", "to the grasp point x*"):
        assert words in labels
    # What the README promises of the figure is drawn: covariance ellipses.
    assert "2-σ covariance ellipses" in README
    original(kept[0])


def test_readme_snippet_plans_for_the_cli_disk() -> None:
    snippet = re.search(r"## Library\n\n```python\n(.*?)```", README, re.S).group(1)
    assert "run_mission" in snippet
    code = "\n".join(line for line in snippet.splitlines() if "run_mission" not in line and "summary" not in line)
    names: dict[str, object] = {}
    exec(compile(code, "README.md", "exec"), names)  # the README's own code
    scenario = names["scenario"]
    assert names["planner"].robot_radius == pytest.approx(scenario.planning_radius)  # type: ignore[attr-defined]
    assert names["planner"].camera == names["camera"]  # type: ignore[attr-defined]
    plan = names["plan"]
    assert plan.waypoints.shape[1] == 2  # type: ignore[attr-defined]
