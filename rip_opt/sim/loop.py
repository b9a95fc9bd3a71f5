"""Run an agent in a world and judge the mission from both sides (docs/concepts/agent-and-worlds.md#running-a-mission).

The loop is the robot's control loop: the world's observation goes to :meth:`Agent.step`, the command that
comes back goes to :meth:`World.step` for its duration, until the agent is done or the world reports a
collision (the run stops there).  The result joins the agent's report with the world's audit:

* success needs the agent's account (the task's automaton accepts the executed word) **and** the world's:
  no collision of the robot or the carried object, and the world's own record of grasps and releases (with
  where each object really was) writes the same letters as the word the agent reports;
* the clearances, the trajectory and the objects' true positions come from the world; the action log, the
  word, the belief snapshots and plans from the agent; ``truth_in_3sigma`` of each grasp is the world's
  truth tested against the agent's estimate.
"""

from __future__ import annotations

import dataclasses
import logging
import time

import numpy as np

from rip_opt.agent import Agent
from rip_opt.agent.records import ActionRecord, MissionStatus
from rip_opt.sim.result import MissionResult, Trace
from rip_opt.sim.world import World, WorldAudit

logger = logging.getLogger(__name__)


def run_agent(agent: Agent, world: World, seed: int | np.random.Generator, name: str, run_seed: int) -> MissionResult:
    """Step ``agent`` in ``world`` (reset with ``seed``: an integer or a generator) to the end of the mission.

    ``name`` and ``run_seed`` label the result.  The world is closed at the end, whatever happens.
    """
    wall0 = time.perf_counter()
    try:
        observation = world.reset(seed)
        while True:
            command = agent.step(observation)
            if command is None:
                break
            observation = world.step(command, command.duration)
            collision = world.collision()
            if collision is not None:
                agent.stop(MissionStatus.COLLISION, f"collision: {collision.describe()}")
                break
        audit = world.audit()
    finally:
        world.close()
    return mission_result(agent, audit, name, run_seed, time.perf_counter() - wall0)


def mission_result(agent: Agent, audit: WorldAudit, name: str, seed: int, wall_time: float) -> MissionResult:
    """The :class:`MissionResult` of a finished run (module docstring)."""
    report = agent.report()
    status = report.status if report.status is not None else MissionStatus.ERROR
    reason = report.reason or "the agent stopped without saying why"
    collision = audit.collision
    if collision is not None and status is not MissionStatus.COLLISION:
        status, reason = MissionStatus.COLLISION, f"collision: {collision.describe()} (then: {reason})"
    said = tuple(w.letter for w in report.word)
    seen = audit.letters()
    if status is MissionStatus.SUCCESS and said != seen:
        status = MissionStatus.WORD_REJECTED
        reason = (f"the world's record of grasps and releases ({_word(seen)}) differs from the executed word the "
                  f"robot reports ({_word(said)})")
    n = min(len(audit.times), len(report.action_index))
    trace = Trace(times=audit.times[:n], poses=audit.poses[:n], action_index=report.action_index[:n],
                  holding=audit.holding[:n], object_positions=audit.object_positions[:n],
                  object_names=audit.object_names, belief_times=report.belief_times,
                  belief_means=report.belief_means, belief_covariances=report.belief_covariances,
                  sensed_obstacles=report.sensed_obstacles, planned_paths=report.planned_paths)
    actions = tuple(_with_truth(a, audit) for a in report.actions)
    return MissionResult(
        scenario=name, seed=seed, success=status is MissionStatus.SUCCESS, status=status, reason=reason,
        actions=actions, replans=report.replans, fixes=report.fixes, min_clearance=dict(audit.min_clearance),
        path_length=report.path_length, sim_time=float(audit.times[-1]) if len(audit.times) else 0.0,
        wall_time=wall_time, trace=trace, filter_interventions=report.filter_interventions,
        filter_failures=report.filter_failures, notes=report.notes, word=report.word, collision=collision,
        brakes=report.brakes, causes=report.causes, task=report.task, world=audit.world, latency=report.latency,
        pauses=report.pauses)


def _with_truth(action: ActionRecord, audit: WorldAudit) -> ActionRecord:
    """A grasp's record with ``truth_in_3sigma``: the true centre at the grasp against the robot's estimate."""
    estimate = action.estimate_at_grasp
    if estimate is None:
        return action
    return dataclasses.replace(action, truth_in_3sigma=estimate.contains(audit.true_position(action.object,
                                                                                               action.end_time)))


def _word(letters: tuple[frozenset[str], ...]) -> str:
    return " ".join("{" + ", ".join(sorted(x)) + "}" if x else "∅" for x in letters) or "(empty)"
