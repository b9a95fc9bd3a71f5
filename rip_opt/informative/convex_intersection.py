"""Intersections of many small convex polygons at once, in numpy (the chord tube's umbrae, issue 30).

Groups of convex polygons, each group's polygons intersected: the group's first polygon is clipped by every
edge of the others (Sutherland–Hodgman).  For a clipping edge ``a → b`` of a polygon with orientation ``σ``
(+1 counter-clockwise by its shoelace area, −1 clockwise), a point ``p`` is inside when

    s(p) = σ (b − a) × (p − a) ≥ 0,

and the edge ``pₖ → pₖ₊₁`` of the polygon being clipped keeps ``pₖ`` when ``s(pₖ) ≥ 0`` and adds the
crossing ``pₖ + t (pₖ₊₁ − pₖ)``, ``t = s(pₖ) / (s(pₖ) − s(pₖ₊₁))``, when the signs differ strictly.  The
intersection of convex sets is convex, so one pass per clipping edge is exact up to rounding; every group is
clipped in the same vectorised pass (the polygons padded to a common length), which replaces one GEOS
overlay per pair of polygons by a few dozen array operations for all of them.
"""

from __future__ import annotations

import numpy as np
import shapely

MERGE = 1e-12
"""Consecutive output vertices closer than this (m, in each coordinate) are merged into one."""


def orientation(polygons: np.ndarray) -> np.ndarray:
    """``σ`` per polygon of ``polygons (n, v, 2)``: +1 when the shoelace area is positive, else −1."""
    x, y = polygons[..., 0], polygons[..., 1]
    twice_area = (x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1)
    return np.where(twice_area > 0, 1.0, -1.0)


def intersect_convex_groups(polygons: np.ndarray, starts: np.ndarray, lengths: np.ndarray,
                            edges: tuple[int, ...] | None = None) -> np.ndarray:
    """Per group the intersection of its convex polygons as a shapely polygon, ``None`` where it is empty.

    ``polygons (n, v, 2)`` are convex polygons of ``v`` vertices each (not closed), grouped by consecutive
    rows: group ``g`` is rows ``starts[g] .. starts[g] + lengths[g] − 1`` (``lengths ≥ 1``).  An intersection
    of fewer than three vertices or of no area is empty.  ``edges``: clip by those edges of the group's other
    polygons only (edge ``k`` runs from vertex ``k`` to ``k + 1``), i.e. intersect the first polygon with the
    intersection of those edges' half-planes of the others (a superset of the full intersection); default all.
    """
    vertices, count = intersect_convex_vertices(polygons, starts, lengths, edges)
    out, unresolved = polygons_of(vertices, count)
    if np.any(unresolved):  # rare: GEOS's overlay of the group, pair by pair (the full polygons)
        for g in np.flatnonzero(unresolved).tolist():
            shapes = shapely.polygons(polygons[starts[g]:starts[g] + lengths[g]])
            acc = shapes[0]
            for shape in shapes[1:]:
                acc = shapely.intersection(acc, shape)
            out[g] = None if acc.is_empty or acc.area <= 0 else acc
    return out


def intersect_convex_vertices(polygons: np.ndarray, starts: np.ndarray, lengths: np.ndarray,
                              edges: tuple[int, ...] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`intersect_convex_groups` as vertices: ``(groups, w, 2)`` padded and the count of each (0: empty)."""
    n_groups = starts.shape[0]
    v = polygons.shape[1]
    current = polygons[starts].copy()
    count = np.full(n_groups, v)
    if n_groups == 0:
        return current, count
    sigma = orientation(polygons)
    for member in range(1, int(lengths.max())):
        active = np.flatnonzero((lengths > member) & (count >= 3))
        if active.size == 0:
            continue
        clipper = polygons[starts[active] + member]
        side = sigma[starts[active] + member]
        part, part_count = current[active], count[active]
        for edge in range(v) if edges is None else edges:
            a = clipper[:, edge]
            part, part_count = _clip(part, part_count, a, clipper[:, (edge + 1) % v] - a, side)
        if part.shape[1] > current.shape[1]:
            current = np.concatenate([current, np.zeros((n_groups, part.shape[1] - current.shape[1], 2))], axis=1)
        current[active] = part  # as wide as current: a clip never narrows the padded rows
        count[active] = part_count
    return current, count


def _clip(points: np.ndarray, count: np.ndarray, a: np.ndarray, e: np.ndarray,
          side: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One Sutherland–Hodgman pass of every polygon ``points (g, w, 2)`` (``count`` vertices each) by its own
    half-plane ``σ e × (p − a) ≥ 0`` (module docstring); returns the clipped polygons and their counts (0 for
    fewer than three vertices: an empty polygon or a sliver, from which nothing is clipped back)."""
    rows, width = points.shape[0], points.shape[1]
    slots = np.arange(width)
    valid = slots[None, :] < count[:, None]
    x, y = points[..., 0], points[..., 1]
    s = side[:, None] * (e[:, 0:1] * (y - a[:, 1:2]) - e[:, 1:2] * (x - a[:, 0:1]))
    # the next vertex's value, cyclically within each polygon's own count
    s_next = np.empty_like(s)
    s_next[:, :-1] = s[:, 1:]
    last = np.maximum(count - 1, 0)
    s_next[np.arange(rows), last] = s[:, 0]
    keep = (s >= 0) & valid
    # a strict change of sign: a vertex on the line is kept as it is, not doubled by a crossing at t = 0 or 1
    cross = (((s > 0) & (s_next < 0)) | ((s < 0) & (s_next > 0))) & valid
    emitted = keep.astype(np.int64) + cross
    total = emitted.sum(axis=1)
    out_width = max(width, int(total.max()))
    first = np.cumsum(emitted, axis=1) - emitted  # the output slot of each vertex's first emission
    first += (np.arange(rows) * out_width)[:, None]  # as flat indices into the output rows
    out = np.zeros((rows * out_width, 2))
    flat_points = points.reshape(-1, 2)
    keep_flat = keep.ravel()
    out[first.ravel()[keep_flat]] = flat_points[keep_flat]
    cross_flat = np.flatnonzero(cross.ravel())
    if cross_flat.size:
        r, c = np.divmod(cross_flat, width)
        nxt = np.where(c + 1 < count[r], cross_flat + 1, r * width)
        s_k, s_j = s.ravel()[cross_flat], s.ravel()[nxt]
        p_k, p_j = flat_points[cross_flat], flat_points[nxt]
        t = s_k / (s_k - s_j)  # the signs differ strictly, so s_k − s_j ≠ 0
        out[first.ravel()[cross_flat] + keep_flat[cross_flat]] = p_k + t[:, None] * (p_j - p_k)
    total[total < 3] = 0
    return out.reshape(rows, out_width, 2), total


def polygons_of(vertices: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """shapely polygons of the padded ``vertices (g, w, 2)`` with ``count`` vertices each (``None`` for fewer
    than three or for no area), and a mask of the rings that are not valid polygons (``None`` too: the caller
    intersects those groups otherwise).  Consecutive vertices within :data:`MERGE` of each other are one
    (the clipping edges of polygons that share a vertex cross there up to rounding)."""
    out = np.full(count.shape[0], None, dtype=object)
    unresolved = np.zeros(count.shape[0], dtype=bool)
    slots = np.arange(vertices.shape[1])[None, :]
    valid = slots < count[:, None]
    prev = np.where(slots == 0, np.maximum(count[:, None] - 1, 0), slots - 1)
    step = vertices - np.take_along_axis(vertices, prev[..., None], axis=1)
    distinct = valid & (np.abs(step).max(axis=2) > MERGE)
    kept = distinct.sum(axis=1)
    full = np.flatnonzero(kept >= 3)
    if full.size == 0:
        return out, unresolved
    coords = vertices[full][distinct[full]]
    index = np.repeat(np.arange(full.size), kept[full])
    made = shapely.polygons(shapely.linearrings(coords, indices=index))
    area = np.asarray(shapely.area(made), dtype=float)
    good = np.asarray(shapely.is_valid(made), dtype=bool)
    out[full[good & (area > 0)]] = made[good & (area > 0)]
    unresolved[full[~good]] = True
    return out, unresolved
