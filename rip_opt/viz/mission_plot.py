"""Figures and animations of a mission run: path coloured by action, sensed obstacles, belief ellipses."""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.patches import Circle, Polygon

from rip_opt.sim.result import MissionResult
from rip_opt.viz.style import (
    KNOWN_COLOR,
    OBJECT_COLOR,
    REGION_COLOR,
    UNKNOWN_COLOR,
    covariance_ellipse,
    draw_boundary,
    draw_geometry,
    draw_robot,
    new_axes,
)
from rip_opt.world.scenario import Scenario

ACTION_COLORS = {"grasp": "#1b9e77", "release": "#7570b3", "disassemble": "#e7298a", "idle": "#999999"}


def _draw_world(ax: Axes, scenario: Scenario, result: MissionResult) -> None:
    draw_boundary(ax, scenario.workspace.boundary)
    for region in scenario.workspace.regions:
        draw_geometry(ax, region.geometry, facecolor=REGION_COLOR, alpha=0.45, edgecolor="none")
        c = region.centroid
        ax.text(c[0], c[1] - 0.45, region.name, ha="center", fontsize=9, weight="bold")
    for obstacle in scenario.workspace.obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=KNOWN_COLOR, edgecolor=KNOWN_COLOR)
    sensed = {name for name, _ in result.trace.sensed_obstacles}
    for obstacle in scenario.unknown_obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=UNKNOWN_COLOR, alpha=0.35, edgecolor="#777777", linestyle="--")
    for name, vertices in result.trace.sensed_obstacles:
        ax.add_patch(Polygon(vertices, closed=True, facecolor="#444444", alpha=0.75, edgecolor="black", lw=1))
        cx, cy = vertices.mean(axis=0)
        ax.text(float(cx), float(cy), name, fontsize=7, color="white", ha="center", va="center")
    del sensed


def _action_kind(result: MissionResult, index: int) -> str:
    if 0 <= index < len(result.actions):
        return result.actions[index].kind
    return "idle"


def plot_mission(scenario: Scenario, result: MissionResult, path: str | Path | None = None) -> plt.Figure:
    """The whole run: path coloured by action, sensed obstacles, the prior and final belief ellipses, replanning.

    Parameters
    ----------
    scenario : Scenario
        The scenario the mission ran on.
    result : MissionResult
        The run.
    path : str or Path, optional
        When given, the figure is also written there (PNG).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = new_axes(scenario.workspace.bounds)
    _draw_world(ax, scenario, result)
    trace = result.trace
    if trace.poses.shape[0] > 1:
        pts = trace.poses[:, :2]
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        colors = [ACTION_COLORS.get(_action_kind(result, int(a)), "#999999") for a in trace.action_index[1:]]
        ax.add_collection(LineCollection(list(segs), colors=colors, linewidths=2.0, zorder=4))
    for _, waypoints in trace.planned_paths:
        ax.plot(waypoints[:, 0], waypoints[:, 1], "o", ms=3, color="#66a61e", alpha=0.6, zorder=5)
    # Belief ellipses: the prior (first snapshot) and the final belief.
    if trace.belief_means.shape[0]:
        for snap, alpha, style in ((0, 0.5, ":"), (-1, 0.9, "-")):
            mean, cov = trace.belief_means[snap], trace.belief_covariances[snap]
            for j in range(mean.shape[0]):
                block = cov[2 * j:2 * j + 2, 2 * j:2 * j + 2]
                ax.add_patch(covariance_ellipse(mean[j], block, 3.0, fill=False, edgecolor=OBJECT_COLOR,
                                                linestyle=style, alpha=alpha, lw=1.5, zorder=6))
    if trace.object_positions.shape[0]:
        for j, name in enumerate(trace.object_names):
            start, end = trace.object_positions[0, j], trace.object_positions[-1, j]
            rho = scenario.objects[j].radius
            ax.add_patch(Circle(start, rho, fill=False, edgecolor=OBJECT_COLOR, ls="--", zorder=6))
            ax.add_patch(Circle(end, rho, color=OBJECT_COLOR, zorder=7))
            ax.text(end[0], end[1] + rho + 0.08, name, ha="center", fontsize=8, zorder=8)
        draw_robot(ax, trace.poses[-1], scenario.robot.radius)
    for ev in result.replans:
        ax.plot(*ev.position, marker="*", ms=12, color="#d95f02", zorder=9)
    handles = [plt.Line2D([], [], color=c, lw=2, label=k) for k, c in ACTION_COLORS.items() if k != "idle"]
    handles.append(plt.Line2D([], [], marker="*", ls="", color="#d95f02", ms=10, label="replanning"))
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.8)
    verdict = "success" if result.success else f"failed ({result.status})"
    ax.set_title(textwrap.fill(f"{scenario.name}, seed {result.seed}: {verdict} — {len(result.actions)} actions, "
                               f"{len(result.replans)} replans, {len(result.fixes)} Fix moves", 90), fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def animate_mission(scenario: Scenario, result: MissionResult, path: str | Path, fps: int = 12,
                    max_frames: int = 240) -> Path:
    """A GIF of the run (Pillow writer, no external tools).

    Parameters
    ----------
    scenario : Scenario
        The scenario the mission ran on.
    result : MissionResult
        The run.
    path : str or Path
        The GIF to write.
    fps : int
        Frames per second.
    max_frames : int
        At most this many trace samples (evenly spaced) become frames.

    Returns
    -------
    Path
        ``path``.
    """
    trace = result.trace
    fig, ax = new_axes(scenario.workspace.bounds, size=5.5)
    _draw_world(ax, scenario, result)
    n = trace.poses.shape[0]
    frames = np.unique(np.linspace(0, max(n - 1, 0), min(max_frames, max(n, 1))).astype(int))
    (line,) = ax.plot([], [], color="#d95f02", lw=1.5)
    robot = Circle((0, 0), scenario.robot.radius, color="#d95f02", zorder=6)
    ax.add_patch(robot)
    objects = [Circle((0, 0), o.radius, color=OBJECT_COLOR, zorder=5) for o in scenario.objects]
    for patch in objects:
        ax.add_patch(patch)
    title = ax.set_title("", fontsize=9)

    def update(k: int) -> list[Artist]:
        line.set_data(trace.poses[: k + 1, 0], trace.poses[: k + 1, 1])
        robot.center = tuple(trace.poses[k, :2])
        for j, patch in enumerate(objects):
            patch.center = tuple(trace.object_positions[k, j])
        kind = _action_kind(result, int(trace.action_index[k]))
        title.set_text(f"t = {trace.times[k]:.1f} s  {kind}")
        return [line, robot, *objects, title]

    anim = FuncAnimation(fig, update, frames=frames, blit=False)
    out = Path(path)
    anim.save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out
