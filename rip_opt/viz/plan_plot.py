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
from matplotlib.collections import LineCollection
from matplotlib.patches import Circle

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
) -> plt.Figure:
    """Draw ``plan`` over ``workspace``; the ellipses are the target's 2-σ ellipses of ``Σ_i(k)`` at ``μ_i``.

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

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, ax = new_axes(workspace.bounds)
    draw_boundary(ax, workspace.boundary)
    for obstacle in workspace.obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=KNOWN_COLOR, edgecolor=KNOWN_COLOR)
    for obstacle in sensed_obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=UNKNOWN_COLOR, edgecolor="#555555", alpha=0.7)
    if plan.tree is not None and plan.tree.n_nodes > 1:
        a, b = plan.tree.edges()
        segments = list(np.stack([a, b], axis=1))
        ax.add_collection(LineCollection(segments, colors=TREE_COLOR, linewidths=0.5, alpha=0.6, zorder=1))
        ax.plot(plan.tree.positions[:, 0], plan.tree.positions[:, 1], ".", color=TREE_COLOR, ms=1.5, zorder=1)
    mean = plan.offline_means[0, plan.object_index]
    covs = plan.target_covariances
    shades = np.linspace(0.15, 0.6, covs.shape[0])
    for k, cov in enumerate(covs):
        ax.add_patch(covariance_ellipse(mean, cov, 2.0, fill=False, edgecolor=OBJECT_COLOR, alpha=float(shades[k]),
                                        linewidth=1.4 if k in (0, covs.shape[0] - 1) else 0.8, zorder=3))
    ax.plot(*mean, "+", color=OBJECT_COLOR, ms=10, mew=2, zorder=4)
    w = plan.waypoints
    ax.plot(w[:, 0], w[:, 1], "-", color=PATH_COLOR, lw=2.0, zorder=4, label="informative path")
    dets = plan.dets[1:]
    points = ax.scatter(w[:, 0], w[:, 1], c=np.log10(dets), cmap="viridis", s=22, zorder=5, edgecolors="k",
                        linewidths=0.3)
    fig.colorbar(points, ax=ax, shrink=0.7, label="log10 det Σ_i after the measurement")
    ax.add_patch(Circle(tuple(w[0]), 0.12, color=ROBOT_COLOR, zorder=6))
    if plan.grasp_point is not None:
        g = plan.grasp_point
        ax.plot([w[-1, 0], g[0]], [w[-1, 1], g[1]], ":", color=GRASP_COLOR, lw=1.5, zorder=4)
        ax.plot(*g, "*", color=GRASP_COLOR, ms=14, zorder=6, label="grasp point x*")
    ax.legend(loc="upper left", fontsize=8)
    line = (f"{plan.status.value}: F = {plan.horizon}, J = {plan.cost:.4g}, det Σ_i(F+1) = {plan.final_det:.2e}, "
            f"{plan.nodes} nodes, {plan.time:.2f} s")
    ax.set_title(textwrap.fill(f"{title}: {line}" if title else line, 80), fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
