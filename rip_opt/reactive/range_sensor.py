"""A simulated planar range sensor (N rays, limited range) against polygons and disks.

Ray ``k`` leaves the robot at world angle ``ψ + θ_k`` with ``θ_k = 2πk/N``; its range is the distance
to the first crossing with any obstacle edge or circle, or ``max_range`` when nothing is hit.

* Polygon edges: all rays and all edges in one vectorised pass (ray ``x + t u``, segment
  ``a + s (b − a)``, ``0 ≤ s ≤ 1``, ``t ≥ 0``).  Static polygons are stacked into an
  :class:`~rip_opt.reactive.distance.EdgeSet` once (:class:`RangeSensor`), not at every scan, with each
  edge's bounding box: edges whose box lies beyond ``max_range`` are not intersected.
* Back faces: outside a polygon, a ray's first crossing of its boundary enters it, through an edge
  whose line has the sensor on its outer side.  With the ring's orientation ``σ`` (+1 counter-clockwise,
  −1 clockwise: the inside lies to the left of ``σ (b − a)``), an edge with ``σ (b − a) × (x − a) > 0``
  (the sensor strictly on its inner side) is met only after the ray has entered, so it is left out; the
  least distance is the same, ties between an edge and the one before it at a shared vertex aside.  The
  test is used only for rings whose bounding box does not contain the sensor (a sensor inside a polygon
  leaves through an inner side: there every edge is kept).  :class:`RangeSensor` chooses these candidate
  edges with a margin of :data:`CANDIDATE_SLACK` (a superset that holds for every position that near)
  and keeps them until the sensor has moved farther: the same ranges, without the choice at every scan.
* Disks (movable objects) analytically: with ``w = x − c``, ``|x + t u − c| = r`` reads
  ``t² + 2 (u·w) t + |w|² − r² = 0``; the ray hits at the smaller root ``t = −u·w − √Δ`` when it is
  ``≥ 0``, at the larger one when the sensor is inside the disk, and misses when ``Δ < 0``.

The index of the hit geometry counts the polygons first, then the disks, in the order given.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError
from rip_opt.reactive.distance import EdgeSet
from rip_opt.reactive.kernels import KERNELS
from rip_opt.world.geometry import box_gaps_squared

_NO_DISK_TERMS = np.empty(0)
_NO_DISK_TERMS.setflags(write=False)

CANDIDATE_SLACK = 0.1
"""How far (m) the sensor may move before :class:`RangeSensor` chooses its candidate edges again (they are
chosen to hold anywhere that near: a few more edges per scan, chosen every few periods instead of each)."""


@dataclass(frozen=True)
class RangeScan:
    """``angles`` (world frame, rad), ``ranges`` (m), end ``points`` ``(N, 2)``, ``hit`` (bool) and
    ``hit_index`` (index of the geometry each ray hit, −1 for none); ``hits`` (optional): the distinct indices
    of ``hit_index`` that are not −1, increasing, when the scan computed them."""

    angles: np.ndarray
    ranges: np.ndarray
    points: np.ndarray
    hit: np.ndarray
    hit_index: np.ndarray
    max_range: float
    hits: tuple[int, ...] | None = None

    @property
    def hit_geometries(self) -> tuple[int, ...]:
        """Indices of the geometries at least one ray hit (increasing): ``hits`` when the scan has them."""
        if self.hits is not None:
            return self.hits
        hits = set(self.hit_index.tolist())  # a few hundred beams at most: a set beats bincount's calls
        hits.discard(-1)
        return tuple(sorted(hits))


def _check_scan_args(pose: object, n_rays: int, max_range: float) -> np.ndarray:
    q = np.asarray(pose, dtype=float).reshape(-1)
    if q.shape != (3,) or not (math.isfinite(q[0]) and math.isfinite(q[1]) and math.isfinite(q[2])):
        raise GeometryError(f"pose must be a finite (x, y, psi), got {pose!r}")
    if not (isinstance(n_rays, (int, np.integer)) and n_rays >= 1):
        raise GeometryError(f"n_rays must be a positive integer, got {n_rays!r}")
    if not (math.isfinite(max_range) and max_range > 0):
        raise GeometryError(f"max_range must be positive, got {max_range!r}")
    return q


@dataclass(frozen=True)
class _EdgeColumns:
    """Per-edge data that do not depend on the sensor's pose, as contiguous columns: the start ``a``,
    the negated edge vector ``−(b − a)`` (the terms of the ray–segment equations below), the bounding
    box, the index of the polygon each edge belongs to, its ring's orientation ``σ`` (+1 counter-clockwise
    by the shoelace area, −1 otherwise), its length and each ring's bounding box ``(k, 4)``."""

    a_x: np.ndarray
    a_y: np.ndarray
    minus_ex: np.ndarray
    minus_ey: np.ndarray
    boxes: np.ndarray
    owner: np.ndarray
    orientation: np.ndarray
    length: np.ndarray
    ring_boxes: np.ndarray

    @classmethod
    def of(cls, edges: EdgeSet) -> _EdgeColumns:
        a, b = edges.a, edges.b
        e = b - a
        owner = np.searchsorted(edges.starts, np.arange(len(a)), side="right") - 1
        boxes = np.column_stack([np.minimum(a, b), np.maximum(a, b)])
        if len(a):
            twice_area = np.add.reduceat(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1], edges.starts)
            ring_boxes = np.column_stack([np.minimum.reduceat(boxes[:, 0], edges.starts),
                                          np.minimum.reduceat(boxes[:, 1], edges.starts),
                                          np.maximum.reduceat(boxes[:, 2], edges.starts),
                                          np.maximum.reduceat(boxes[:, 3], edges.starts)])
        else:
            twice_area, ring_boxes = np.empty(0), np.empty((0, 4))
        orientation = np.where(twice_area > 0, 1.0, -1.0)[owner]
        return cls(np.ascontiguousarray(a[:, 0]), np.ascontiguousarray(a[:, 1]), np.ascontiguousarray(-e[:, 0]),
                   np.ascontiguousarray(-e[:, 1]), boxes, owner, orientation, np.hypot(e[:, 0], e[:, 1]), ring_boxes)

    def candidates(self, ox: float, oy: float, max_range: float, slack: float = 0.0) -> _Candidates:
        """The edges a first crossing within ``max_range`` can be on, from every sensor position within
        ``slack`` of ``(ox, oy)`` (module docstring): the edge's box within ``max_range + slack``, and the
        sensor at most ``slack`` on the edge's inner side or within ``slack`` of its ring's box.  Each test
        is 1-Lipschitz in the position (a box distance, a signed distance to the edge's line), so what it
        keeps from ``(ox, oy)`` holds every edge the exact tests keep from any position that near."""
        boxes = self.boxes
        reach = max_range * (1.0 + 1e-9) + slack
        index = np.flatnonzero(box_gaps_squared(boxes[:, 0], boxes[:, 1], boxes[:, 2], boxes[:, 3], ox, oy, ox, oy)
                               <= reach * reach)
        if index.shape[0]:
            w_x = self.a_x[index] - ox
            w_y = self.a_y[index] - oy
            # (b − a) × (x − a) = (−e_x) w_y − (−e_y) w_x with w = a − x; over ‖b − a‖, the signed distance
            inner = (self.orientation[index] * (self.minus_ex[index] * w_y - self.minus_ey[index] * w_x)
                     > slack * self.length[index])
            rb = self.ring_boxes
            around = ((rb[:, 0] - slack <= ox) & (ox <= rb[:, 2] + slack)
                      & (rb[:, 1] - slack <= oy) & (oy <= rb[:, 3] + slack))
            index = index[~inner | around[self.owner[index]]]
        return _Candidates(ox, oy, max_range, slack, index, self.minus_ex[index], self.minus_ey[index],
                           self.a_x[index], self.a_y[index], np.ascontiguousarray(self.owner[index], dtype=np.int64))


@dataclass(frozen=True, eq=False)
class _Candidates:
    """The edges :meth:`_EdgeColumns.candidates` kept around ``(ox, oy)`` and their columns."""

    ox: float
    oy: float
    max_range: float
    slack: float
    index: np.ndarray
    minus_ex: np.ndarray
    minus_ey: np.ndarray
    a_x: np.ndarray
    a_y: np.ndarray
    owner: np.ndarray

    def serves(self, ox: float, oy: float, max_range: float) -> bool:
        """Whether these candidates hold for a sensor at ``(ox, oy)`` with ``max_range``."""
        return max_range == self.max_range and math.hypot(ox - self.ox, oy - self.oy) <= self.slack


def _edge_hits(columns: _EdgeColumns, candidates: _Candidates, origin: np.ndarray, u: np.ndarray,
               max_range: float) -> tuple[np.ndarray, np.ndarray]:
    """Per ray the least hit distance over the edges of ``columns`` (``inf`` for none) and the polygon it
    belongs to.

    With ``w = a − x`` and ``e = b − a``, the ray ``x + t u`` meets the segment ``a + s e`` where
    ``den = u_x (−e_y) − u_y (−e_x)``, ``t = (w_x (−e_y) − w_y (−e_x)) / den`` and
    ``s = (u_x w_y − u_y w_x) / den``; a hit needs ``|den| > 1e-15``, ``0 ≤ s ≤ 1`` and ``0 ≤ t ≤ max_range``.

    Only the edges of ``candidates`` (:meth:`_EdgeColumns.candidates`, chosen for a position within their
    slack of ``origin``) are intersected: those farther than ``max_range`` cannot be hit in range, back faces
    are met only after a front one (module docstring); the remaining edges keep their order, so ties resolve
    as over all edges.  No edges at all leave no candidate.
    """
    n_rays = u.shape[0]
    index = candidates.index
    if index.shape[0] == 0:
        return np.full(n_rays, np.inf), np.full(n_rays, -1, dtype=int)
    ox, oy = float(origin[0]), float(origin[1])
    me_x = candidates.minus_ex
    me_y = candidates.minus_ey
    w_x = candidates.a_x - ox
    w_y = candidates.a_y - oy
    u_x, u_y = u[:, 0:1], u[:, 1:2]  # (n, 1) columns against (m,) rows
    den = u_x * me_y - u_y * me_x  # (n, m)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w_x * me_y - w_y * me_x) / den
        s = (u_x * w_y - u_y * w_x) / den
    valid = (np.abs(den) > 1e-15) & (t >= 0) & (s >= 0) & (s <= 1) & (t <= max_range)
    t = np.where(valid, t, np.inf)
    best = t.argmin(axis=1)
    tb = t[np.arange(n_rays), best]
    return tb, columns.owner[index[best]]


def _disk_terms(centers: np.ndarray, radii: np.ndarray, origin: np.ndarray, u: np.ndarray,
                max_range: float) -> tuple[np.ndarray, np.ndarray] | None:
    """``(u·w, c)`` of the disk equation with ``w = x − c_q``: the products ``(n, k)`` and ``c = |w|² − r²``
    ``(k,)``, or ``None`` when every centre is farther than ``max_range + r`` (no disk can be hit in range,
    ``t ≥ |w| − r``: the ``(n, k)`` arithmetic is skipped; else it runs over all disks, the matrix product's
    rounding depends on its shape)."""
    if radii.shape[0] == 0:
        return None
    if KERNELS is not None:  # the elementwise part by the compiled loop (rip_opt.reactive.kernels): the same floats
        w, c = np.empty((radii.shape[0], 2)), np.empty(radii.shape[0])
        within = KERNELS.disk_terms(float(origin[0]), float(origin[1]), np.ascontiguousarray(centers),
                                    np.ascontiguousarray(radii), float(max_range), w, c)
        return (u.dot(w.T), c) if within else None
    w = origin - centers  # (k, 2)
    w2 = w[:, 0] * w[:, 0] + w[:, 1] * w[:, 1]
    reach = max_range + radii
    if not (w2 <= reach * reach * (1.0 + 1e-9)).any():
        return None
    return u.dot(w.T), w2 - radii * radii


def _disk_hits(centers: np.ndarray, radii: np.ndarray, origin: np.ndarray, u: np.ndarray,
               max_range: float) -> tuple[np.ndarray, np.ndarray]:
    """Per ray the least hit distance over the disks (``inf`` for none) and the disk's index."""
    n_rays = u.shape[0]
    terms = _disk_terms(centers, radii, origin, u, max_range)
    if terms is None:
        return np.full(n_rays, np.inf), np.full(n_rays, -1, dtype=int)
    uw, c = terms  # c < 0 when the sensor is inside
    disc = uw * uw - c[None, :]
    root = np.sqrt(np.maximum(disc, 0.0))
    inside = c < 0.0
    t = np.where(inside[None, :], -uw + root, -uw - root) if inside.any() else -uw - root
    valid = (disc >= 0.0) & (t >= 0.0) & (t <= max_range)
    t = np.where(valid, t, np.inf)
    best = t.argmin(axis=1)
    return t[np.arange(n_rays), best], best


class RangeSensor:
    """A range sensor against fixed polygons (edges stacked once) and disks given at each scan."""

    def __init__(self, polygons: Sequence[BaseGeometry] | EdgeSet) -> None:
        if isinstance(polygons, EdgeSet):
            self.geometries: tuple[BaseGeometry, ...] = ()
            self.edges = polygons
        else:
            for k, g in enumerate(polygons):
                if not (isinstance(g, BaseGeometry) and g.geom_type in ("Polygon", "MultiPolygon") and not g.is_empty):
                    raise GeometryError(f"range sensor geometry {k}: expected a non-empty polygonal shapely "
                                        f"geometry, got {g!r}")
            self.geometries = tuple(polygons)
            self.edges = EdgeSet.from_geometries(list(polygons))
        self._columns = _EdgeColumns.of(self.edges)
        self._candidates: _Candidates | None = None  # kept while the sensor stays within their slack
        self._ray_angles: dict[int, np.ndarray] = {}  # per ray count: 2πk/N, k = 0..N−1

    @property
    def n_polygons(self) -> int:
        return self.edges.count

    def scan(self, pose: object, n_rays: int, max_range: float, disk_centers: object = None,
             disk_radii: object = None) -> RangeScan:
        """Readings from ``pose = (x, y, ψ)``; disk ``j`` has index ``n_polygons + j`` in ``hit_index``."""
        q = _check_scan_args(pose, n_rays, max_range)
        centers = np.empty((0, 2)) if disk_centers is None else np.asarray(disk_centers, dtype=float).reshape(-1, 2)
        radii = np.empty(0) if disk_radii is None else np.asarray(disk_radii, dtype=float).reshape(-1)
        if centers.shape[0] != radii.shape[0]:
            raise GeometryError(f"{centers.shape[0]} disk centres but {radii.shape[0]} radii")
        offsets = self._ray_angles.get(int(n_rays))
        if offsets is None:
            offsets = self._ray_angles[int(n_rays)] = 2.0 * np.pi * np.arange(n_rays) / n_rays
        angles = q[2] + offsets
        u = np.empty((angles.shape[0], 2))
        np.cos(angles, out=u[:, 0])
        np.sin(angles, out=u[:, 1])
        origin = q[:2]
        ox, oy = float(origin[0]), float(origin[1])
        candidates = self._candidates
        if candidates is None or not candidates.serves(ox, oy, max_range):
            candidates = self._candidates = self._columns.candidates(ox, oy, max_range, CANDIDATE_SLACK)
        if KERNELS is not None:
            return self._compiled_scan(KERNELS, angles, u, origin, candidates, centers, radii, float(max_range))
        t_edge, owner = _edge_hits(self._columns, candidates, origin, u, max_range)
        if radii.shape[0]:
            t_disk, disk = _disk_hits(centers, radii, origin, u, max_range)
            use_disk = t_disk < t_edge  # on a tie the polygon (listed first) wins
            tb = np.where(use_disk, t_disk, t_edge)
            hit_index = np.where(use_disk, self.edges.count + disk, owner)
        else:
            tb, hit_index = t_edge, owner
        got = np.isfinite(tb)
        ranges = np.where(got, tb, float(max_range))
        hit_index = np.where(got, hit_index, -1)
        points = origin + ranges[:, None] * u
        return RangeScan(angles, ranges, points, got, hit_index, float(max_range))

    def _compiled_scan(self, kernels: ModuleType, angles: np.ndarray, u: np.ndarray, origin: np.ndarray,
                       candidates: _Candidates, centers: np.ndarray, radii: np.ndarray,
                       max_range: float) -> RangeScan:
        """:meth:`scan`'s readings by the compiled loop (:mod:`rip_opt.reactive.kernels`): the same floats
        as :func:`_edge_hits` and :func:`_disk_hits` and their combination, in one pass over the rays."""
        n_rays = u.shape[0]
        terms = _disk_terms(centers, radii, origin, u, max_range)
        uw, c = terms if terms is not None else (_NO_DISK_TERMS, _NO_DISK_TERMS)
        ranges = np.empty(n_rays)
        hit_index = np.empty(n_rays, dtype=np.int64)
        points = np.empty((n_rays, 2))
        hits = kernels.ray_hits(u, candidates.a_x, candidates.a_y, candidates.minus_ex, candidates.minus_ey,
                                candidates.owner, np.ascontiguousarray(uw), c, max_range, self.edges.count,
                                float(origin[0]), float(origin[1]), ranges, hit_index, points)
        return RangeScan(angles, ranges, points, hit_index >= 0, hit_index, max_range, hits)


def simulate_range_scan(
    pose: object, geometries: Sequence[BaseGeometry] | EdgeSet, n_rays: int, max_range: float,
    disk_centers: object = None, disk_radii: object = None,
) -> RangeScan:
    """Range readings from ``pose = (x, y, ψ)`` against ``geometries`` (polygons or an EdgeSet) and
    optional exact disks (``disk_centers`` ``(k, 2)``, ``disk_radii`` ``(k,)``)."""
    _check_scan_args(pose, n_rays, max_range)
    return RangeSensor(geometries).scan(pose, n_rays, max_range, disk_centers, disk_radii)
