"""What the reactive controller sees at one control step (docs/concepts/reactive-control.md#model-space-field).

``mapped_polygons``: the known polygons and the familiar polygons sensed so far (undilated; they
go into the diffeomorphism); ``convex_obstacles``: the unknown strongly convex obstacles the range
sensor currently hits; movable objects that are not held, as disks.  :func:`sense` builds one from
the true world with a :class:`~rip_opt.reactive.range_sensor.RangeSensor` (polygons as edges, the
movable disks exactly), for simulators and tests.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError
from rip_opt.reactive.range_sensor import RangeScan, RangeSensor
from rip_opt.world.geometry import disk_clearances


def _geometry(obj: object, what: str) -> BaseGeometry:
    geom = obj if isinstance(obj, BaseGeometry) else getattr(obj, "geometry", None)
    if not isinstance(geom, BaseGeometry) or geom.is_empty:
        raise GeometryError(f"{what}: expected a shapely geometry or an obstacle with .geometry, got {obj!r}")
    if geom.geom_type not in ("Polygon", "MultiPolygon"):
        raise GeometryError(f"{what}: expected a polygonal geometry, got {geom.geom_type}")
    return geom


@dataclass(frozen=True)
class SensedWorld:
    """The sensed world of one control step; movable disks as ``centers (k, 2)``, ``radii (k,)``.

    ``movable_share`` (optional, ``(k,)``): the share of each disk's barrier this robot takes — 1 for an
    obstacle that does not move by itself, ½ for a teammate that filters too (the reciprocal safety barrier
    certificates of Wang, Ames and Egerstedt: each robot of a pair keeps ``∇h·ṗ ≥ −α h / 2``, so the pair
    keeps ``ḣ ≥ −α h``; docs/concepts/teams.md#safety-between-robots).  None: all 1.
    """

    mapped_polygons: tuple[BaseGeometry, ...] = ()
    convex_obstacles: tuple[BaseGeometry, ...] = ()
    movable_centers: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    movable_radii: np.ndarray = field(default_factory=lambda: np.empty(0))
    scan: RangeScan | None = None
    movable_share: np.ndarray | None = None

    def __post_init__(self) -> None:
        mapped = tuple(_geometry(g, f"mapped polygon {k}") for k, g in enumerate(self.mapped_polygons))
        convex = tuple(_geometry(g, f"convex obstacle {k}") for k, g in enumerate(self.convex_obstacles))
        centers = np.asarray(self.movable_centers, dtype=float).reshape(-1, 2)
        radii = np.asarray(self.movable_radii, dtype=float).reshape(-1)
        if centers.shape[0] != radii.shape[0]:
            raise GeometryError(
                f"movable_centers has {centers.shape[0]} rows but movable_radii has {radii.shape[0]} entries"
            )
        if not (np.all(np.isfinite(centers)) and np.all(np.isfinite(radii)) and np.all(radii > 0)):
            raise GeometryError("movable disks need finite centres and positive radii")
        object.__setattr__(self, "mapped_polygons", mapped)
        object.__setattr__(self, "convex_obstacles", convex)
        object.__setattr__(self, "movable_centers", centers)
        object.__setattr__(self, "movable_radii", radii)
        if self.movable_share is not None:
            share = np.asarray(self.movable_share, dtype=float).reshape(-1)
            if share.shape != radii.shape or not np.all((share > 0) & (share <= 1)):
                raise GeometryError("movable_share needs one share in (0, 1] per movable disk")
            object.__setattr__(self, "movable_share", share)


    @classmethod
    def from_checked_parts(cls, mapped_polygons: tuple[BaseGeometry, ...], convex_obstacles: tuple[BaseGeometry, ...],
                   movable_centers: np.ndarray, movable_radii: np.ndarray, scan: RangeScan | None,
                   movable_share: np.ndarray | None = None) -> SensedWorld:
        """A world from parts the caller has already checked as ``__post_init__`` would (polygonal
        non-empty geometries, ``(k, 2)`` finite centres, ``(k,)`` positive radii): :func:`sense` with a
        sensor built from these very geometries, at every control step."""
        world = object.__new__(cls)
        object.__setattr__(world, "mapped_polygons", mapped_polygons)
        object.__setattr__(world, "convex_obstacles", convex_obstacles)
        object.__setattr__(world, "movable_centers", movable_centers)
        object.__setattr__(world, "movable_radii", movable_radii)
        object.__setattr__(world, "scan", scan)
        object.__setattr__(world, "movable_share", movable_share)
        return world


@dataclass(frozen=True)
class SensingResult:
    """A :class:`SensedWorld` plus which unknown familiar polygons were identified by this scan."""

    world: SensedWorld
    identified: tuple[int, ...]


def sense(
    pose: object,
    known_polygons: Sequence[object],
    unknown_familiar: Sequence[object],
    unknown_convex: Sequence[object],
    movable_centers: object,
    movable_radii: object,
    n_rays: int,
    max_range: float,
    already_identified: Sequence[int] = (),
    sensor: RangeSensor | None = None,
) -> SensingResult:
    """Scan the true world from ``pose`` and report what the controller may use.

    Familiar polygons join the map once any ray hits them (or when listed in
    ``already_identified``); convex obstacles and movable disks are reported while a ray hits them.
    ``sensor``: a :class:`RangeSensor` already built for ``[*known, *familiar, *convex]`` (in that
    order), so a caller that scans the same static world at every step stacks its edges only once;
    the movable objects are exact disks.
    """
    trusted = sensor is not None and len(sensor.geometries) == len(known_polygons) + len(unknown_familiar) + len(
        unknown_convex) and all(map(operator.is_, sensor.geometries, (*known_polygons, *unknown_familiar,
                                                                     *unknown_convex)))
    if trusted:  # the sensor was built from (and validated) these very geometries
        known, fam, conv = list(known_polygons), list(unknown_familiar), list(unknown_convex)
    else:
        known = [_geometry(g, "known polygon") for g in known_polygons]
        fam = [_geometry(g, "unknown familiar polygon") for g in unknown_familiar]
        conv = [_geometry(g, "unknown convex obstacle") for g in unknown_convex]
    centers = np.asarray(movable_centers, dtype=float).reshape(-1, 2)
    radii = np.asarray(movable_radii, dtype=float).reshape(-1)
    if centers.shape[0] != radii.shape[0]:
        raise GeometryError(f"{centers.shape[0]} movable centres but {radii.shape[0]} radii")
    n_static = len(known) + len(fam) + len(conv)
    if sensor is None:
        sensor = RangeSensor([*known, *fam, *conv])
    elif sensor.n_polygons != n_static:
        raise GeometryError(f"the sensor was built for {sensor.n_polygons} polygons, but {n_static} are given")
    scan = sensor.scan(pose, n_rays, max_range, centers, radii)
    hit = set(scan.hit_geometries)
    off_f = len(known)
    off_c = off_f + len(fam)
    off_m = off_c + len(conv)
    identified = sorted({k for k in range(len(fam)) if (off_f + k) in hit} | set(already_identified))
    convex_seen = [conv[k] for k in range(len(conv)) if (off_c + k) in hit]
    movable_seen = [k for k in range(len(radii)) if (off_m + k) in hit]
    mapped = (*known, *(fam[k] for k in identified))
    seen_centers, seen_radii = centers[movable_seen], radii[movable_seen]
    if trusted and math.isfinite(float(seen_centers.sum() + seen_radii.sum())) and bool(np.all(seen_radii > 0)):
        # the geometries came through the sensor's checks and the disks through the two above
        world = SensedWorld.from_checked_parts(mapped, tuple(convex_seen), seen_centers, seen_radii, scan)
    else:
        world = SensedWorld(mapped_polygons=mapped, convex_obstacles=tuple(convex_seen),
                            movable_centers=seen_centers, movable_radii=seen_radii, scan=scan)
    return SensingResult(world, tuple(identified))


def clearance(position: object, radius: float, workspace: BaseGeometry, obstacles: Sequence[object]) -> float:
    """Exact clearance of the disk ``B(position, radius)``: distance to the nearest obstacle or to
    the workspace boundary, minus the radius (shapely; negative in collision)."""
    ws = _geometry(workspace, "workspace")
    geoms = [_geometry(o, "obstacle") for o in obstacles]
    wall, per_obstacle = disk_clearances(np.asarray(position, dtype=float), radius, ws, geoms)
    return float(min(wall, float(per_obstacle.min()) if per_obstacle.size else math.inf))


__all__ = ["SensedWorld", "SensingResult", "clearance", "sense"]
