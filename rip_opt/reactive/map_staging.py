"""The field's map brought up to the sensed map a budget at a time
(docs/concepts/agent-and-worlds.md#latency-and-pauses).

The reactive field steers on a diffeomorphism built for the mapped polygons; rebuilding it for many
polygons recognised at once (a map arriving, a big room coming into view) costs more than one control
period.  Instead of stopping the robot for that work, each period the field's map ``M_t`` moves toward
the sensed map ``S_t`` by at most ``budget`` work units (mapped polygons added or removed, the unit of
:meth:`~rip_opt.reactive.DiffeomorphismCache.work`):

    M_t = S_t                                              when work(M_{t−1} → S_t) ≤ budget,
    M_t = M_{t−1} ∖ R_t ∪ A_t,  |R_t| + |A_t| ≤ budget     otherwise,

with ``R_t`` the polygons of ``M_{t−1}`` no longer sensed (dropped first) and ``A_t`` the sensed polygons
not yet mapped, nearest the controlled point first.  Safety does not wait for the map: the CBF-QP
filter's barriers are built every period from every sensed polygon (``S_t``), so a polygon not yet in
the field is kept clear by the filter alone until the field has it.  Progress may suffer for the few
periods the field lacks a polygon (its nominal input may point at it and the filter then holds the
robot back); nearest-first staging maps the polygons that matter for the next moves first.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from rip_opt.reactive.controller import ReactiveController
from rip_opt.reactive.diffeomorphism import map_keys
from rip_opt.reactive.sensed import SensedWorld


class MapStaging:
    """The polygons the field of ``controller`` is built on (module docstring).

    ``M_{t−1}`` is the map the controller's cache would update from (its most recently used map of the
    body's radius, :meth:`~rip_opt.reactive.DiffeomorphismCache.base_keys`), so the step's work is the
    cache's own count.  ``lagging_periods`` counts the periods whose field map lagged the sensed map,
    ``spread_updates`` the map updates spread over several periods (each run of lagging periods counts
    once), ``outstanding`` the map work the last of them began with.
    """

    def __init__(self, controller: ReactiveController) -> None:
        self.controller = controller
        self._stale: dict[bytes, BaseGeometry] = {}  # polygons no longer sensed, still in the field's map
        self._lagging = False
        self.lagging_periods = 0
        self.spread_updates = 0
        self.outstanding = 0

    @property
    def lagging(self) -> bool:
        """Whether the field's map of the last period lagged the sensed map."""
        return self._lagging

    def polygons(self, sensed: SensedWorld, holding: object, budget: int | None,
                 point: np.ndarray) -> tuple[BaseGeometry, ...]:
        """``M_t`` for this period (``point``: the controlled point): ``sensed.mapped_polygons`` when the map
        work fits ``budget`` (``None``: no limit), else the map the cache holds moved toward it by
        ``max(budget, 1)`` units — at least one, so the field always catches up."""
        controller = self.controller
        target = sensed.mapped_polygons
        work = 0 if budget is None else controller.map_work(sensed, holding)
        if budget is None or work <= budget:
            self._lagging = False
            self._stale.clear()
            return target
        units = max(int(budget), 1)
        if not self._lagging:
            self.outstanding = work
            self.spread_updates += 1
        self._lagging = True
        self.lagging_periods += 1
        base = controller.cache.base_keys(controller.workspace, controller.field_radius(holding),
                                          controller.params.diffeo)
        keys = map_keys(target)
        new = [k for k, key in enumerate(keys) if base is None or key not in base]
        if new:
            gaps = np.asarray(shapely.distance(np.array([target[k] for k in new], dtype=object),
                                               shapely.points(point)), dtype=float)
            new = [new[k] for k in np.argsort(gaps, kind="stable")]
        if base is None:  # built from nothing: every polygon of it is work (at least one, the frame)
            return tuple(target[k] for k in sorted(new[:units]))
        wanted = set(keys)
        gone = sorted(key for key in base if key not in wanted)
        kept_stale = gone[units:]  # the polygons no longer sensed leave first, ``units`` a period
        added = new[: units - min(len(gone), units)]
        chosen = set(added)
        staged = [g for k, (g, key) in enumerate(zip(target, keys, strict=True)) if key in base or k in chosen]
        for key in kept_stale:
            if key not in self._stale:
                self._stale[key] = shapely.from_wkb(key)
            staged.append(self._stale[key])
        return tuple(staged)
