"""Run a team in the team world and judge the mission from every side (docs/concepts/teams.md#running-a-team).

The loop steps the robots in their order: each robot's instantaneous requests (gripper, camera) are answered
at once; when every robot still running has a moving command (one control period), the world moves them all
together and observes them all.  A robot whose mission is over stands still.  The run stops at the first
collision (any robot or carried object, any pair of robots), or when every robot's mission is over — the
coordinator ends them all together (success, deadlock, infeasible), a robot's time limit ends it for all.

Success needs every side: the coordinator's account (the team's word, completed actions in completion order,
leaves an idle-accepting state), the task's automaton accepting that word followed by ``∅^ω``
(:meth:`TeamController.accepts`, a second reading), no collision, and every robot's world record of grasps and
releases writing the letters that robot reports.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING

import numpy as np

from rip_opt.agent.knowledge import Knowledge
from rip_opt.agent.records import MissionStatus, WordLetter
from rip_opt.agent.team import TeamCoordinator, TeamMember, team_action_record
from rip_opt.errors import RipOptError
from rip_opt.sim.loop import mission_result
from rip_opt.sim.result import MissionResult, Trace
from rip_opt.sim.team_world import TeamWorld
from rip_opt.symbolic.team import TeamController
from rip_opt.world.scenario import Scenario

if TYPE_CHECKING:
    from rip_opt.sim.irsim_team_world import IrSimTeamWorld

MAX_REQUESTS = 10_000
"""Most instantaneous requests one robot may make in a row (a guard: the agent's requests end in a period)."""


def team_controller(scenario: Scenario) -> TeamController:
    """The team task's controller for ``scenario``'s team (raises TaskError, TaskInfeasible)."""
    return TeamController(scenario.task, scenario.object_names, scenario.region_names,
                          [m.name for m in scenario.team])


def run_team(scenario: Scenario, seed: int, controller: TeamController | None = None,
             world_name: str = "sim") -> MissionResult:
    """Run ``scenario``'s team with seed ``seed`` (module docstring) in the built-in team world (``"sim"``: the
    agents and the world draw from one generator) or in IR-SIM (``"irsim"``: the world's camera noise has its
    own generator); ``controller`` is the team task's controller when the caller has built it already
    (:func:`team_controller`)."""
    wall0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    controller = controller or team_controller(scenario)  # run_mission turns TaskError / TaskInfeasible into a result
    knowledge = Knowledge.from_scenario(scenario)
    coordinator = TeamCoordinator(controller, knowledge.prior_belief())
    members = [TeamMember(m.name, dataclasses.replace(knowledge, robot=m.spec), coordinator, rng)
               for m in scenario.team]
    for member in members:
        coordinator.join(member)
    world: TeamWorld | IrSimTeamWorld
    if world_name == "irsim":
        from rip_opt.sim.irsim_team_world import IrSimTeamWorld

        world = IrSimTeamWorld(scenario)
        world_rng = np.random.default_rng([seed, 1])
    else:
        world, world_rng = TeamWorld(scenario), rng
    try:
        return _loop(scenario, seed, coordinator, members, world, world_rng, wall0)
    finally:
        world.close()


def _loop(scenario: Scenario, seed: int, coordinator: TeamCoordinator, members: list[TeamMember],
          world: TeamWorld | IrSimTeamWorld, world_rng: np.random.Generator, wall0: float) -> MissionResult:
    dt = scenario.mission.dt
    observations = world.reset(world_rng)
    done = [False] * len(members)
    while not all(done):
        commands = {}
        for k, member in enumerate(members):
            if done[k]:
                continue
            command = member.step(observations[k])
            requests = 0
            while command is not None and not command.moves:
                observations[k] = world.request(k, command)
                command = member.step(observations[k])
                requests += 1
                if requests > MAX_REQUESTS:
                    raise RipOptError(f"robot {member.name} made {requests} requests without moving")
            if command is None:
                done[k] = True
            else:
                commands[k] = command
        if all(done):
            break
        observations = world.advance(commands, dt)
        collision = world.first_collision()
        if collision is not None:
            for k, member in enumerate(members):
                if not done[k]:
                    member.stop(MissionStatus.COLLISION, f"collision: {collision.describe()}")
            break
    wall = time.perf_counter() - wall0
    audits = world.audits()
    parts = [mission_result(member, audit, f"{scenario.name}/{member.name}", seed, wall)
             for member, audit in zip(members, audits, strict=True)]
    return _team_result(scenario, seed, coordinator, world, parts, wall)


def _team_result(scenario: Scenario, seed: int, coordinator: TeamCoordinator, world: TeamWorld | IrSimTeamWorld,
                 parts: list[MissionResult], wall: float) -> MissionResult:
    team = coordinator.team
    collision = world.first_collision()
    end = coordinator.end
    status, reason = end if end is not None else (parts[0].status, parts[0].reason)
    if collision is not None:
        status, reason = MissionStatus.COLLISION, f"collision: {collision.describe()}"
    if status is MissionStatus.SUCCESS:
        rejected = [p for p in parts if p.status is not MissionStatus.SUCCESS]
        if rejected:
            status, reason = rejected[0].status, f"{rejected[0].scenario}: {rejected[0].reason}"
        elif not team.accepts(team.word):
            status, reason = MissionStatus.WORD_REJECTED, "the task's automaton does not accept the team's word"
    clearance: dict[str, float] = {}
    for part in parts:
        for name, value in part.min_clearance.items():
            clearance[name] = min(clearance.get(name, np.inf), value)
    for (a, b), value in world.pair_clearance.items():
        clearance[f"robot {a} - robot {b}"] = value
    actions = sorted((team_action_record(name, a) for name, p in zip(world.names, parts, strict=True)
                      for a in p.actions), key=lambda a: (a.end_time, a.start_time))
    times = coordinator.completion_times
    word = tuple(WordLetter(times[i] if i < len(times) else 0.0, letter, i) for i, letter in enumerate(team.word))
    trace = _shared_belief_trace(parts)
    return MissionResult(
        scenario=scenario.name, seed=seed, success=status is MissionStatus.SUCCESS, status=status, reason=reason,
        actions=tuple(actions), replans=tuple(r for p in parts for r in p.replans),
        fixes=tuple(f for p in parts for f in p.fixes), min_clearance=clearance,
        path_length=float(sum(p.path_length for p in parts)), sim_time=max(p.sim_time for p in parts),
        wall_time=wall, trace=trace, filter_interventions=sum(p.filter_interventions for p in parts),
        filter_failures=sum(p.filter_failures for p in parts), notes=tuple(n for p in parts for n in p.notes),
        word=word, collision=collision, brakes=tuple(b for p in parts for b in p.brakes),
        causes=tuple(c for p in parts for c in p.causes), task=scenario.task, world=world.name,
        robots=world.names, members=tuple(parts))


def _shared_belief_trace(parts: list[MissionResult]) -> Trace:
    """The first robot's trace with the snapshots of the one shared belief every robot took, in time order."""
    first = parts[0].trace
    times = np.concatenate([p.trace.belief_times for p in parts])
    if not len(times):
        return first
    order = np.argsort(times, kind="stable")
    means = np.concatenate([p.trace.belief_means for p in parts if len(p.trace.belief_times)])[order]
    covs = np.concatenate([p.trace.belief_covariances for p in parts if len(p.trace.belief_times)])[order]
    return dataclasses.replace(first, belief_times=times[order], belief_means=means, belief_covariances=covs)
