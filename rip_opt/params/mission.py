"""Parameters of the mission runner and simulator (docs/concepts/missions.md#the-mission-loop)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from rip_opt.errors import ParameterError

DT_FRACTION = 0.25
"""The integration step is bounded by ``dt ≤ DT_FRACTION · r / v_max``: in one step the robot moves at
most a quarter of its radius, so the safety filter, which acts once per step, sees every contact
coming (checked by :func:`check_step_bound` once the robot is known)."""
MAX_STEPS = 2_000_000
"""At most ``time_limit / dt`` integration steps per mission (a bound on the run's length)."""


@dataclass(frozen=True)
class MissionParams:
    """Parameters of :func:`rip_opt.run_mission`.

    ``dt`` is the integration / control step (s); ``time_limit`` the simulated-time limit (s);
    ``n_cycles`` (at least 1) the number of suffix cycles that count as success for recurrence tasks;
    ``max_replans`` bounds replanning per grasp; ``released_floor`` is the covariance floor (m²) a
    released object's belief collapses to; ``grasp_tolerance`` (m) is how far the object's true centre
    may be from the gripper's contact point for a grasp to succeed (the reach of the arm: the reactive
    field keeps a margin from the object, so the robot stops a little short of contact); after replanning condition (i)
    fires at a spot from which the object was expected but not seen at distance ``d``, the planner
    assumes a sensing range of at most ``d − range_backoff`` for that object; at the grasp point the
    robot re-aims (at most ``max_reaims`` times) when its close-range reading moves the estimate by
    more than ``reaim_distance`` (m); a stalled drive follows a grid route planned for the moving disk
    grown by the safety filter's margin plus ``route_slack`` (m).  A drive has stalled after
    ``stall_time`` s without 5 cm of progress and gives up after ``max_drive_time`` s; after a release
    the robot backs off ``backoff_distance`` m; a stalled release blames the nearest object within
    ``blocker_distance`` m of the robot (Fix mode), at most ``max_fixes`` times per release.  While the
    robot drives, a control period (re)builds the reactive field's map for at most ``map_work_budget``
    mapped polygons (the unit of :meth:`~rip_opt.reactive.ReactiveController.map_work`; at least one); more
    map work (the first period of a drive's too) is spread over the next periods, the field's map catching
    up while the safety filter keeps every sensed polygon clear (:mod:`rip_opt.reactive.map_staging`); a
    replan or a route is done in a declared pause with the robot stopped
    (docs/concepts/agent-and-worlds.md#latency-and-pauses).
    """

    dt: float = 0.05
    time_limit: float = 600.0
    n_cycles: int = 1
    max_replans: int = 20
    released_floor: float = 1e-6
    grasp_tolerance: float = 0.3
    range_backoff: float = 0.3
    max_reaims: int = 2
    reaim_distance: float = 0.05
    route_slack: float = 0.05
    stall_time: float = 10.0
    max_drive_time: float = 240.0
    backoff_distance: float = 0.15
    blocker_distance: float = 1.0
    max_fixes: int = 3
    map_work_budget: int = 2

    def __post_init__(self) -> None:
        if not self.dt > 0:
            raise ParameterError("dt must be positive")
        if not self.time_limit > 0:
            raise ParameterError("time_limit must be positive")
        if self.n_cycles < 1:
            raise ParameterError(f"n_cycles must be at least 1 (the number of accepting cycles a recurrence task "
                                 f"must run before the mission ends), got {self.n_cycles!r}")
        if self.map_work_budget < 0:
            raise ParameterError("map_work_budget must be non-negative")
        if self.max_replans < 0:
            raise ParameterError("max_replans must be non-negative")
        for name in ("stall_time", "max_drive_time", "backoff_distance", "blocker_distance", "route_slack",
                     "range_backoff", "reaim_distance"):
            if not getattr(self, name) >= 0:
                raise ParameterError(f"{name} must be non-negative")
        if self.max_fixes < 0 or self.max_reaims < 0:
            raise ParameterError("max_fixes and max_reaims must be non-negative")
        if not self.grasp_tolerance > 0:
            raise ParameterError("grasp_tolerance must be positive")
        if not self.released_floor > 0:
            raise ParameterError("released_floor must be positive")
        if not (math.isfinite(self.dt) and math.isfinite(self.time_limit)):
            raise ParameterError("dt and time_limit must be finite")
        if self.time_limit / self.dt > MAX_STEPS:
            raise ParameterError(f"time_limit / dt = {self.time_limit / self.dt:.3g} steps is more than {MAX_STEPS:,}; "
                                 f"raise dt (now {self.dt:g} s) or lower time_limit (now {self.time_limit:g} s)")


def check_step_bound(params: MissionParams, radius: float, v_max: float) -> None:
    """Raise :class:`ParameterError` unless ``dt ≤ DT_FRACTION · radius / v_max`` (see :data:`DT_FRACTION`)."""
    bound = DT_FRACTION * float(radius) / float(v_max)
    if not params.dt <= bound:
        raise ParameterError(f"mission dt = {params.dt:g} s is too large for this robot: the step must be at most "
                             f"{DT_FRACTION:g} · radius / v_max = {bound:.3g} s (radius {float(radius):g} m, "
                             f"v_max {float(v_max):g} m/s), so the robot moves at most {DT_FRACTION:g} of its "
                             "radius per step; lower [mission] dt")
