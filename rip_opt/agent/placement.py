"""Where Fix mode puts an object out of the way: ``x**`` free and off the path.

See docs/concepts/reactive-control.md#fix-mode.

Candidates are a seeded sample of the workspace; a candidate ``c`` for a carried disk of radius
``R = r + ρ`` is admissible when ``B(c, R)`` is in free space (known + sensed obstacles), keeps
``clearance`` from every other object's estimated disk, stays ``keep_out`` away from every region a
release may need and from the segment ``start → goal`` of the blocked release, and (``avoid``) lies
outside the given geometry (the regions grown by the distance the put-down object may end from the spot,
so the put-down reads as the empty letter ``∅``).  Among admissible candidates the one nearest to the
robot is chosen, and with ``passage`` (the free space of the disk the robot drives, :func:`keeps_connected`)
the nearest one whose put-down object leaves that free space in as many pieces as before: an object put
aside in a hallway or a doorway closes it for every later drive (the nearest admissible one when none
of the ``PASSAGE_CHECKS`` nearest does).  :func:`choose_spot_in_region` picks a spot *inside* a region
instead (a put-down that reads as ``release(o, r)``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from rip_opt.world.geometry import as_points
from rip_opt.world.workspace import FreeSpace


def _distance_to_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    denom = float(ab @ ab)
    t = np.zeros(points.shape[0]) if denom == 0 else np.clip((points - a) @ ab / denom, 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def _nearest_admissible(candidates: np.ndarray, admissible: np.ndarray,
                        robot_position: np.ndarray) -> np.ndarray | None:
    """The admissible candidate nearest to the robot, or None when none is admissible."""
    if not np.any(admissible):
        return None
    good = candidates[admissible]
    return np.asarray(good[np.argmin(np.linalg.norm(good - np.asarray(robot_position), axis=1))])


#: Most admissible candidates :func:`choose_out_of_way_spot` tests with :func:`keeps_connected`.
PASSAGE_CHECKS = 60

#: Distance (m) from the clearance threshold within which :func:`_disk_free` asks the exact clearance instead of
#: deciding by GEOS's point–boundary distance (the two agree to rounding, ~1e-15 m).
DECISION_SLACK = 1e-9


def _pieces(geometry: BaseGeometry, min_area: float) -> int:
    return sum(1 for g in getattr(geometry, "geoms", [geometry]) if g.area >= min_area)


def keeps_connected(passage: FreeSpace, spot: np.ndarray, extent: float) -> bool:
    """Whether an object anywhere in ``B(spot, extent)`` leaves ``passage`` (the free space of a disk of
    radius ``s``) in as many pieces as before: ``passage ∖ B(spot, extent + s)`` has no more parts of area at
    least ``π s²`` (where the disk fits at all) than ``passage``."""
    s = passage.radius
    min_area = math.pi * s * s
    cut = passage.region.difference(shapely.Point(float(spot[0]), float(spot[1])).buffer(extent + s))
    return _pieces(cut, min_area) <= _pieces(passage.region, min_area)


def _disk_free(free_space: FreeSpace, candidates: np.ndarray, disk_radius: float) -> np.ndarray:
    """``(n,)`` bool: the robot is free at ``c`` and, the carried disk being larger, ``B(c, disk_radius)``
    keeps 5 cm more than the robot's radius from every obstacle."""
    ok = np.asarray(free_space.contains(candidates), dtype=bool)
    index = np.flatnonzero(ok)
    if not index.size:
        return ok
    # Where the robot is free its clearance is the distance to the free space's boundary.  GEOS's distance
    # decides the points clear of the threshold by more than DECISION_SLACK (far above the two distances'
    # rounding); the exact clearance decides the others: the same answers, a fraction of the nearest points.
    need = max(disk_radius - free_space.radius, 0.0) + 0.05
    rough = np.asarray(shapely.distance(free_space.region.boundary, shapely.points(candidates[index])), dtype=float)
    unsure = np.abs(rough - need) <= DECISION_SLACK
    decided = rough >= need
    if unsure.any():
        decided[unsure] = free_space.clearance(candidates[index[unsure]]) >= need
    ok[index] = decided
    return ok


def _clear_of_objects(candidates: np.ndarray, other_centers: Sequence[np.ndarray], other_radii: Sequence[float],
                      disk_radius: float, clearance: float) -> np.ndarray:
    """``(n,)`` bool: ``‖c − c_j‖ − ρ_j − disk_radius ≥ clearance`` for every other object's estimated disk."""
    if not len(other_centers):
        return np.ones(len(candidates), dtype=bool)
    centers = as_points(np.asarray(other_centers))
    radii = np.asarray(other_radii, dtype=float)
    gaps = np.linalg.norm(candidates[:, None, :] - centers[None], axis=2) - radii[None] - disk_radius
    return np.asarray(np.all(gaps >= clearance, axis=1))


def choose_out_of_way_spot(
    free_space: FreeSpace,
    robot_position: np.ndarray,
    path_start: np.ndarray,
    path_goal: np.ndarray,
    other_centers: Sequence[np.ndarray],
    other_radii: Sequence[float],
    keep_out_points: Sequence[np.ndarray],
    disk_radius: float,
    rng: np.random.Generator,
    keep_out: float = 0.9,
    clearance: float = 0.25,
    samples: int = 4000,
    avoid: BaseGeometry | None = None,
    passage: FreeSpace | None = None,
    extent: float = 0.0,
) -> np.ndarray | None:
    """A free spot for the centre of a carried disk of radius ``disk_radius`` (module docstring); with
    ``passage``, the put-down object lies somewhere in ``B(spot, extent)``."""
    xmin, ymin, xmax, ymax = free_space.region.bounds if not free_space.is_empty else (0, 0, 0, 0)
    if free_space.is_empty:
        return None
    cand = np.column_stack([rng.uniform(xmin, xmax, samples), rng.uniform(ymin, ymax, samples)])
    ok = _disk_free(free_space, cand, disk_radius)
    ok &= _clear_of_objects(cand, other_centers, other_radii, disk_radius, clearance)
    for p in keep_out_points:
        ok &= np.linalg.norm(cand - np.asarray(p), axis=1) >= keep_out + disk_radius
    path_gap = _distance_to_segment(cand, np.asarray(path_start, float), np.asarray(path_goal, float))
    ok &= path_gap >= keep_out + disk_radius
    if avoid is not None and not avoid.is_empty:
        ok &= ~shapely.intersects(avoid, shapely.points(cand))
    if passage is not None and not passage.is_empty and np.any(ok):
        good = cand[ok]
        order = np.argsort(np.linalg.norm(good - np.asarray(robot_position), axis=1), kind="stable")
        for k in order[:PASSAGE_CHECKS]:
            if keeps_connected(passage, good[k], extent):
                return np.asarray(good[k])
    return _nearest_admissible(cand, ok, robot_position)


def choose_spot_in_region(
    free_space: FreeSpace,
    inside: BaseGeometry,
    robot_position: np.ndarray,
    other_centers: Sequence[np.ndarray],
    other_radii: Sequence[float],
    disk_radius: float,
    rng: np.random.Generator,
    clearance: float = 0.1,
    samples: int = 2000,
) -> np.ndarray | None:
    """A spot ``c`` in ``inside`` (a region shrunk so the put-down object surely ends in the region) with
    ``B(c, disk_radius)`` free and ``clearance`` from every other object's estimated disk; the one
    nearest to the robot, or None."""
    if inside.is_empty or free_space.is_empty:
        return None
    xmin, ymin, xmax, ymax = inside.bounds
    cand = np.column_stack([rng.uniform(xmin, xmax, samples), rng.uniform(ymin, ymax, samples)])
    ok = shapely.contains(inside, shapely.points(cand))
    ok &= _disk_free(free_space, cand, disk_radius)
    ok &= _clear_of_objects(cand, other_centers, other_radii, disk_radius, clearance)
    return _nearest_admissible(cand, ok, robot_position)


def choose_release_spot(
    free_space: FreeSpace,
    region: BaseGeometry,
    robot_position: np.ndarray,
    other_centers: Sequence[np.ndarray],
    other_radii: Sequence[float],
    object_radius: float,
    rng: np.random.Generator,
    clearance: float = 0.1,
    margin: float = 0.03,
    samples: int = 600,
    headings: int = 8,
) -> np.ndarray | None:
    """Where to drive the combined disk so the released object's centre lands in ``region``.

    The object's centre is ``s = x + (r + ρ) e(ψ)`` and the combined disk's centre ``c = s − r e(ψ)``
    (:mod:`rip_opt.reactive.gripping`).  Candidates ``s`` are a seeded sample of ``region`` shrunk by
    ``margin`` (not shrunk when that leaves nothing); for each, the approach headings ``e(ψ)`` are the
    direction from the robot to ``s`` and ``headings`` fixed ones.  ``(s, ψ)`` is admissible when
    ``B(c, r + ρ + 0.05)`` is in ``free_space`` (the robot disk's free space: known + sensed obstacles)
    and keeps ``clearance`` from every other object's estimated disk.  Only the object's centre has to
    be in the region, the robot need not be.  Returns the ``c`` of the admissible candidate whose ``s``
    is nearest the region's centroid (farthest from a wrong letter), or None when no spot fits.
    """
    inside = region.buffer(-margin)
    if inside.is_empty:  # a region narrower than twice the margin: sample the region itself
        inside = region
    if inside.is_empty or free_space.is_empty:
        return None
    r = free_space.radius
    xmin, ymin, xmax, ymax = inside.bounds
    spots = np.column_stack([rng.uniform(xmin, xmax, samples), rng.uniform(ymin, ymax, samples)])
    centroid = np.array(region.centroid.coords[0])
    spots = np.vstack([centroid[None], spots])
    spots = spots[shapely.contains(inside, shapely.points(spots))]
    if len(spots) == 0:
        return None
    toward = spots - np.asarray(robot_position, dtype=float)[:2]
    norm = np.linalg.norm(toward, axis=1, keepdims=True)
    toward = np.where(norm > 1e-9, toward / np.maximum(norm, 1e-9), np.array([1.0, 0.0]))
    angles = 2.0 * np.pi * np.arange(headings) / headings
    fixed = np.column_stack([np.cos(angles), np.sin(angles)])
    dirs = np.concatenate([toward[:, None, :], np.broadcast_to(fixed, (len(spots), headings, 2))], axis=1)
    owner = np.repeat(np.arange(len(spots)), headings + 1)
    cand = (spots[:, None, :] - r * dirs).reshape(-1, 2)
    ok = free_space.contains(cand)
    ok[ok] &= free_space.clearance(cand[ok]) >= float(object_radius) + 0.05
    if np.any(ok):
        ok[ok] &= _clear_of_objects(cand[ok], other_centers, other_radii, r + object_radius, clearance)
    if not np.any(ok):
        return None
    index = np.flatnonzero(ok)
    best = index[np.argmin(np.linalg.norm(spots[owner[index]] - centroid, axis=1))]
    return np.asarray(cand[best])
