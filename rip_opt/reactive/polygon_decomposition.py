"""Convex decomposition of a simple polygon and the tree of its convex pieces.

A polygon is split into triangles (constrained Delaunay triangulation, no Steiner points), then the
triangles are merged greedily across their shared diagonals while the union stays convex
(Hertel–Mehlhorn: the result has at most four times the minimum number of convex pieces).  The
pieces form a tree through their shared edges (the dual graph of a decomposition of a simple
polygon is a tree); the root is the largest piece, or the given piece that touches the workspace
boundary.  Purging goes leaf-first: :attr:`PieceTree.purge_order` lists children before parents and
ends with the root.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from rip_opt.errors import GeometryError

_COLLINEAR_TOL = 1e-12


@dataclass(frozen=True)
class ConvexPiece:
    """One convex piece: CCW vertices ``(m, 2)``; for a child ``vertices[0] -> vertices[1]`` is the
    edge shared with ``parent`` (``-1`` for the root)."""

    vertices: np.ndarray
    parent: int
    depth: int

    @property
    def shared_edge(self) -> np.ndarray | None:
        """The edge ``(2, 2)`` shared with the parent, oriented CCW along this piece, or None."""
        return None if self.parent < 0 else self.vertices[:2].copy()

    @property
    def polygon(self) -> Polygon:
        return Polygon(self.vertices)


@dataclass(frozen=True)
class PieceTree:
    """The convex pieces of one polygon as a tree; ``purge_order`` ends with ``root``."""

    pieces: tuple[ConvexPiece, ...]
    root: int
    purge_order: tuple[int, ...]



def _next(a: np.ndarray) -> np.ndarray:
    """``np.roll(a, -1, axis=0)``: the same array, without ``roll``'s argument handling."""
    return np.concatenate((a[1:], a[:1]))


def _prev(a: np.ndarray) -> np.ndarray:
    """``np.roll(a, 1, axis=0)``: the same array, without ``roll``'s argument handling."""
    return np.concatenate((a[-1:], a[:-1]))

def _signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, _next(y)) - np.dot(_next(x), y))


def ccw_vertices(polygon: Polygon) -> np.ndarray:
    """Exterior vertices of ``polygon`` in counter-clockwise order, without the closing repeat and
    without collinear or duplicate vertices."""
    if polygon.is_empty or polygon.geom_type != "Polygon":
        raise GeometryError(f"expected a single non-empty Polygon, got {polygon.geom_type}")
    v = np.asarray(polygon.exterior.coords, dtype=float)[:-1]
    if _signed_area(v) < 0:
        v = v[::-1]
    return _drop_collinear(v)


def _drop_collinear(v: np.ndarray) -> np.ndarray:
    """Remove duplicate vertices and vertices lying on the segment between their neighbours."""
    for _ in range(len(v)):
        if len(v) <= 3:
            break
        a = v - _prev(v)
        b = _next(v) - v
        cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        scale = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
        bad = np.abs(cross) <= 1e-9 * scale
        bad |= scale == 0.0
        if not bad.any():
            break
        v = np.delete(v, int(np.flatnonzero(bad)[0]), axis=0)
    return v


def _is_convex_ccw(v: np.ndarray) -> bool:
    prev = _prev(v)
    nxt = _next(v)
    a = v - prev
    b = nxt - v
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return bool(np.all(cross >= -_COLLINEAR_TOL * (1.0 + np.abs(v).max()) ** 2))


def _triangles(polygon: Polygon, vertices: np.ndarray) -> list[list[int]]:
    """Triangles of ``polygon`` as CCW index triples into ``vertices``."""
    index = {(float(x), float(y)): k for k, (x, y) in enumerate(vertices)}
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(Polygon(vertices)))
    out: list[list[int]] = []
    for tri in tris:
        coords = np.asarray(tri.exterior.coords)[:-1]
        try:
            ids = [index[(float(x), float(y))] for x, y in coords]
        except KeyError as exc:
            raise GeometryError("triangulation introduced a vertex not on the polygon") from exc
        if _signed_area(vertices[ids]) < 0:
            ids = ids[::-1]
        if abs(_signed_area(vertices[ids])) > 0:
            out.append(ids)
    if not out:
        raise GeometryError("polygon has zero area; it cannot be decomposed")
    return out


def _merge(p: list[int], q: list[int], a: int, b: int) -> list[int]:
    """Merge CCW cycles ``p`` (containing edge a->b) and ``q`` (containing edge b->a)."""
    ip = p.index(b)
    part_p = [p[(ip + k) % len(p)] for k in range(len(p))]  # starts at b, ends at a
    iq = q.index(a)
    part_q = [q[(iq + k) % len(q)] for k in range(len(q))]  # starts at a, ends at b
    return part_p + part_q[1:-1]


def convex_decomposition(polygon: Polygon) -> list[np.ndarray]:
    """Convex pieces (CCW vertex arrays) of a simple polygon by Hertel–Mehlhorn merging."""
    if not polygon.is_valid or polygon.geom_type != "Polygon":
        raise GeometryError("convex decomposition needs a valid simple Polygon")
    if len(polygon.interiors) > 0:
        raise GeometryError(
            "a mapped obstacle with holes cannot be deformed into a disk; split it or fill its holes"
        )
    vertices = ccw_vertices(polygon)
    if _is_convex_ccw(vertices):
        return [vertices]
    pieces: dict[int, list[int]] = dict(enumerate(_triangles(polygon, vertices)))
    merged = True
    while merged:
        merged = False
        edge_owner: dict[tuple[int, int], int] = {}
        for pid, cyc in pieces.items():
            for k in range(len(cyc)):
                edge_owner[(cyc[k], cyc[(k + 1) % len(cyc)])] = pid
        # try the longest diagonals first: merging across them removes the thinnest cuts
        diagonals = [(a, b, pid) for (a, b), pid in edge_owner.items() if (b, a) in edge_owner and a < b]
        diagonals.sort(key=lambda t: -float(np.linalg.norm(vertices[t[0]] - vertices[t[1]])))
        for a, b, pid in diagonals:
            qid = edge_owner[(b, a)]
            cand = _merge(pieces[pid], pieces[qid], a, b)
            if _is_convex_ccw(vertices[cand]):
                pieces[pid] = cand
                del pieces[qid]
                merged = True
                break
    return [vertices[cyc] for cyc in pieces.values()]


def _shared_edge(p: np.ndarray, q: np.ndarray, tol: float) -> tuple[int, int] | None:
    """The first ``(k, j)`` (in ``k``, then ``j``) such that edge p[k]->p[k+1] is q's edge q[j]->q[j+1]
    reversed: ``‖p[k] − q[j+1]‖ < tol`` and ``‖p[k+1] − q[j]‖ < tol`` (all pairs at once)."""
    a = p[:, None, :] - _next(q)[None, :, :]  # p[k] - q[j+1]
    b = _next(p)[:, None, :] - q[None, :, :]  # p[k+1] - q[j]
    hit = (np.sqrt(np.add.reduce(a * a, axis=2)) < tol) & (np.sqrt(np.add.reduce(b * b, axis=2)) < tol)
    if not hit.any():
        return None
    k, j = np.unravel_index(int(np.argmax(hit)), hit.shape)
    return int(k), int(j)


def build_piece_tree(pieces: list[np.ndarray], root: int | None = None) -> PieceTree:
    """Tree of convex pieces through shared edges; root = ``root`` or the largest piece."""
    n = len(pieces)
    if n == 0:
        raise GeometryError("no convex pieces to build a tree from")
    areas = [_signed_area(p) for p in pieces]
    root_id = int(np.argmax(areas)) if root is None else root
    scale = max(float(np.abs(p).max()) for p in pieces) + 1.0
    tol = 1e-9 * scale
    adjacency: dict[int, list[tuple[int, int]]] = {i: [] for i in range(n)}
    for i in range(n):
        for j in range(i + 1, n):
            hit = _shared_edge(pieces[i], pieces[j], tol)
            if hit is not None:
                adjacency[i].append((j, hit[1]))  # j's edge index shared with i
                adjacency[j].append((i, hit[0]))
    parent = [-1] * n
    depth = [0] * n
    start_edge = [0] * n
    seen = {root_id}
    order = [root_id]
    queue = deque([root_id])
    while queue:
        i = queue.popleft()
        for j, edge_in_j in adjacency[i]:
            if j in seen:
                continue
            seen.add(j)
            parent[j] = i
            depth[j] = depth[i] + 1
            start_edge[j] = edge_in_j
            order.append(j)
            queue.append(j)
    if len(seen) != n:
        raise GeometryError("convex pieces are not connected through shared edges")
    out = []
    for i in range(n):
        v = pieces[i]
        if parent[i] >= 0:
            v = np.roll(v, -start_edge[i], axis=0)
        out.append(ConvexPiece(vertices=np.ascontiguousarray(v), parent=parent[i], depth=depth[i]))
    purge = tuple(sorted(range(n), key=lambda k: (-depth[k], order.index(k))))
    return PieceTree(pieces=tuple(out), root=root_id, purge_order=purge)
