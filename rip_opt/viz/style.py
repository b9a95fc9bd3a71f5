"""Shared drawing helpers: workspace, obstacles, regions, objects, covariance ellipses (matplotlib)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Circle, Ellipse, Polygon
from shapely.geometry.base import BaseGeometry

KNOWN_COLOR = "#222222"
UNKNOWN_COLOR = "#9a9a9a"
REGION_COLOR = "#f3c969"
OBJECT_COLOR = "#2bb5c8"
ROBOT_COLOR = "#d95f02"
SENSING_COLOR = "#fdb863"


def new_axes(bounds: tuple[float, float, float, float], size: float = 7.0) -> tuple[plt.Figure, Axes]:
    """A figure with equal aspect fitted to ``bounds``."""
    xmin, ymin, xmax, ymax = bounds
    ratio = (ymax - ymin) / max(xmax - xmin, 1e-9)
    fig, ax = plt.subplots(figsize=(size, max(2.5, size * ratio)))
    ax.set_xlim(xmin - 0.2, xmax + 0.2)
    ax.set_ylim(ymin - 0.2, ymax + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return fig, ax


def draw_geometry(ax: Axes, geometry: BaseGeometry, **style: object) -> None:
    """Fill a shapely polygon or multipolygon."""
    polys = getattr(geometry, "geoms", [geometry])
    for poly in polys:
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        ax.add_patch(Polygon(np.asarray(poly.exterior.coords), closed=True, **style))


def draw_boundary(ax: Axes, vertices: Sequence[tuple[float, float]]) -> None:
    pts = np.asarray(vertices)
    ax.add_patch(Polygon(pts, closed=True, fill=False, edgecolor=KNOWN_COLOR, linewidth=2.0))


def covariance_ellipse(mean: Iterable[float], cov: np.ndarray, n_sigma: float, **style: object) -> Ellipse:
    """The ``n_sigma`` ellipse ``{x : (x − μ)ᵀ Σ⁻¹ (x − μ) = n²}`` of a 2×2 covariance."""
    vals, vecs = np.linalg.eigh(np.asarray(cov, dtype=float))
    vals = np.clip(vals, 0.0, None)
    angle = float(np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1])))
    width, height = 2 * n_sigma * np.sqrt(vals[1]), 2 * n_sigma * np.sqrt(vals[0])
    center = tuple(float(c) for c in mean)
    return Ellipse((center[0], center[1]), width, height, angle=angle, **style)


def draw_robot(ax: Axes, pose: Sequence[float], radius: float, sensing_range: float | None = None) -> None:
    x, y, psi = pose
    ax.add_patch(Circle((x, y), radius, color=ROBOT_COLOR, alpha=0.9, zorder=5))
    ax.plot([x, x + radius * np.cos(psi)], [y, y + radius * np.sin(psi)], color="white", lw=2, zorder=6)
    if sensing_range is not None:
        ax.add_patch(Circle((x, y), sensing_range, fill=False, ls="--", color=SENSING_COLOR, lw=1.2, zorder=2))
