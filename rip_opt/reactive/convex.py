"""Small exact operations on convex polygons given as CCW vertex arrays ``(m, 2)``.

Half-planes are ``{z : n·(z − a) ≥ 0}``.  Used by the diffeomorphism (collars) and by the local free
space (cell clipping, projections, line intersections).
"""

from __future__ import annotations

import math

import numpy as np


def _next(a: np.ndarray) -> np.ndarray:
    """``np.roll(a, -1, axis=0)``: the same array, without ``roll``'s argument handling."""
    return np.concatenate((a[1:], a[:1]))


def vector_norm(v: np.ndarray) -> float:
    """``‖v‖ = sqrt(v·v)`` of a 1-D float vector: the same float as ``np.linalg.norm(v)`` (which computes
    exactly this) without its argument handling (a control step takes several)."""
    return math.sqrt(v.dot(v))


def row_norms(m: np.ndarray) -> np.ndarray:
    """``‖m_i‖ = sqrt(Σ_j m_ij²)`` per row of a 2-D float array: the same values as
    ``np.linalg.norm(m, axis=1)`` (which computes exactly this) without its argument handling."""
    return np.sqrt(np.add.reduce(m * m, axis=1))


def inward_normals(vertices: np.ndarray) -> np.ndarray:
    """Unit inward normals ``(m, 2)`` of the edges ``vᵢ → vᵢ₊₁`` of a CCW polygon (left normals)."""
    t = np.concatenate((vertices[1:], vertices[:1])) - vertices
    n = np.empty_like(t)
    n[:, 0] = -t[:, 1]
    n[:, 1] = t[:, 0]
    length = np.sqrt(np.add.reduce(n * n, axis=1))[:, None]  # np.linalg.norm(n, axis=1), the same floats
    return n / np.where(length > 0, length, 1.0)


def clip_halfplane(vertices: np.ndarray, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Sutherland–Hodgman clip of a convex polygon by ``{z : normal·(z − point) ≥ 0}``.

    With ``s_k = normal·(v_k − point)``, edge ``k → k+1`` emits ``v_k`` when ``s_k ≥ 0`` and then the
    crossing ``v_k + t (v_{k+1} − v_k)``, ``t = s_k / (s_k − s_{k+1})``, when the signs differ; all
    edges at once (the same sequence and arithmetic as the edge-by-edge loop).
    """
    if len(vertices) == 0:
        return vertices
    s = (vertices - point) @ normal
    keep = s >= 0
    if keep.all():
        return vertices
    if np.all(s <= 0):
        return np.empty((0, 2))
    nxt = np.concatenate([vertices[1:], vertices[:1]])
    s_next = np.concatenate([s[1:], s[:1]])
    cross = keep != (s_next >= 0)
    m = len(vertices)
    slots = np.empty((m, 2, 2))
    slots[:, 0] = vertices
    with np.errstate(divide="ignore", invalid="ignore"):  # t is used only where the signs differ
        t = s / (s - s_next)
        slots[:, 1] = vertices + t[:, None] * (nxt - vertices)
    res = slots.reshape(2 * m, 2)[np.column_stack([keep, cross]).reshape(-1)]
    if len(res) < 3:
        return np.empty((0, 2))
    return res


def polygon_area(vertices: np.ndarray) -> float:
    if len(vertices) < 3:
        return 0.0
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, _next(y)) - np.dot(_next(x), y))


def project_point(vertices: np.ndarray, q: np.ndarray, normals: np.ndarray | None = None) -> np.ndarray:
    """Euclidean projection of ``q`` onto the convex polygon (``q`` itself if inside); ``normals``: the
    polygon's :func:`inward_normals` when the caller already has them."""
    n = inward_normals(vertices) if normals is None else normals
    if np.all(np.einsum("ij,ij->i", q - vertices, n) >= 0):
        return q.copy()
    a = vertices
    b = _next(vertices)
    ab = b - a
    denom = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", q - a, ab) / np.where(denom > 0, denom, 1.0), 0.0, 1.0)
    cand = a + t[:, None] * ab
    k = int(np.argmin(np.einsum("ij,ij->i", cand - q, cand - q)))
    return cand[k]


def line_interval(vertices: np.ndarray, origin: np.ndarray, direction: np.ndarray,
                  normals: np.ndarray | None = None) -> tuple[float, float]:
    """``[t−, t+]`` with ``origin + t·direction`` inside the convex polygon; requires origin inside.
    ``normals``: the polygon's :func:`inward_normals` when the caller already has them."""
    n = inward_normals(vertices) if normals is None else normals
    s = np.einsum("ij,ij->i", origin - vertices, n)  # >= 0 inside
    rate = n @ direction
    lo, hi = -np.inf, np.inf
    neg = rate < -1e-15
    pos = rate > 1e-15
    if neg.any():
        hi = float(np.min(s[neg] / -rate[neg]))
    if pos.any():
        lo = float(np.max(-s[pos] / rate[pos]))
    return min(lo, 0.0), max(hi, 0.0)


def separating_halfplane(inner: np.ndarray, other: np.ndarray, tol: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Half-planes ``(point, normal)`` containing convex ``inner`` and excluding convex ``other``'s
    interior (candidate separating lines taken from the edges of both polygons)."""
    out = []
    n_in = inward_normals(inner)
    for k in range(len(inner)):
        # other on the outer side of inner's edge k
        if np.all((other - inner[k]) @ n_in[k] <= tol):
            out.append((inner[k], n_in[k]))
    n_ot = inward_normals(other)
    for k in range(len(other)):
        if np.all((inner - other[k]) @ n_ot[k] <= tol):
            out.append((other[k], -n_ot[k]))
    return out
