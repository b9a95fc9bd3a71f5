"""Snapshot and belief plots of a mission, checked against the trace they draw from."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.patches import Circle, Ellipse, Polygon

import rip_opt
from rip_opt.errors import ScenarioError
from rip_opt.sim.result import MissionResult
from rip_opt.viz import mission_timeline, plot_belief_dets, plot_mission, plot_snapshot


@pytest.fixture(scope="module")
def run() -> tuple[rip_opt.Scenario, MissionResult]:
    scenario = rip_opt.load_scenario("front")
    return scenario, rip_opt.run_mission(scenario, seed=0)


def test_snapshot_draws_the_state_at_that_time(run: tuple[rip_opt.Scenario, MissionResult]) -> None:
    scenario, result = run
    trace = result.trace
    timeline = mission_timeline(result, scenario)
    for t in (0.0, float(trace.times[len(trace.times) // 3]), float(trace.times[-1])):
        fig = plot_snapshot(scenario, result, t, timeline=timeline)
        ax = fig.axes[0]
        k = int(np.searchsorted(trace.times, t + 1e-9, side="right")) - 1
        robot = [p for p in ax.patches if isinstance(p, Circle) and p.radius == pytest.approx(scenario.robot.radius)]
        assert any(np.allclose(p.center, trace.poses[k, :2]) for p in robot)
        for j, obj in enumerate(scenario.objects):
            disks = [p for p in ax.patches if isinstance(p, Circle) and p.radius == pytest.approx(obj.radius)]
            assert any(np.allclose(p.center, trace.object_positions[k, j]) for p in disks)
        # Dark polygons: exactly the sensed shapes first hit by then (regions and map are drawn otherwise).
        sensed = [p for p in ax.patches if isinstance(p, Polygon) and p.get_facecolor()[:3] == pytest.approx(
            matplotlib.colors.to_rgb("#444444"))]
        assert len(sensed) == sum(s.first_seen <= trace.times[k] + 1e-9 for s in timeline.sensed)
        # Belief ellipses: the latest snapshot's 3-σ axes, 2·3·√λ of each marginal.
        s = int(np.searchsorted(trace.belief_times, trace.times[k] + 1e-9, side="right")) - 1
        ellipses = [p for p in ax.patches if isinstance(p, Ellipse)]
        cov = trace.belief_covariances[s][:2, :2]
        axes_lengths = sorted(6 * np.sqrt(np.linalg.eigvalsh(cov)))
        assert any(np.allclose(sorted((e.width, e.height)), axes_lengths) for e in ellipses)
        plt.close(fig)


def test_plots_draw_into_given_axes(run: tuple[rip_opt.Scenario, MissionResult]) -> None:
    scenario, result = run
    fig, axes = plt.subplots(1, 3)
    assert plot_mission(scenario, result, ax=axes[0]) is fig
    assert plot_snapshot(scenario, result, 10.0, ax=axes[1]) is fig
    assert plot_belief_dets(result, ax=axes[2]) is fig
    assert all(ax.has_data() or ax.patches for ax in axes)
    lines = axes[2].get_lines()
    assert len(lines[0].get_xdata()) == result.trace.belief_times.shape[0]
    plt.close(fig)


def test_snapshot_of_an_empty_trace_is_refused() -> None:
    failed = rip_opt.run_mission("front", seed=-1)
    with pytest.raises(ScenarioError, match="empty trace"):
        plot_snapshot(rip_opt.load_scenario("front"), failed, 0.0)
