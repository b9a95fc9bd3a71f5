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
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon

from rip_opt.errors import ScenarioError
from rip_opt.sim.result import MissionResult
from rip_opt.viz.style import (
    KNOWN_COLOR,
    OBJECT_COLOR,
    REGION_COLOR,
    ROBOT_COLOR,
    UNKNOWN_COLOR,
    covariance_ellipse,
    draw_boundary,
    draw_geometry,
    draw_robot,
    new_axes,
)
from rip_opt.viz.timeline import MissionTimeline
from rip_opt.world.scenario import Scenario

ACTION_COLORS = {"grasp": "#1b9e77", "release": "#7570b3", "disassemble": "#e7298a", "idle": "#999999"}
"""Path colour per action kind; every Fix-mode action (its grasps too) takes the ``"disassemble"`` colour."""

FIX_LABEL = "Fix-mode moves"
"""The legend's name of Fix mode's actions (the README's word)."""
REPLAN_COLOR = "#d95f02"
PLAN_COLOR = "#66a61e"
LABEL_BOX = {"boxstyle": "round,pad=0.15", "facecolor": "white", "alpha": 0.7, "edgecolor": "none"}


def _free_label_spot(x: float, y: float, avoid: list[tuple[float, float, float]], step: float) -> tuple[float, float]:
    """``(x, y)`` moved down or up by multiples of ``step`` until no disk ``(cx, cy, r)`` of ``avoid`` covers it."""
    for k in (0, -1, 1, -2, 2, -3, 3):
        cy = y + k * step
        if all(np.hypot(x - ax_, cy - ay) > r + 0.5 * step for ax_, ay, r in avoid):
            return x, cy
    return x, y


def _draw_world(ax: Axes, scenario: Scenario, result: MissionResult,
                avoid: list[tuple[float, float, float]] | None = None) -> None:
    """Boundary, regions (labels kept off the disks ``avoid``), known, unknown and sensed obstacles."""
    draw_boundary(ax, scenario.workspace.boundary)
    for region in scenario.workspace.regions:
        draw_geometry(ax, region.geometry, facecolor=REGION_COLOR, alpha=0.45, edgecolor="none")
        c = region.centroid
        x, y = _free_label_spot(float(c[0]), float(c[1]) - 0.45, avoid or [], 0.3)
        ax.text(x, y, region.name, ha="center", va="center", fontsize=9, weight="bold", zorder=11, bbox=LABEL_BOX)
    for obstacle in scenario.workspace.obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=KNOWN_COLOR, edgecolor=KNOWN_COLOR)
    for obstacle in scenario.unknown_obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=UNKNOWN_COLOR, alpha=0.35, edgecolor="#777777", linestyle="--")
    for name, vertices in result.trace.sensed_obstacles:
        ax.add_patch(Polygon(vertices, closed=True, facecolor="#444444", alpha=0.75, edgecolor="black", lw=1))
        cx, cy = vertices.mean(axis=0)
        ax.text(float(cx), float(cy), name, fontsize=7, color="white", ha="center", va="center")


def _action_kind(result: MissionResult, index: int) -> str:
    """The colour key of the action at ``index`` of the log: ``"disassemble"`` for every Fix-mode action."""
    if 0 <= index < len(result.actions):
        action = result.actions[index]
        return "disassemble" if action.fix else str(action.kind)
    return "idle"


def _axes(scenario: Scenario, ax: Axes | None, size: float = 7.0) -> tuple[plt.Figure, Axes]:
    if ax is None:
        return new_axes(scenario.workspace.bounds, size=size)
    xmin, ymin, xmax, ymax = scenario.workspace.bounds
    ax.set_xlim(xmin - 0.2, xmax + 0.2)
    ax.set_ylim(ymin - 0.2, ymax + 0.2)
    ax.set_aspect("equal")
    return ax.figure, ax  # type: ignore[return-value]


def mission_title(scenario: Scenario, result: MissionResult) -> str:
    """The figure's title: verdict, actions, replans and Fix-mode moves (:attr:`MissionResult.fix_moves`)."""
    verdict = "success" if result.success else f"failed ({getattr(result.status, 'value', result.status)})"
    return (f"{scenario.name}, seed {result.seed}: {verdict} — {len(result.actions)} actions, "
            f"{len(result.replans)} replans, {result.fix_moves} {FIX_LABEL}")


def plot_mission(scenario: Scenario, result: MissionResult, path: str | Path | None = None,
                 ax: Axes | None = None) -> plt.Figure:
    """The whole run: path coloured by action, sensed obstacles, the prior and final belief ellipses, replanning.

    The legend (right of the map, so it covers nothing) names only what is drawn: the action kinds the
    path shows (Fix mode's as "Fix-mode moves"), replanning, planned waypoints, the prior (dotted) and
    final (solid) 3-σ belief ellipses, the objects' start (dashed circle) and end (filled) disks and
    the robot's disk at the end.  The title counts Fix mode as the summary does
    (:attr:`~rip_opt.sim.result.MissionResult.fix_moves`).

    Parameters
    ----------
    scenario : Scenario
        The scenario the mission ran on.
    result : MissionResult
        The run.
    path : str or Path, optional
        When given, the figure is also written there (PNG).
    ax : matplotlib.axes.Axes, optional
        Draw into these axes (e.g. a panel of a larger figure) instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    own = ax is None
    fig, ax = _axes(scenario, ax, size=8.5 if own else 7.0)
    trace = result.trace
    robot_end = trace.poses[-1] if trace.poses.shape[0] else None
    avoid = [] if robot_end is None else [(float(robot_end[0]), float(robot_end[1]), scenario.robot.radius)]
    _draw_world(ax, scenario, result, avoid)
    handles: list[Artist] = []
    if trace.poses.shape[0] > 1:
        pts = trace.poses[:, :2]
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        kinds = [_action_kind(result, int(a)) for a in trace.action_index[1:]]
        ax.add_collection(LineCollection(list(segs), colors=[ACTION_COLORS.get(k, "#999999") for k in kinds],
                                         linewidths=2.0, zorder=4))
        names = {"grasp": "grasp (drive to the object)", "release": "release (carry to the region)",
                 "disassemble": FIX_LABEL, "idle": "idle"}
        for kind in ACTION_COLORS:
            if kind in kinds:
                handles.append(Line2D([], [], color=ACTION_COLORS[kind], lw=2, label=names[kind]))
    if trace.planned_paths:
        for _, waypoints in trace.planned_paths:
            ax.plot(waypoints[:, 0], waypoints[:, 1], "o", ms=3, color=PLAN_COLOR, alpha=0.6, zorder=5)
        handles.append(Line2D([], [], marker="o", ls="", ms=4, color=PLAN_COLOR, alpha=0.6,
                              label="planned waypoints"))
    # Belief ellipses: the prior (first snapshot) and the final belief.
    if trace.belief_means.shape[0]:
        for snap, alpha, style in ((0, 0.5, ":"), (-1, 0.9, "-")):
            mean, cov = trace.belief_means[snap], trace.belief_covariances[snap]
            for j in range(mean.shape[0]):
                block = cov[2 * j:2 * j + 2, 2 * j:2 * j + 2]
                ax.add_patch(covariance_ellipse(mean[j], block, 3.0, fill=False, edgecolor=OBJECT_COLOR,
                                                linestyle=style, alpha=alpha, lw=1.5, zorder=6))
        handles.append(Line2D([], [], color=OBJECT_COLOR, ls=":", alpha=0.5, lw=1.5, label="prior belief, 3σ"))
        handles.append(Line2D([], [], color=OBJECT_COLOR, ls="-", alpha=0.9, lw=1.5, label="final belief, 3σ"))
    if trace.object_positions.shape[0]:
        placed: list[tuple[float, float, float]] = []  # labels drawn so far: the next one keeps off them
        for j, name in enumerate(trace.object_names):
            start, end = trace.object_positions[0, j], trace.object_positions[-1, j]
            rho = scenario.objects[j].radius
            ax.add_patch(Circle(start, rho, fill=False, edgecolor=OBJECT_COLOR, ls="--", zorder=6))
            ax.add_patch(Circle(end, rho, color=OBJECT_COLOR, zorder=7))
            x, y = _free_label_spot(float(end[0]), float(end[1]) + rho + 0.12, avoid + placed, 2 * rho + 0.24)
            placed.append((x, y, 0.02 * max(scenario.workspace.bounds[2] - scenario.workspace.bounds[0], 1.0)))
            ax.text(x, y, name, ha="center", va="center", fontsize=8, zorder=11, bbox=LABEL_BOX)
        handles.append(Line2D([], [], marker="o", ls="", mfc="none", mec=OBJECT_COLOR, ms=8,
                              label="object at the start (true, dashed)"))
        handles.append(Line2D([], [], marker="o", ls="", color=OBJECT_COLOR, ms=8, label="object at the end (true)"))
    if robot_end is not None:
        draw_robot(ax, robot_end, scenario.robot.radius)
        handles.append(Line2D([], [], marker="o", ls="", color=ROBOT_COLOR, ms=9, label="robot at the end"))
    _draw_teammates(ax, scenario, result)
    for ev in result.replans:
        ax.plot(*ev.position, marker="*", ms=12, color=REPLAN_COLOR, zorder=9)
    if result.replans:
        handles.append(Line2D([], [], marker="*", ls="", color=REPLAN_COLOR, ms=10, label="replanning"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=7,
              framealpha=0.9)
    ax.set_title(textwrap.fill(mission_title(scenario, result), 90), fontsize=9)
    if own:
        fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    return fig


def _draw_teammates(ax: Axes, scenario: Scenario, result: MissionResult) -> None:
    """A team's other robots (docs/concepts/teams.md#running-a-team): each path coloured by its own actions, its
    disk at the end, every robot named."""
    if not result.members:
        return
    for k, (member, robot) in enumerate(zip(result.members, scenario.team, strict=False)):
        trace = member.trace
        if not trace.poses.shape[0]:
            continue
        if k > 0 and trace.poses.shape[0] > 1:
            pts = trace.poses[:, :2]
            segs = np.stack([pts[:-1], pts[1:]], axis=1)
            kinds = [_action_kind(member, int(a)) for a in trace.action_index[1:]]
            ax.add_collection(LineCollection(list(segs), colors=[ACTION_COLORS.get(c, "#999999") for c in kinds],
                                             linewidths=2.0, zorder=4, linestyles="--"))
        end = trace.poses[-1]
        if k > 0:
            draw_robot(ax, end, robot.spec.radius)
        ax.text(float(end[0]), float(end[1]) - robot.spec.radius - 0.2, robot.name, ha="center", va="center",
                fontsize=8, zorder=11, bbox=LABEL_BOX)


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
        index = int(trace.action_index[k])
        action = result.actions[index] if 0 <= index < len(result.actions) else None
        doing = "idle" if action is None else action.atom + (" [Fix]" if action.fix else "")
        title.set_text(f"t = {trace.times[k]:.1f} s  {doing}")
        return [line, robot, *objects, title]

    anim = FuncAnimation(fig, update, frames=frames, blit=False)
    out = Path(path)
    anim.save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out


def _latest(times: np.ndarray, t: float) -> int:
    """Index of the last entry of the sorted ``times`` at or before ``t`` (−1 when none)."""
    return int(np.searchsorted(times, t + 1e-9, side="right")) - 1


def plot_snapshot(scenario: Scenario, result: MissionResult, time: float, ax: Axes | None = None,
                  timeline: MissionTimeline | None = None, n_sigma: float = 3.0) -> plt.Figure:
    """The run as it was at ``time``: path so far, robot, objects, latest belief, sensed obstacles, plan.

    Parameters
    ----------
    scenario : Scenario
        The scenario the mission ran on.
    result : MissionResult
        The run.
    time : float
        Simulated time (s); the last trace sample at or before it is drawn.
    ax : matplotlib.axes.Axes, optional
        Draw into these axes instead of a new figure.
    timeline : MissionTimeline, optional
        From :func:`rip_opt.viz.mission_timeline`: sensed obstacles are then drawn only once first
        sensed (without it, the final sensed shapes are drawn at every time).
    n_sigma : float
        Size of the belief ellipses (``n_sigma``-σ of each object's 2×2 marginal).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ScenarioError
        When the trace is empty.
    """
    trace = result.trace
    if trace.times.size == 0:
        raise ScenarioError(f"the result of {result.scenario!r} has an empty trace; there is nothing to draw")
    own = ax is None
    fig, ax = _axes(scenario, ax, size=5.0)
    k = max(_latest(trace.times, time), 0)
    t = float(trace.times[k])
    avoid = [(float(trace.poses[k, 0]), float(trace.poses[k, 1]), scenario.robot.radius)]
    draw_boundary(ax, scenario.workspace.boundary)
    for region in scenario.workspace.regions:
        draw_geometry(ax, region.geometry, facecolor=REGION_COLOR, alpha=0.45, edgecolor="none")
        cx, cy = _free_label_spot(float(region.centroid[0]), float(region.centroid[1]), avoid, 0.3)
        ax.text(cx, cy, region.name, ha="center", va="center", fontsize=8, weight="bold", zorder=11, bbox=LABEL_BOX)
    for obstacle in scenario.workspace.obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=KNOWN_COLOR, edgecolor=KNOWN_COLOR)
    for obstacle in scenario.unknown_obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=UNKNOWN_COLOR, alpha=0.25, edgecolor="#777777", linestyle="--")
    shapes = ([(s.name, s.vertices) for s in timeline.sensed if s.first_seen <= t + 1e-9] if timeline is not None
              else list(trace.sensed_obstacles))
    for _, vertices in shapes:
        ax.add_patch(Polygon(vertices, closed=True, facecolor="#444444", alpha=0.75, edgecolor="black", lw=1))
    plans = [w for when, w in trace.planned_paths if when <= t + 1e-9]
    if plans:
        ax.plot(plans[-1][:, 0], plans[-1][:, 1], "o--", ms=3, lw=1, color="#66a61e", zorder=4)
    ax.plot(trace.poses[: k + 1, 0], trace.poses[: k + 1, 1], color="#1b9e77", lw=1.5, zorder=4)
    s = _latest(trace.belief_times, t)
    if s >= 0:
        mean, cov = trace.belief_means[s], trace.belief_covariances[s]
        for j in range(mean.shape[0]):
            ax.add_patch(covariance_ellipse(mean[j], cov[2 * j:2 * j + 2, 2 * j:2 * j + 2], n_sigma, fill=False,
                                            edgecolor="#e7298a", lw=1.2, zorder=6))
    held = int(trace.holding[k])
    for j, name in enumerate(trace.object_names):
        centre = trace.object_positions[k, j]
        ax.add_patch(Circle(tuple(centre), scenario.objects[j].radius, color=OBJECT_COLOR, zorder=5,
                            ec="#d95f02" if j == held else OBJECT_COLOR, lw=2))
        rho = scenario.objects[j].radius
        x, y = _free_label_spot(float(centre[0]), float(centre[1]) + rho + 0.12, avoid, 2 * rho + 0.24)
        ax.text(x, y, name, ha="center", va="center", fontsize=7, zorder=11, bbox=LABEL_BOX)
    for ev in result.replans:
        if ev.time <= t + 1e-9:
            ax.plot(*ev.position, marker="*", ms=11, color="#d95f02", zorder=8)
    draw_robot(ax, trace.poses[k], scenario.robot.radius)
    index = int(trace.action_index[k])
    doing = result.actions[index].atom if 0 <= index < len(result.actions) else "idle"
    ax.set_title(f"t = {t:.1f} s: {doing}", fontsize=9)
    if own:
        fig.tight_layout()
    return fig


def plot_belief_dets(result: MissionResult, ax: Axes | None = None) -> plt.Figure:
    r"""$\det\Sigma_i$ of each object's belief over time (log scale), with replanning and Fix events marked.

    Parameters
    ----------
    result : MissionResult
        The run; its trace's belief snapshots are used.
    ax : matplotlib.axes.Axes, optional
        Draw into these axes instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 3.2))
    else:
        fig = ax.figure  # type: ignore[assignment]
    trace = result.trace
    for j, name in enumerate(trace.object_names):
        dets = [float(np.linalg.det(c[2 * j:2 * j + 2, 2 * j:2 * j + 2])) for c in trace.belief_covariances]
        ax.semilogy(trace.belief_times, dets, "o-", ms=3, label=name)
    for ev in result.replans:
        ax.axvline(ev.time, color="#d95f02", ls="--", lw=0.8)
    for fx in result.fixes:
        ax.axvline(fx.time, color="#e7298a", ls=":", lw=1.2)
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel("det Σ_i")
    ax.set_title("belief determinant per object (dashed: replanning, dotted: Fix)", fontsize=9)
    if trace.object_names:
        ax.legend(fontsize=8)
    return fig
