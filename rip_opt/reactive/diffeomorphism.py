"""The change of coordinates h from the mapped free space to a model space of disks
(docs/concepts/reactive-control.md#diffeomorphism).

Mapped obstacles (known walls and sensed familiar polygons) are dilated by the robot radius,
overlapping ones are unioned and everything is clipped to the free workspace (the convex hull of
the workspace eroded by the radius; the pockets of a non-convex workspace become obstacles that touch
the boundary).  Each resulting polygon is split into convex pieces arranged in a tree
(:mod:`rip_opt.reactive.polygon_decomposition`).  Leaves are purged into their parents first; the
root is then mapped onto a disk (centre = mean of its vertices, radius = 0.8 × distance to its
boundary) or, when the polygon touches the workspace boundary, purged onto the boundary edge it
stands on.  Every purging map is

    h(x) = σ(x) (c + ν(x)(x − c)) + (1 − σ(x)) x,
    Dh   = (ν − 1)(x − c)∇σᵀ + σ (x − c)∇νᵀ + (1 + σ(ν − 1)) I,

with ``ν = ρ/‖x − c‖`` (disk) or ``ν = n·(v₀ − c) / n·(x − c)`` (purge onto the shared edge with
inward normal ``n``), ``σ`` the switch of :mod:`rip_opt.reactive.switches`, and the collar (the
support of σ) = the piece with its centre, dilated by ``varepsilon``, cut to the cone from ``c``
through the shared edge, to the free workspace and away from every piece still to be purged.  The
maps compose by the chain rule, second derivatives included (the unicycle law needs ∂(Dh)/∂x).

Building the map (one definition, shared by the full build and the update).

- *Clusters*: the connected components of the dilated mapped polygons (and workspace pockets) under
  ``intersects``.  A cluster's *parts* are the polygons of the union of its members (in key order, a
  member's key being its WKB) clipped to the free workspace, each normalised (GEOS ring order).  A
  part therefore depends on its own cluster only — not on where the union of the whole map would
  start its rings, which moves with every polygon added anywhere (and with the start of a ring, the
  order in which the R-function folds the half-planes, hence β and γ).
- *Order*: the parts are sorted by ``(bounds, normalised WKB)``; ``h`` composes them in that order
  and the collars are cut in that order.
- *Raw maps*: a part's piece tree, purging centres, inner polygons and collars clipped to the free
  workspace depend on the part, the free workspace and the parameters only.
- *Conflicts*: a raw collar ``C`` is then cut by the pieces still to be purged in its polygon (its
  parent excepted) and by every piece of the other parts, in order, each whose bounding box meets
  ``box(C)``.  A piece whose box is strictly separated from ``box(C)`` has an empty intersection with
  every collar cut from ``C``, so the cut loop skips it anyway (its clipped area is zero up to
  rounding, below ``1e-10 scale²``): the culling changes no collar (tested against the unculled loop)
  and turns the quadratic cost of the loop into one box test per pair.

Invariant of the update (:func:`update_diffeomorphism`, used by :class:`DiffeomorphismCache`).  Adding
or removing mapped polygons changes only the clusters they touch (those whose members' dilations
intersect an added one, those that lose a member); every other cluster keeps its parts, and their
relative order (the sort key is the part's own).  The conflict list of a kept part's map changes
only by the pieces that appeared (parts of the re-formed clusters) or disappeared (parts of the old
ones) whose boxes meet its raw collar box, so a map whose box meets none of them is kept and the
others are cut again from their raw collars.  The result is the map :func:`build_diffeomorphism`
builds for the new set, array for array: the same ``h``, ``Dh``, ``D²h`` bit for bit (tested on
random worlds and sequences against a full rebuild).  Cost: the re-formed clusters' decompositions
and maps plus box tests of the changed pieces against every collar, instead of the whole map.
"""

from __future__ import annotations

import logging
import math
from collections import OrderedDict
from collections.abc import Container, Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError
from rip_opt.params.controller import DiffeoParams
from rip_opt.reactive.convex import (
    clip_halfplane,
    inward_normals,
    polygon_area,
    separating_halfplane,
)
from rip_opt.reactive.polygon_decomposition import (
    ConvexPiece,
    PieceTree,
    build_piece_tree,
    ccw_vertices,
    convex_decomposition,
)
from rip_opt.reactive.switches import Jet, blend, r_conjunction_polygon, sigma_beta, sigma_gamma

logger = logging.getLogger(__name__)

_DISK = 0
_EDGE = 1
_IDENTITY = np.eye(2)
_IDENTITY.setflags(write=False)


@dataclass(frozen=True)
class PurgingMap:
    """One purging map: a piece (augmented by its centre for an edge purge) and its collar."""

    kind: int
    center: np.ndarray
    radius: float
    edge_normal: np.ndarray
    edge_offset: float
    inner: np.ndarray
    inner_normals: np.ndarray
    collar: np.ndarray
    collar_normals: np.ndarray
    collar_box: tuple[float, float, float, float]


@dataclass(frozen=True)
class PolygonDiffeo:
    """The purging maps of one mapped polygon, leaf-first; the disk it becomes (if interior)."""

    polygon: Polygon
    maps: tuple[PurgingMap, ...]
    box: tuple[float, float, float, float]
    touches_boundary: bool
    disk_center: np.ndarray | None
    disk_radius: float | None


@dataclass(frozen=True)
class DiffeoJet:
    """``h(x)``, ``Dh(x)`` and ``D²h(x)[i, j, k] = ∂²hᵢ/∂xⱼ∂xₖ``."""

    h: np.ndarray
    jacobian: np.ndarray
    hessian: np.ndarray


@dataclass(frozen=True)
class Diffeomorphism:
    """The composed map h; ``free_workspace`` is the convex model workspace (CCW vertices)."""

    polygons: tuple[PolygonDiffeo, ...]
    free_workspace: np.ndarray
    robot_radius: float
    params: DiffeoParams
    _record: _Record | None = field(default=None, repr=False, compare=False)

    @property
    def model_disks(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres ``(k, 2)`` and radii ``(k,)`` of the model-space disks."""
        disks = [(p.disk_center, p.disk_radius) for p in self.polygons if p.disk_center is not None]
        if not disks:
            return np.empty((0, 2)), np.empty(0)
        return np.array([d[0] for d in disks]), np.array([d[1] for d in disks], dtype=float)

    @property
    def mapped_geometry(self) -> tuple[Polygon, ...]:
        """The dilated, unioned mapped polygons the map was built for."""
        return tuple(p.polygon for p in self.polygons)

    def evaluate(self, point: object) -> DiffeoJet:
        """``h``, ``Dh`` and ``D²h`` at one point."""
        q = np.asarray(point, dtype=float).reshape(-1)
        if q.shape != (2,) or not (math.isfinite(q[0]) and math.isfinite(q[1])):
            raise GeometryError(f"the diffeomorphism needs one finite 2-D point, got {point!r}")
        x, y = float(q[0]), float(q[1])
        J = _IDENTITY.copy()  # np.eye(2)'s values without its argument handling
        H = np.zeros((2, 2, 2))
        prm = self.params
        for poly in self.polygons:
            b = poly.box
            if x < b[0] or x > b[2] or y < b[1] or y > b[3]:
                continue
            for m in poly.maps:
                res = _apply(m, x, y, prm)
                if res is None:
                    continue
                hx, hy, Jg, Hg = res
                H = np.einsum("iab,aj,bk->ijk", Hg, J, J) + np.einsum("ia,ajk->ijk", Jg, H)
                J = Jg.dot(J)
                x, y = hx, hy
        return DiffeoJet(np.array([x, y]), J, H)

    def map_points(self, points: object) -> np.ndarray:
        """``h`` at each row of ``points`` ``(n, 2)``."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        return np.array([self.evaluate(p).h for p in pts]).reshape(-1, 2)


def _apply(m: PurgingMap, x: float, y: float, prm: DiffeoParams) -> tuple[float, float, np.ndarray, np.ndarray] | None:
    b = m.collar_box
    if x <= b[0] or x >= b[2] or y <= b[1] or y >= b[3]:
        return None
    gam = r_conjunction_polygon(x, y, m.collar, m.collar_normals, prm.p)
    if gam.f <= 0.0:
        return None
    cx, cy = float(m.center[0]), float(m.center[1])
    sg = sigma_gamma(gam, x, y, cx, cy, prm.mu_2)
    if sg.f == 0.0:
        return None
    inside = r_conjunction_polygon(x, y, m.inner, m.inner_normals, prm.p)
    beta = Jet(-inside.f, -inside.fx, -inside.fy, -inside.fxx, -inside.fxy, -inside.fyy)
    sb = sigma_beta(beta, prm.epsilon, prm.mu_1)
    if sb.f == 0.0:
        return None
    s = blend(sb, sg)
    if s.f == 0.0 and s.fx == 0.0 and s.fy == 0.0:
        return None
    wx = x - cx
    wy = y - cy
    if m.kind == _DISK:
        d2 = wx * wx + wy * wy
        d = math.sqrt(d2)
        R = m.radius
        nu = R / d
        d3 = d2 * d
        d5 = d3 * d2
        nux = -R * wx / d3
        nuy = -R * wy / d3
        nuxx = 3.0 * R * wx * wx / d5 - R / d3
        nuxy = 3.0 * R * wx * wy / d5
        nuyy = 3.0 * R * wy * wy / d5 - R / d3
    else:
        nx, ny = float(m.edge_normal[0]), float(m.edge_normal[1])
        k = m.edge_offset
        qn = nx * wx + ny * wy
        if qn <= 0.0:
            return None
        nu = k / qn
        c1 = -k / (qn * qn)
        c2 = 2.0 * k / (qn * qn * qn)
        nux = c1 * nx
        nuy = c1 * ny
        nuxx = c2 * nx * nx
        nuxy = c2 * nx * ny
        nuyy = c2 * ny * ny
    n1 = nu - 1.0
    S = s.f * n1
    Sx = n1 * s.fx + s.f * nux
    Sy = n1 * s.fy + s.f * nuy
    Sxx = n1 * s.fxx + 2.0 * nux * s.fx + s.f * nuxx
    Sxy = n1 * s.fxy + nux * s.fy + nuy * s.fx + s.f * nuxy
    Syy = n1 * s.fyy + 2.0 * nuy * s.fy + s.f * nuyy
    J = np.array([[1.0 + S + wx * Sx, wx * Sy], [wy * Sx, 1.0 + S + wy * Sy]])
    # H[i, j, k] = δij S_k + δik S_j + w_i S_jk
    H = np.array(
        [
            [[2.0 * Sx + wx * Sxx, Sy + wx * Sxy], [Sy + wx * Sxy, wx * Syy]],
            [[wy * Sxx, Sx + wy * Sxy], [Sx + wy * Sxy, 2.0 * Sy + wy * Syy]],
        ]
    )
    return x + S * wx, y + S * wy, J, H


# ---------------------------------------------------------------------------------------- building


def _as_polygon(g: object, what: str) -> BaseGeometry:
    if isinstance(g, BaseGeometry):
        geom = g
    elif hasattr(g, "geometry"):
        geom = g.geometry
    else:
        try:
            geom = Polygon(np.asarray(g, dtype=float))
        except Exception as exc:
            raise GeometryError(f"{what}: expected a shapely Polygon or an (n, 2) vertex array") from exc
    if geom.is_empty or not geom.is_valid:
        raise GeometryError(f"{what}: polygon is empty or invalid (self-intersecting?); fix its vertices")
    return geom


def _box(v: np.ndarray) -> tuple[float, float, float, float]:
    return (float(v[:, 0].min()), float(v[:, 1].min()), float(v[:, 0].max()), float(v[:, 1].max()))


def _ray_limit(origin: np.ndarray, u: np.ndarray, points: np.ndarray, normals: np.ndarray) -> float:
    """Largest t with ``n·(origin + t u − a) ≥ 0`` for every half-plane ``(a, n)``."""
    s = np.einsum("ij,ij->i", origin - points, normals)
    rate = normals @ u
    neg = rate < -1e-14
    if not neg.any():
        return math.inf
    return float(np.min(np.maximum(s[neg], 0.0) / -rate[neg]))


def _adjacent_halfplanes(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Half-planes of the piece's edges next to the shared edge v0→v1 (skipping collinear ones)."""
    n = inward_normals(v)
    m = len(v)
    n0 = n[0]
    pts, nrm = [], []
    for k in range(m - 1, 0, -1):  # edges ending at v0, going backwards
        if abs(n[k, 0] * n0[1] - n[k, 1] * n0[0]) > 1e-9:
            pts.append(v[k])
            nrm.append(n[k])
            break
    for k in range(1, m):  # edges starting at v1
        if abs(n[k, 0] * n0[1] - n[k, 1] * n0[0]) > 1e-9:
            pts.append(v[k])
            nrm.append(n[k])
            break
    return np.array(pts).reshape(-1, 2), np.array(nrm).reshape(-1, 2)


def _buffer_vertices(v: np.ndarray, distance: float) -> np.ndarray:
    poly = Polygon(v).buffer(distance, quad_segs=2, join_style="round")
    return ccw_vertices(poly)


def _clip_to_workspace(collar: np.ndarray, free_ws: np.ndarray, free_normals: np.ndarray) -> np.ndarray:
    for k in range(len(free_ws)):
        collar = clip_halfplane(collar, free_ws[k], free_normals[k])
    return collar


def _finish_collar(
    collar: np.ndarray,
    inner: np.ndarray,
    conflicts: Sequence[tuple[np.ndarray, np.ndarray]],
    scale: float,
    what: str,
) -> np.ndarray:
    """Cut the collar (already clipped to the free workspace) away from each conflicting convex piece
    ``(vertices, inward normals)``, in order: a piece that overlaps the collar (area above
    ``1e-10 scale²``) is excluded by the separating half-plane that keeps the most collar."""
    tol = 1e-9 * scale
    for other, on in conflicts:
        clipped = collar
        for k in range(len(other)):
            clipped = clip_halfplane(clipped, other[k], on[k])
            if len(clipped) == 0:
                break
        if polygon_area(clipped) <= 1e-10 * scale * scale:
            continue
        cuts = separating_halfplane(inner, other, tol)
        if not cuts:
            raise GeometryError(
                f"{what}: a convex piece overlaps another mapped obstacle; the mapped polygons must be "
                "disjoint after dilation by the robot radius"
            )
        best = max((clip_halfplane(collar, a, n) for a, n in cuts), key=polygon_area)
        collar = best
    if polygon_area(collar) <= 0:
        raise GeometryError(f"{what}: empty collar; separate the mapped obstacles further")
    return collar


def _make_map(
    kind: int,
    center: np.ndarray,
    radius: float,
    edge_normal: np.ndarray,
    edge_offset: float,
    inner: np.ndarray,
    collar: np.ndarray,
) -> PurgingMap:
    return PurgingMap(
        kind=kind,
        center=np.asarray(center, dtype=float),
        radius=float(radius),
        edge_normal=np.asarray(edge_normal, dtype=float),
        edge_offset=float(edge_offset),
        inner=np.ascontiguousarray(inner),
        inner_normals=inward_normals(inner),
        collar=np.ascontiguousarray(collar),
        collar_normals=inward_normals(collar),
        collar_box=_box(collar),
    )


@dataclass(frozen=True)
class _RawMap:
    """A purging map before its collar is cut away from the other pieces (depends on its piece, its
    parent, the free workspace and the parameters only); ``box`` bounds the collar so far."""

    kind: int
    center: np.ndarray
    radius: float
    edge_normal: np.ndarray
    edge_offset: float
    inner: np.ndarray
    collar: np.ndarray
    box: tuple[float, float, float, float]


def _raw(kind: int, c: np.ndarray, radius: float, n_e: np.ndarray, k: float, inner: np.ndarray,
         collar: np.ndarray, free_ws: np.ndarray, free_normals: np.ndarray) -> _RawMap:
    collar = _clip_to_workspace(collar, free_ws, free_normals)
    box = _box(collar) if len(collar) else (math.inf, math.inf, -math.inf, -math.inf)
    return _RawMap(kind, c, float(radius), n_e, float(k), inner, collar, box)


def _edge_purge(
    v: np.ndarray,
    parent: np.ndarray | None,
    free_ws: np.ndarray,
    free_normals: np.ndarray,
    prm: DiffeoParams,
    scale: float,
    what: str,
) -> _RawMap:
    """Purge the piece ``v`` (shared edge v0→v1) into its parent, or onto the boundary if None."""
    v0, v1 = v[0], v[1]
    n_e = inward_normals(v)[0]
    mid = 0.5 * (v0 + v1)
    edge_len = float(np.linalg.norm(v1 - v0))
    adj_pts, adj_nrm = _adjacent_halfplanes(v)
    if parent is not None:
        far = v[int(np.argmax((v - v0) @ n_e))]
        u = mid - far
        u = u / np.linalg.norm(u)
        pts = np.vstack([parent, adj_pts])
        nrm = np.vstack([inward_normals(parent), adj_nrm])
        t_max = _ray_limit(mid, u, pts, nrm)
        t = 0.5 * t_max
    else:
        u = -n_e
        t_max = _ray_limit(mid, u, adj_pts, adj_nrm)
        t = min(0.5 * t_max, edge_len)
    if not (t > 1e-9 * scale) or not math.isfinite(t):
        raise GeometryError(f"{what}: no room for the purging centre; the convex piece is degenerate")
    c = mid + t * u
    inner = np.vstack([v0, c, v[1:]])
    k = float(n_e @ (v0 - c))
    cone = inward_normals(inner)
    collar = _buffer_vertices(inner, prm.varepsilon)
    collar = clip_halfplane(collar, c, cone[0])
    collar = clip_halfplane(collar, c, cone[1])
    return _raw(_EDGE, c, 0.0, n_e, k, inner, collar, free_ws, free_normals)


def _disk_map(v: np.ndarray, free_ws: np.ndarray, free_normals: np.ndarray, prm: DiffeoParams,
              what: str) -> _RawMap:
    c = v.mean(axis=0)
    dist = float(np.min(np.einsum("ij,ij->i", c - v, inward_normals(v))))
    if not dist > 0:
        raise GeometryError(f"{what}: the root piece is degenerate (its vertex mean is on its boundary)")
    collar = _buffer_vertices(v, prm.varepsilon)
    return _raw(_DISK, c, 0.8 * dist, np.zeros(2), 0.0, v, collar, free_ws, free_normals)


def _boundary_edges(v: np.ndarray, boundary: BaseGeometry, tol: float) -> list[tuple[int, float]]:
    out = []
    for k in range(len(v)):
        a, b = v[k], v[(k + 1) % len(v)]
        pts = shapely.points(np.array([a, b, 0.5 * (a + b)]))
        if np.all(shapely.distance(pts, boundary) < tol):
            out.append((k, float(np.linalg.norm(b - a))))
    return out


@dataclass(frozen=True)
class _Frame:
    """What every map of one build shares: the workspace, the body radius, the parameters and the
    free workspace they give."""

    workspace: BaseGeometry
    robot_radius: float
    params: DiffeoParams
    free_poly: Polygon
    free_ws: np.ndarray
    free_normals: np.ndarray
    scale: float


@dataclass(frozen=True)
class _Part:
    """One mapped polygon (a part of a cluster's union), its piece tree and its raw maps.

    ``sort_key`` = (bounds, normalised WKB) orders the parts of every map; ``boxes`` are the bounding
    boxes of the pieces (index order), ``normals`` their inward normals, ``raw`` the raw maps in purge
    order and ``raw_boxes`` their collar boxes, ``(k, 4)``."""

    polygon: Polygon
    sort_key: tuple[tuple[float, ...], bytes]
    tree: PieceTree
    touches: bool
    boxes: np.ndarray
    normals: tuple[np.ndarray, ...]
    raw: tuple[_RawMap, ...]
    raw_boxes: np.ndarray


@dataclass(frozen=True)
class _Cluster:
    """Mapped polygons whose dilations are connected (``members``: their keys) and the parts of their
    union clipped to the free workspace."""

    members: frozenset[bytes]
    parts: tuple[_Part, ...]


@dataclass(frozen=True)
class _Record:
    """How a map was built, so that the next map can reuse it (see the module docstring)."""

    frame: _Frame
    dilated: dict[bytes, BaseGeometry]
    clusters: tuple[_Cluster, ...]
    parts: tuple[_Part, ...]
    polygons: tuple[PolygonDiffeo, ...]


def _frame(workspace: object, robot_radius: float, params: DiffeoParams | None) -> _Frame:
    prm = params or DiffeoParams()
    if not (isinstance(robot_radius, (int, float)) and math.isfinite(robot_radius) and robot_radius >= 0):
        raise GeometryError(f"robot_radius must be a finite non-negative number, got {robot_radius!r}")
    ws = _as_polygon(getattr(workspace, "boundary_geometry", workspace), "workspace")
    hull = ws.convex_hull
    free_poly = hull.buffer(-robot_radius, join_style="mitre") if robot_radius > 0 else hull
    if free_poly.is_empty or free_poly.geom_type != "Polygon":
        raise GeometryError("the workspace is too small for the robot radius")
    free_ws = ccw_vertices(free_poly)
    scale = float(max(free_poly.bounds[2] - free_poly.bounds[0], free_poly.bounds[3] - free_poly.bounds[1]))
    return _Frame(ws, float(robot_radius), prm, free_poly, free_ws, inward_normals(free_ws), scale)


def _dilate(frame: _Frame, g: BaseGeometry) -> BaseGeometry:
    r = frame.robot_radius
    return g.buffer(r, join_style="mitre", mitre_limit=2.0) if r > 0 else g


def _pockets(frame: _Frame) -> dict[bytes, BaseGeometry]:
    """The pockets of a non-convex workspace (obstacles touching the boundary), dilated, by key."""
    ws = frame.workspace
    hull = ws.convex_hull
    out = {}
    for g in shapely.get_parts(hull.difference(ws)):
        if g.area > 1e-12 * frame.scale * frame.scale:
            out[b"pocket:" + shapely.to_wkb(g)] = _dilate(frame, g)
    return out


def _wkb_keys(obstacles: Sequence[object]) -> tuple[list[bytes], list[BaseGeometry]]:
    """The mapped obstacles' keys (their WKB) and geometries, in order; not validated when they are
    shapely geometries already (see :func:`_obstacle_keys`)."""
    items = list(obstacles)
    if all(isinstance(o, BaseGeometry) for o in items):
        geoms: list[BaseGeometry] = items
    else:
        geoms = [_as_polygon(o, f"mapped obstacle {k}") for k, o in enumerate(items)]
    keys = shapely.to_wkb(np.array(geoms, dtype=object)).tolist() if geoms else []
    return keys, geoms


def map_keys(polygons: Sequence[BaseGeometry]) -> list[bytes]:
    """The keys (WKB) the cache knows mapped polygons by, in order (:meth:`DiffeomorphismCache.base_keys`)."""
    return _wkb_keys(polygons)[0]


def _obstacle_keys(obstacles: Sequence[object], known: Container[bytes] = (),
                   keyed: tuple[list[bytes], list[BaseGeometry]] | None = None) -> dict[bytes, BaseGeometry]:
    """The mapped obstacles by key, each validated unless its key is ``known`` (validated when it was
    first seen: the same WKB is the same polygon); duplicates count once."""
    keys, geoms = keyed if keyed is not None else _wkb_keys(obstacles)
    fresh = [i for i, k in enumerate(keys) if k not in known]
    if fresh:
        arr = np.array([geoms[i] for i in fresh], dtype=object)
        if not (shapely.is_valid(arr) & ~shapely.is_empty(arr)).all():
            for i in fresh:
                _as_polygon(geoms[i], f"mapped obstacle {i}")  # raises, saying which
    return dict(zip(keys, geoms, strict=True))


def _components(keys: Sequence[bytes], dilated: dict[bytes, BaseGeometry]) -> list[list[bytes]]:
    """Connected components of the dilated polygons under ``intersects`` (each sorted by key)."""
    if not keys:
        return []
    geoms = [dilated[k] for k in keys]
    pairs = shapely.STRtree(geoms).query(geoms, predicate="intersects")
    root = list(range(len(keys)))

    def find(i: int) -> int:
        while root[i] != i:
            root[i] = root[root[i]]
            i = root[i]
        return i

    for a, b in zip(pairs[0].tolist(), pairs[1].tolist(), strict=True):
        ra, rb = find(a), find(b)
        if ra != rb:
            root[max(ra, rb)] = min(ra, rb)
    groups: dict[int, list[bytes]] = {}
    for i, k in enumerate(keys):
        groups.setdefault(find(i), []).append(k)
    return [sorted(g) for g in groups.values()]


def _cluster(frame: _Frame, members: list[bytes], dilated: dict[bytes, BaseGeometry]) -> _Cluster:
    """The parts of one cluster: the union of its dilated members (in key order) clipped to the free
    workspace, each normalised (GEOS ring order) so that it does not depend on other clusters."""
    scale = frame.scale
    union = shapely.unary_union([dilated[k] for k in members]).intersection(frame.free_poly)
    polys = [shapely.normalize(g) for g in shapely.get_parts(union)
             if g.geom_type == "Polygon" and g.area > 1e-10 * scale**2]
    return _Cluster(frozenset(members), tuple(_part(frame, g) for g in polys))


def _part(frame: _Frame, part: Polygon) -> _Part:
    tol = 1e-7 * frame.scale
    sort_key = (tuple(float(b) for b in part.bounds), shapely.to_wkb(part))
    if len(part.interiors) > 0:
        logger.warning("a mapped obstacle at %s encloses free space; its holes are filled", part.bounds)
        part = Polygon(part.exterior)
    pieces = convex_decomposition(part)
    touches = part.distance(frame.free_poly.exterior) < tol
    root = None
    if touches:
        best = (-1.0, -1, -1)
        touching = 0
        for pid, pv in enumerate(pieces):
            edges = _boundary_edges(pv, frame.free_poly.exterior, tol)
            if edges:
                touching += 1
            for k, length in edges:
                if length > best[0]:
                    best = (length, pid, k)
        if best[1] < 0:
            touches = False  # touches at a vertex only: treat it as interior
        else:
            root = best[1]
            pieces[root] = np.roll(pieces[root], -best[2], axis=0)
            if touching > 1:
                logger.warning(
                    "the mapped obstacle at %s touches the workspace boundary with %d convex pieces; only the "
                    "root is purged onto the boundary, the model space may have a dent there",
                    part.bounds,
                    touching,
                )
    tree = build_piece_tree(pieces, root=root)
    what = f"mapped obstacle at {tuple(round(b, 3) for b in part.bounds)}"
    raw = []
    for pid in tree.purge_order:
        piece: ConvexPiece = tree.pieces[pid]
        name = f"{what}, piece {pid}"
        if piece.parent >= 0:
            m = _edge_purge(piece.vertices, tree.pieces[piece.parent].vertices, frame.free_ws, frame.free_normals,
                            frame.params, frame.scale, name)
        elif touches:
            m = _edge_purge(piece.vertices, None, frame.free_ws, frame.free_normals, frame.params, frame.scale, name)
        else:
            m = _disk_map(piece.vertices, frame.free_ws, frame.free_normals, frame.params, name)
        raw.append(m)
    boxes = np.array([_box(p.vertices) for p in tree.pieces], dtype=float).reshape(-1, 4)
    return _Part(part, sort_key, tree, bool(touches), boxes, tuple(inward_normals(p.vertices) for p in tree.pieces),
                 tuple(raw), np.array([m.box for m in raw], dtype=float).reshape(-1, 4))


def _overlapping(boxes: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Which rows of ``boxes`` ``(n, 4)`` are not strictly separated from the box ``b``."""
    return ~((boxes[:, 0] > b[2]) | (boxes[:, 2] < b[0]) | (boxes[:, 1] > b[3]) | (boxes[:, 3] < b[1]))


class _Pieces:
    """Every convex piece of a map, in the order the collars are cut by them (parts in order, pieces
    by index), with their boxes: the conflicts of a collar are the pieces whose boxes meet its box."""

    def __init__(self, parts: Sequence[_Part]) -> None:
        self.parts = parts
        self._arrays: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _index(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._arrays is None:  # built on the first query: an update that recuts nothing needs none
            sizes = np.array([len(p.boxes) for p in self.parts], dtype=int)
            boxes = np.vstack([p.boxes for p in self.parts]) if self.parts else np.empty((0, 4))
            owner = np.repeat(np.arange(len(sizes)), sizes)
            index = np.arange(len(owner)) - np.repeat(np.cumsum(sizes) - sizes, sizes)
            self._arrays = (boxes, owner, index)
        return self._arrays

    def conflicts(self, i: int, box: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """The pieces of the other parts whose boxes meet ``box``, in order."""
        boxes, owner, index = self._index()
        hit = np.flatnonzero(_overlapping(boxes, box) & (owner != i))
        out = []
        for j in hit.tolist():
            part = self.parts[int(owner[j])]
            k = int(index[j])
            out.append((part.tree.pieces[k].vertices, part.normals[k]))
        return out


def _finish(frame: _Frame, part: _Part, i: int, pos: int, pieces: _Pieces) -> PurgingMap:
    """The purging map at ``pos`` in the purge order of part ``i``: its raw collar cut away from the
    pieces still to be purged in its own polygon (but its parent) and the pieces of the other parts,
    each only if its box meets the collar's box (the others cannot cut it)."""
    raw = part.raw[pos]
    box = part.raw_boxes[pos]
    order = part.tree.purge_order
    pid = order[pos]
    parent = part.tree.pieces[pid].parent
    later = [(part.tree.pieces[q].vertices, part.normals[q]) for q in order[pos + 1:]
             if q != parent and _overlapping(part.boxes[q:q + 1], box)[0]]
    what = f"mapped obstacle at {tuple(round(b, 3) for b in part.polygon.bounds)}, piece {pid}"
    collar = _finish_collar(raw.collar, raw.inner, later + pieces.conflicts(i, box), frame.scale, what)
    return _make_map(raw.kind, raw.center, raw.radius, raw.edge_normal, raw.edge_offset, raw.inner, collar)


def _polygon(part: _Part, maps: Sequence[PurgingMap]) -> PolygonDiffeo:
    boxes = np.array([m.collar_box for m in maps])
    box = (float(boxes[:, 0].min()), float(boxes[:, 1].min()), float(boxes[:, 2].max()), float(boxes[:, 3].max()))
    root = maps[-1]
    disk = root.kind == _DISK
    return PolygonDiffeo(part.polygon, tuple(maps), box, part.touches, root.center if disk else None,
                         root.radius if disk else None)


def _assemble(frame: _Frame, dilated: dict[bytes, BaseGeometry], clusters: list[_Cluster],
              previous: dict[int, tuple[PolygonDiffeo, _Part]], changed: np.ndarray) -> Diffeomorphism:
    """Order the parts, build the maps of new parts and rebuild the maps of kept parts whose collar box
    meets a ``changed`` box (a piece added or removed); keep the others."""
    parts = sorted((p for c in clusters for p in c.parts), key=lambda p: p.sort_key)
    pieces = _Pieces(parts)
    polys = []
    recut: dict[int, list[int]] = {}  # part index -> positions of its maps whose collar box meets a change
    if previous and len(changed) and parts:  # (no parts left: every polygon was removed)
        raw = np.vstack([p.raw_boxes for p in parts])  # every collar box against every changed box
        apart = ((raw[:, None, 0] > changed[None, :, 2]) | (raw[:, None, 2] < changed[None, :, 0])
                 | (raw[:, None, 1] > changed[None, :, 3]) | (raw[:, None, 3] < changed[None, :, 1]))
        rows = np.flatnonzero(~apart.all(axis=1))
        if len(rows):
            sizes = np.array([len(p.raw) for p in parts])
            owner = np.repeat(np.arange(len(parts)), sizes)
            first = np.cumsum(sizes) - sizes
            for row in rows.tolist():
                i = int(owner[row])
                recut.setdefault(i, []).append(row - int(first[i]))
    for i, part in enumerate(parts):
        old = previous.get(id(part))
        if old is None:
            maps = [_finish(frame, part, i, pos, pieces) for pos in range(len(part.raw))]
            polys.append(_polygon(part, maps))
            continue
        poly = old[0]
        redo = recut.get(i, [])
        if redo:
            maps = list(poly.maps)
            for pos in redo:
                maps[pos] = _finish(frame, part, i, pos, pieces)
            poly = _polygon(part, maps)
        polys.append(poly)
    record = _Record(frame, dilated, tuple(clusters), tuple(parts), tuple(polys))
    return Diffeomorphism(tuple(polys), frame.free_ws, frame.robot_radius, frame.params, record)


def build_diffeomorphism(
    workspace: object,
    obstacles: Sequence[object],
    robot_radius: float,
    params: DiffeoParams | None = None,
) -> Diffeomorphism:
    """Build h for the mapped ``obstacles`` (polygons, undilated) in ``workspace`` (a polygon).

    Parameters
    ----------
    workspace : Workspace or shapely Polygon
        The workspace (its ``boundary_geometry`` when it has one).
    obstacles : sequence of shapely Polygon or (n, 2) vertex arrays
        The mapped polygons, undilated (duplicates count once).
    robot_radius : float
        The radius every obstacle is dilated by (m), non-negative.
    params : DiffeoParams, optional
        The switches' parameters (defaults when omitted).

    Returns
    -------
    Diffeomorphism
        The composed map; it remembers how it was built, for :func:`update_diffeomorphism`.

    Raises
    ------
    GeometryError
        For invalid polygons, a workspace too small for the radius, or mapped polygons too close
        together for their collars.
    """
    frame = _frame(workspace, robot_radius, params)
    dilated = _pockets(frame)
    for key, g in _obstacle_keys(obstacles).items():
        dilated[key] = _dilate(frame, g)
    clusters = [_cluster(frame, members, dilated) for members in _components(list(dilated), dilated)]
    return _assemble(frame, dilated, clusters, {}, np.empty((0, 4)))


def update_diffeomorphism(previous: Diffeomorphism, obstacles: Sequence[object]) -> Diffeomorphism:
    """h for the mapped ``obstacles`` in the workspace, radius and parameters of ``previous``,
    reusing what the change leaves as it was: equal to :func:`build_diffeomorphism` on the same input.

    Parameters
    ----------
    previous : Diffeomorphism
        A map built by :func:`build_diffeomorphism` or by this function.
    obstacles : sequence of shapely Polygon or (n, 2) vertex arrays
        The new set of mapped polygons, undilated (typically ``previous``'s plus the ones just
        recognised; removed ones are handled too).

    Returns
    -------
    Diffeomorphism
        The map for ``obstacles``; only the clusters the added or removed polygons belong to are
        rebuilt, and only the maps of the other polygons whose collars could meet a piece that
        appeared or disappeared are cut again.

    Raises
    ------
    GeometryError
        As :func:`build_diffeomorphism` for the same input.
    """
    rec = previous._record
    if rec is None:
        raise GeometryError("previous was not built by build_diffeomorphism; build the map instead")
    return _update(previous, rec, _wkb_keys(obstacles), obstacles)


def _update(previous: Diffeomorphism, rec: _Record, keyed: tuple[list[bytes], list[BaseGeometry]],
            obstacles: Sequence[object]) -> Diffeomorphism:
    frame = rec.frame
    new = _obstacle_keys(obstacles, rec.dilated, keyed)
    pockets = [k for k in rec.dilated if k.startswith(b"pocket:")]
    wanted = set(new) | set(pockets)
    removed = set(rec.dilated) - wanted
    added = [k for k in new if k not in rec.dilated]
    if not removed and not added:
        return previous
    dilated = {k: g for k, g in rec.dilated.items() if k not in removed}
    for k in added:
        dilated[k] = _dilate(frame, new[k])
    touched = {i for i, c in enumerate(rec.clusters) if c.members & removed}
    if added:
        keys = [k for c in rec.clusters for k in c.members]
        owner = [i for i, c in enumerate(rec.clusters) for _ in c.members]
        if keys:
            hits = shapely.STRtree([rec.dilated[k] for k in keys]).query([dilated[k] for k in added],
                                                                           predicate="intersects")
            touched |= {owner[j] for j in hits[1].tolist()}
    regroup = sorted({k for i in touched for k in rec.clusters[i].members if k not in removed} | set(added))
    kept = [c for i, c in enumerate(rec.clusters) if i not in touched]
    clusters = kept + [_cluster(frame, members, dilated) for members in _components(regroup, dilated)]
    gone = [p.boxes for i in touched for p in rec.clusters[i].parts]
    fresh = [p.boxes for c in clusters[len(kept):] for p in c.parts]
    changed = np.vstack([*gone, *fresh]) if gone or fresh else np.empty((0, 4))
    previous_polys = {id(p): (poly, p) for p, poly in zip(rec.parts, rec.polygons, strict=True)}
    try:
        return _assemble(frame, dilated, clusters, previous_polys, changed)
    except GeometryError:
        # the full build reports the problem in its own terms (the same input fails there too)
        return build_diffeomorphism(frame.workspace, obstacles, frame.robot_radius, frame.params)


def _work_units(base: Diffeomorphism | None, keys: Sequence[bytes]) -> int:
    """Mapped polygons (re)built for the map of ``keys``: added and removed ones when ``base`` is updated,
    all of them (at least 1, the frame) when it is built (:meth:`DiffeomorphismCache.work`)."""
    wanted = set(keys)
    if base is None or base._record is None:
        return max(1, len(wanted))
    have = {k for k in base._record.dilated if not k.startswith(b"pocket:")}
    return len(wanted - have) + len(have - wanted)


class DiffeomorphismCache:
    """Builds h when the map (workspace, mapped polygons, radius, parameters) changes, from the last
    map of the same workspace, radius and parameters when there is one (:func:`update_diffeomorphism`).

    Keeps the ``capacity`` most recently used maps (a robot alternates between its own radius and the
    radius of the disk that holds it and an object).  ``builds`` counts full builds, ``updates``
    incremental ones, ``work_done`` the map work of both in the unit of :meth:`work`.
    """

    def __init__(self, capacity: int = 4) -> None:
        if capacity < 1:
            raise GeometryError("cache capacity must be at least 1")
        self._capacity = capacity
        self._store: OrderedDict[tuple, Diffeomorphism] = OrderedDict()
        self._key_of: dict[int, tuple] = {}  # id of a stored map -> its key (for touch)
        self.builds = 0
        self.updates = 0
        self.work_done = 0

    def _base(self, key: tuple) -> Diffeomorphism | None:
        """The most recently used map of the same workspace, radius and parameters that can be updated."""
        base = next((d for k, d in reversed(self._store.items()) if k[0] == key[0] and k[2:] == key[2:]), None)
        return base if base is not None and base._record is not None else None

    def work(self, workspace: object, obstacles: Sequence[object], robot_radius: float,
             params: DiffeoParams) -> int:
        """The map work :meth:`get` would do for this map, in mapped polygons (re)built: 0 when the map is
        stored, the polygons added and removed when it is updated from a stored map, every polygon (at
        least 1, the frame) when it is built.  A count, not a time: the same for the same maps on any
        machine (a control period's map budget is set in this unit,
        docs/concepts/agent-and-worlds.md#latency-and-pauses)."""
        key, keyed = self._key(workspace, obstacles, robot_radius, params)
        if key in self._store:
            return 0
        return _work_units(self._base(key), keyed[0])

    @staticmethod
    def _key(workspace: object, obstacles: Sequence[object], radius: float,
             params: DiffeoParams) -> tuple[tuple, tuple[list[bytes], list[BaseGeometry]]]:
        ws = _as_polygon(getattr(workspace, "boundary_geometry", workspace), "workspace")
        keyed = _wkb_keys(obstacles)
        return (shapely.to_wkb(ws), tuple(sorted(set(keyed[0]))), float(radius), params), keyed

    def get(
        self, workspace: object, obstacles: Sequence[object], robot_radius: float, params: DiffeoParams
    ) -> Diffeomorphism:
        """h for the map, from the store, updated from the last map of the same frame, or built."""
        key, keyed = self._key(workspace, obstacles, robot_radius, params)
        hit = self._store.get(key)
        if hit is not None:
            self._store.move_to_end(key)
            return hit
        base = self._base(key)
        self.work_done += _work_units(base, keyed[0])
        if base is not None and base._record is not None:
            diffeo = _update(base, base._record, keyed, obstacles)
            self.updates += 1
        else:
            diffeo = build_diffeomorphism(workspace, obstacles, robot_radius, params)
            self.builds += 1
        self._store[key] = diffeo
        self._key_of[id(diffeo)] = key
        if len(self._store) > self._capacity:
            _, evicted = self._store.popitem(last=False)
            self._key_of.pop(id(evicted), None)
        return diffeo

    def touch(self, diffeo: Diffeomorphism) -> bool:
        """Mark the stored map ``diffeo`` as the most recently used (its user kept it and used it again
        without :meth:`get`): the next update of its frame, radius and parameters starts from it.  False
        when ``diffeo`` is no longer stored."""
        if not self.stores(diffeo):
            return False
        self._store.move_to_end(self._key_of[id(diffeo)])
        return True

    def stores(self, diffeo: Diffeomorphism) -> bool:
        """Whether ``diffeo`` is one of the stored maps."""
        key = self._key_of.get(id(diffeo))
        return key is not None and self._store.get(key) is diffeo

    def base_keys(self, workspace: object, robot_radius: float, params: DiffeoParams) -> frozenset[bytes] | None:
        """The mapped polygons (WKB) of the map the next :meth:`get` of this frame, radius and parameters
        updates from, or None when it would build from nothing."""
        key, _ = self._key(workspace, (), robot_radius, params)
        base = self._base(key)
        if base is None or base._record is None:
            return None
        return frozenset(k for k in base._record.dilated if not k.startswith(b"pocket:"))
