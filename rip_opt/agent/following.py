"""Following an informative plan: drive to each waypoint, read the camera, check the replanning conditions.

At waypoint ``w(k)`` (``k = 0`` is the start) the camera's readings are fused into the online belief and
the paper's conditions (§VI-B) are checked with the offline statistics the plan expected after
measuring there, ``μ_offline(k+1)`` and ``det Σ_offline(k+1)``:

    (i)   det Σ_i,online > det Σ_i,offline + ε_Σ,   (ii)  ‖μ_i,online − μ_i,offline‖ > ε_μ,
    (iii) w(k+1) (or the grasp point after the last waypoint) lies in a sensed obstacle,

plus ``unreachable_waypoint`` when the drive to ``w(k)`` fails.  Before that condition fires, a movable
object that stops the drive (near the robot, or alone separating it from ``w(k)``) is moved aside once per
waypoint (Fix mode, :meth:`FixMode.clear_way`: the letters ``{grasp(j)}, ∅``, run only when the task admits
them) and the drive is tried again — the reactive rearrangement of Vasilopoulos et al. clears the way of
any navigation, the informative one included.  When (i) fires at a spot from which
the object was expected but not seen at distance ``d``, the planner's camera range for that object is
shortened to ``d − range_backoff`` (:attr:`FollowingState.range_limit`); with a correlated prior the same
holds for each correlated object whose reading the plan counted on there and that did not come.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from rip_opt.agent.knowledge import Knowledge
from rip_opt.agent.messages import Command, Observation
from rip_opt.agent.outcome import Outcome
from rip_opt.agent.records import ReplanCondition
from rip_opt.agent.sensed_map import SensedMap
from rip_opt.belief import Belief, Camera
from rip_opt.informative import InformativePlan
from rip_opt.params.mission import MissionParams
from rip_opt.reactive.replanning import check_replanning
from rip_opt.world.scenario import RobotSpec


class Follower(Protocol):
    """What :func:`follow_plan` needs of the agent: its pose, belief, map and parameters, the camera the
    planner assumes, the range limits it learns, and two primitives (drive to a point, read the camera)."""

    knowledge: Knowledge
    params: MissionParams
    robot: RobotSpec
    pose: np.ndarray
    belief: Belief
    memory: SensedMap
    range_limit: dict[int, float]

    def planning_camera(self, obj: int) -> Camera: ...

    def correlated_with(self, obj: int) -> list[int]: ...

    def drive_routed(self, goal: np.ndarray, accept_within: float = 0.0) -> Generator[Command, Observation, Outcome]:
        ...

    def measure(self) -> Generator[Command, Observation, set[int]]: ...

    def clear_the_way(self, obj: int, goal: np.ndarray, reason: str) -> Generator[Command, Observation, Outcome | None]:
        ...


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.3g}"
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=2)
    return str(value)


@dataclass(frozen=True)
class Followed:
    """How following a plan ended: ``condition`` (None when every waypoint was visited without a
    replanning condition firing), its ``detail`` and the waypoint ``index`` it ended at."""

    condition: ReplanCondition | None
    detail: str
    index: int


def _learn_range_limits(runner: Follower, plan: InformativePlan, obj: int, k: int, seen: set[int]) -> None:
    """Condition (i) fired at ``w(k)``: every object the plan counted on here and did not get — the target,
    and with a correlated prior each correlated object it expected to read (its estimate within the range
    the plan assumed) — gets the range limit ``d − range_backoff`` (module docstring)."""
    assumed = runner.planning_camera(obj).sensing_range
    for j in runner.correlated_with(obj):
        if j in seen:
            continue
        expected = float(np.linalg.norm(plan.offline_means[k + 1][j] - runner.pose[:2]))
        if j != obj and expected > assumed:
            continue  # the plan did not expect to read it from here
        limit = expected - runner.params.range_backoff
        runner.range_limit[j] = min(runner.range_limit.get(j, math.inf), limit)


def follow_plan(runner: Follower, plan: InformativePlan, obj: int) -> Generator[Command, Observation, Followed]:
    """Visit the plan's waypoints in order until a replanning condition fires (module docstring)."""
    waypoints = plan.waypoints
    tolerance = 3 * runner.knowledge.controller.arrive_tolerance
    k = 0
    for k in range(waypoints.shape[0]):
        if k > 0:
            outcome = yield from runner.drive_routed(waypoints[k], accept_within=tolerance)
            if not outcome.ok:
                cleared = yield from runner.clear_the_way(obj, waypoints[k], f"waypoint {k}: {outcome.reason}")
                if cleared is not None and cleared.ok:
                    outcome = yield from runner.drive_routed(waypoints[k], accept_within=tolerance)
            if not outcome.ok:
                return Followed(ReplanCondition.UNREACHABLE_WAYPOINT, f"waypoint {k} unreachable: {outcome.reason}",
                                k)
        seen = yield from runner.measure()
        next_point = waypoints[k + 1] if k + 1 < waypoints.shape[0] else plan.grasp_point
        decision = check_replanning(
            k, runner.belief, plan.offline_means[k + 1][obj], float(plan.dets[k + 1]),
            None if next_point is None else np.asarray(next_point),
            runner.memory.planning_obstacles(), runner.robot.radius, runner.knowledge.controller, obj=obj)
        for j in seen:
            # The object was seen: the estimate is fresh, earlier blind spots no longer apply.
            runner.range_limit.pop(j, None)
        if decision.condition == ReplanCondition.UNCERTAINTY:
            _learn_range_limits(runner, plan, obj, k, seen)
        if decision.condition is not None:
            detail = ", ".join(f"{key}={_fmt(value)}" for key, value in decision.detail.items())
            return Followed(ReplanCondition(decision.condition), detail, k)
    return Followed(None, "", k)
