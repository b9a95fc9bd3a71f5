"""Drawing a scenario: boundary, known and unknown obstacles, regions, objects with prior ellipses, robot."""

from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle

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


def plot_scenario(scenario: Scenario, path: str | Path | None = None) -> plt.Figure:
    """Draw ``scenario``: known obstacles solid black, unknown ones hatched grey, regions, objects with their
    prior 1-σ and 3-σ ellipses, robot and sensing range.

    Parameters
    ----------
    scenario : Scenario
        The scenario to draw.
    path : str or Path, optional
        When given, the figure is also written there (PNG, 120 dpi).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (close it with ``plt.close`` when done).
    """
    fig, ax = new_axes(scenario.workspace.bounds)
    draw_boundary(ax, scenario.workspace.boundary)
    for region in scenario.workspace.regions:
        draw_geometry(ax, region.geometry, facecolor=REGION_COLOR, alpha=0.5, edgecolor="none")
        c = region.centroid
        ax.text(c[0], c[1], region.name, ha="center", va="center", fontsize=10, weight="bold")
    for obstacle in scenario.workspace.obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=KNOWN_COLOR, edgecolor=KNOWN_COLOR)
    for obstacle in scenario.unknown_obstacles:
        draw_geometry(ax, obstacle.geometry, facecolor=UNKNOWN_COLOR, alpha=0.6, edgecolor="#555555",
                      hatch="//" if obstacle.familiar else "..", linestyle="--")
    for obj in scenario.objects:
        ax.add_patch(Circle(obj.true_position, obj.radius, color=OBJECT_COLOR, zorder=4))
        cov = np.asarray(obj.prior_cov)
        for n_sigma, alpha in ((1.0, 0.35), (3.0, 0.15)):
            ax.add_patch(covariance_ellipse(obj.prior_mean, cov, n_sigma, facecolor=OBJECT_COLOR, alpha=alpha,
                                            edgecolor=OBJECT_COLOR, zorder=3))
        ax.plot(*obj.prior_mean, "+", color=OBJECT_COLOR, ms=10, mew=2, zorder=4)
        ax.text(obj.true_position[0], obj.true_position[1] + obj.radius + 0.1, obj.name, ha="center", fontsize=9)
    if scenario.robots:  # a team (docs/concepts/teams.md#scenarios): every robot that runs, named
        for member in scenario.team:
            spec = member.spec
            draw_robot(ax, spec.start_pose, spec.radius, spec.sensing_range)
            ax.text(spec.start_pose[0], spec.start_pose[1] - spec.radius - 0.25, member.name, ha="center",
                    fontsize=9)
    else:
        draw_robot(ax, scenario.robot.start_pose, scenario.robot.radius, scenario.robot.sensing_range)
    ax.set_title(textwrap.fill(f"{scenario.name}: {scenario.task}", 80), fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
