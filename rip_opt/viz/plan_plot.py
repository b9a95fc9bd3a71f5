"""Drawing an informative plan: the tree (light), the chosen path, covariance ellipses and the grasp point.

Reads only the plan record (:class:`rip_opt.informative.plan.InformativePlan`, with its optional
``tree``) and, for the background, the world values it was planned in (workspace, obstacles).
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.artist import Artist
from matplotlib.collections import LineCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from rip_opt.informative.plan import InformativePlan
from rip_opt.viz.style import (
    KNOWN_COLOR,
    OBJECT_COLOR,
    ROBOT_COLOR,
    UNKNOWN_COLOR,
    covariance_ellipse,
    draw_boundary,
    draw_geometry,
    new_axes,
)
from rip_opt.world.shapes import Obstacle
from rip_opt.world.workspace import Workspace

TREE_COLOR = "#b9c7d6"
PATH_COLOR = "#1b7837"
GRASP_COLOR = "#c51b7d"


def plot_plan(
    plan: InformativePlan,
    workspace: Workspace,
    path: str | Path | None = None,
    sensed_obstacles: Sequence[Obstacle] = (),
    title: str | None = None,
    robot_radius: float | None = None,
) -> plt.Figure:
    r"""Draw ``plan`` over ``workspace``: the tree, the path, the target's covariance ellipses, the grasp point.

    The ellipses are the 2-σ ellipses of the target's covariance $\Sigma_i(k)$ at its mean $\mu_i$,
    one per measurement of the plan: the prior $\Sigma_i(0)$ (thin, faint), the intermediate ones
    shaded darker as $k$ grows, and the last one $\Sigma_i(F+1)$ (thick, dark); the waypoint dots are
    coloured by $\log_{10}\det\Sigma_i$ after the reading taken there.  The legend (below the map)
    names each of them.

    Parameters
    ----------
    plan : InformativePlan
        The plan to draw (its tree too, when it kept one).
    workspace : Workspace
        The map it was planned in.
    path : str or Path, optional
        When given, the figure is also written there (PNG).
    sensed_obstacles : sequence of Obstacle
        Sensed obstacles the planner knew of, drawn grey.
    title : str, optional
        A title put before the plan's summary line.
    robot_radius : float, optional
        The disk the plan was made for (e.g. ``Scenario.planning_radius``), drawn at the start; by
        default the start is a dot.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = new_axes(workspace.bounds)
    handles: list[Artist] = []
    draw_boundary(ax, workspace.boundary)
    for obstacle in workspace.obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=KNOWN_COLOR, edgecolor=KNOWN_COLOR)
    for obstacle in sensed_obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=UNKNOWN_COLOR, edgecolor="#555555", alpha=0.7)
    if sensed_obstacles:
        handles.append(Patch(facecolor=UNKNOWN_COLOR, edgecolor="#555555", label="sensed obstacles"))
    if plan.tree is not None and plan.tree.n_nodes > 1:
        a, b = plan.tree.edges()
        segments = list(np.stack([a, b], axis=1))
        ax.add_collection(LineCollection(segments, colors=TREE_COLOR, linewidths=0.5, alpha=0.6, zorder=1))
        ax.plot(plan.tree.positions[:, 0], plan.tree.positions[:, 1], ".", color=TREE_COLOR, ms=1.5, zorder=1)
        handles.append(Line2D([], [], color=TREE_COLOR, lw=1, label=f"search tree ({plan.tree.n_nodes} nodes)"))
    mean = plan.offline_means[0, plan.object_index]
    covs = plan.target_covariances
    last = covs.shape[0] - 1
    shades = np.linspace(0.25, 1.0, covs.shape[0])
    for k, cov in enumerate(covs):
        ax.add_patch(covariance_ellipse(mean, cov, 2.0, fill=False, edgecolor=OBJECT_COLOR, alpha=float(shades[k]),
                                        linewidth=2.2 if k == last else 0.8, zorder=3))
    handles.append(Line2D([], [], color=OBJECT_COLOR, alpha=0.25, lw=0.8, label="prior 2σ ellipse Σ_i(0)"))
    if last > 1:
        handles.append(Line2D([], [], color=OBJECT_COLOR, alpha=0.6, lw=0.8,
                              label="2σ ellipse after each reading Σ_i(k)"))
    if last > 0:
        handles.append(Line2D([], [], color=OBJECT_COLOR, lw=2.2, label="2σ ellipse at the end Σ_i(F+1)"))
    ax.plot(*mean, "+", color=OBJECT_COLOR, ms=10, mew=2, zorder=4)
    handles.append(Line2D([], [], marker="+", ls="", color=OBJECT_COLOR, ms=10, mew=2, label="prior mean μ_i"))
    w = plan.waypoints
    ax.plot(w[:, 0], w[:, 1], "-", color=PATH_COLOR, lw=2.0, zorder=4)
    handles.append(Line2D([], [], color=PATH_COLOR, lw=2, label="informative path"))
    dets = plan.dets[1:]
    points = ax.scatter(w[:, 0], w[:, 1], c=np.log10(dets), cmap="viridis", s=22, zorder=5, edgecolors="k",
                        linewidths=0.3)
    handles.append(Line2D([], [], marker="o", ls="", mfc="#7fbf7f", mec="k", mew=0.3, ms=6,
                          label="waypoint (colour: log10 det Σ_i after its reading)"))
    fig.colorbar(points, ax=ax, shrink=0.7, label="log10 det Σ_i after the measurement")
    if robot_radius is not None:
        ax.add_patch(Circle(tuple(w[0]), robot_radius, color=ROBOT_COLOR, alpha=0.8, zorder=6))
        handles.append(Line2D([], [], marker="o", ls="", color=ROBOT_COLOR, ms=9,
                              label=f"start: planning disk, r = {robot_radius:g} m"))
    else:
        ax.plot(*w[0], "o", color=ROBOT_COLOR, ms=8, zorder=6)
        handles.append(Line2D([], [], marker="o", ls="", color=ROBOT_COLOR, ms=8, label="start"))
    if plan.grasp_point is not None:
        g = plan.grasp_point
        ax.plot([w[-1, 0], g[0]], [w[-1, 1], g[1]], ":", color=GRASP_COLOR, lw=1.5, zorder=4)
        ax.plot(*g, "*", color=GRASP_COLOR, ms=14, zorder=6)
        handles.append(Line2D([], [], marker="*", ls=":", color=GRASP_COLOR, ms=12, label="to the grasp point x*"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=7,
              framealpha=0.9)
    line = (f"{plan.status.value}: F = {plan.horizon}, J = {plan.cost:.4g}, det Σ_i(F+1) = {plan.final_det:.2e}, "
            f"{plan.nodes} nodes, {plan.time:.2f} s")
    ax.set_title(textwrap.fill(f"{title}: {line}" if title else line, 80), fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    return fig
