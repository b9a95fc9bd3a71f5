"""``rip_opt.run_mission``: load a scenario, apply overrides, run an agent in a world, never let an exception escape."""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from rip_opt.errors import LTLSyntaxError, ParameterError, RipOptError, TaskError, TaskInfeasible
from rip_opt.params import from_table
from rip_opt.sim.result import MissionResult, MissionStatus, Trace
from rip_opt.world.scenario import RobotSpec, Scenario, load_scenario, validate_scenario

logger = logging.getLogger(__name__)

_TABLES = ("planner", "refine", "controller", "mission")
#: Largest seed accepted (numpy's generators take any non-negative integer; this keeps seeds printable).
_MAX_SEED = 2**63 - 1
_ROBOT_FIELDS = {f.name for f in dataclasses.fields(RobotSpec)}


def apply_overrides(scenario: Scenario, overrides: Mapping[str, Any]) -> Scenario:
    """A copy of ``scenario`` with parameter overrides.

    ``planner=``, ``refine=``, ``controller=``, ``mission=`` take mappings of that table's keys;
    ``robot=`` a mapping of robot fields (e.g. ``sensing_range``; in a team, for every robot); ``team_size=``
    how many of a team's listed robots run (docs/concepts/teams.md#scenarios); ``task=`` a new LTL string; any other
    keyword must be a field of the ``[mission]`` table (e.g. ``time_limit=120``).

    Parameters
    ----------
    scenario : Scenario
        The scenario to copy.
    overrides : mapping of str to object
        The overrides, as above.

    Returns
    -------
    Scenario
        The copy with the overrides applied, validated again (:func:`validate_scenario`).

    Raises
    ------
    ParameterError
        For an unknown table field or robot field, a value of the wrong type (a table or ``robot=``
        that is not a mapping) or an invalid value.
    TaskError
        For a ``task=`` that is not a non-empty string.
    ScenarioError
        When the changed scenario fails :func:`validate_scenario` (e.g. a robot radius that makes the
        start overlap an obstacle, a ``dt`` too large for the robot).
    """
    if not isinstance(overrides, Mapping):
        raise ParameterError(f"overrides: expected a mapping of names to values, got {type(overrides).__name__}")
    changes: dict[str, Any] = {}
    mission_fields: dict[str, Any] = {}
    for key, value in overrides.items():
        if key in _TABLES:
            if not isinstance(value, Mapping):
                raise ParameterError(f"{key}: expected a mapping of [{key}] keys to values, got {_show(value)}")
            current = getattr(scenario, key)
            merged = {**dataclasses.asdict(current), **dict(value)}
            changes[key] = from_table(type(current), merged, key)
        elif key == "robot":
            if not isinstance(value, Mapping):
                raise ParameterError(f"robot: expected a mapping of robot fields to values "
                                     f"({', '.join(sorted(_ROBOT_FIELDS))}), got {_show(value)}")
            unknown = sorted(str(k) for k in set(value) - _ROBOT_FIELDS)
            if unknown:
                raise ParameterError(f"robot: unknown field(s) {', '.join(unknown)}; "
                                     f"allowed: {', '.join(sorted(_ROBOT_FIELDS))}")
            changes["robot"] = dataclasses.replace(scenario.robot, **dict(value))  # RobotSpec validates
            if scenario.robots:  # a team: every robot gets the change
                changes["robots"] = tuple(dataclasses.replace(m, spec=dataclasses.replace(m.spec, **dict(value)))
                                          for m in scenario.robots)
        elif key == "team_size":
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ParameterError(f"team_size: expected an integer, got {_show(value)}")
            changes["team_size"] = int(value)
        elif key == "task":
            if not isinstance(value, str) or not value.strip():
                raise TaskError(f"task: expected an LTL formula (a non-empty string), got {_show(value)}")
            changes["task"] = value
        elif not isinstance(key, str):
            raise ParameterError(f"overrides: keys must be names, got {_show(key)}")
        else:
            mission_fields[key] = value
    if mission_fields:
        base = changes.get("mission", scenario.mission)
        changes["mission"] = from_table(type(base), {**dataclasses.asdict(base), **mission_fields}, "mission")
    updated = dataclasses.replace(scenario, **changes)
    validate_scenario(updated)
    return updated


def _show(value: Any, limit: int = 80) -> str:
    if isinstance(value, np.generic):
        value = value.item()
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _failed(name: str, seed: int, status: MissionStatus, reason: str, wall0: float) -> MissionResult:
    empty = np.zeros((0,))
    trace = Trace(times=empty, poses=np.zeros((0, 3)), action_index=empty.astype(int), holding=empty.astype(int),
                  object_positions=np.zeros((0, 0, 2)), object_names=(), belief_times=empty,
                  belief_means=np.zeros((0, 0, 2)), belief_covariances=np.zeros((0, 0, 0)))
    return MissionResult(scenario=name, seed=seed, success=False, status=status, reason=reason, actions=(),
                         replans=(), fixes=(), min_clearance={}, path_length=0.0, sim_time=0.0,
                         wall_time=time.perf_counter() - wall0, trace=trace)


def _internal(name: str, seed: int, exc: Exception, wall0: float) -> MissionResult:
    logger.error("mission %s (seed %s) stopped by an internal error", name, seed, exc_info=exc)
    text = " ".join(str(exc).split())
    reason = f"internal error: {type(exc).__name__}: {text[:300]}" if text else f"internal error: {type(exc).__name__}"
    return _failed(name, seed, MissionStatus.ERROR, reason, wall0)


def _name_of(scenario: object) -> str:
    name = scenario.name if isinstance(scenario, Scenario) else str(scenario) if isinstance(scenario, (str, Path)) \
        else type(scenario).__name__
    return name if len(name) <= 120 else name[:117] + "..."


#: The worlds :func:`run_mission` can run in: the built-in simulation and IR-SIM (extra ``irsim``).
WORLDS = ("sim", "irsim")


def run_mission(scenario: Scenario | str | Path, seed: int = 0, world: str = "sim", **overrides: Any) -> MissionResult:
    """Run the whole architecture on ``scenario`` (a :class:`Scenario`, built-in name or TOML path).

    The robot's side (:class:`~rip_opt.agent.Agent`, built from the scenario's
    :class:`~rip_opt.agent.Knowledge`) runs in ``world``: ``"sim"`` (the built-in world,
    :class:`~rip_opt.sim.builtin_world.BuiltinWorld`) or ``"irsim"`` (IR-SIM, :mod:`rip_opt.sim.irsim_world`,
    extra ``irsim``).  In the built-in world the agent and the world draw from one generator seeded with
    ``seed``, as one simulated run; in IR-SIM the world's camera noise has its own generator.

    Returns a :class:`MissionResult` in every case: bad scenarios, bad tasks and bad overrides end
    with ``success = False``, status ``invalid_scenario`` (or ``invalid_task``) and a reason instead of
    an exception; an unexpected exception inside the run ends with status ``error``, its type and
    message in the reason and the traceback logged (logger ``rip_opt.sim.mission``, level ERROR).

    Parameters
    ----------
    scenario : Scenario or str or Path
        The scenario, a built-in name or the path of a TOML file.
    seed : int
        Seed of every random choice of the run (non-negative); a seed reproduces a run exactly.
    world : {"sim", "irsim"}
        The world to run in.
    **overrides
        Parameter overrides, as in :func:`apply_overrides` (``planner=``, ``refine=``,
        ``controller=``, ``mission=``, ``robot=``, ``task=``, or ``[mission]`` fields).

    Returns
    -------
    MissionResult
        Status, reason, action log with replanning and Fix events, clearances, times and the trace.
    """
    wall0 = time.perf_counter()
    name = _name_of(scenario)
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= _MAX_SEED:
        return _failed(name, 0, MissionStatus.INVALID_SCENARIO,
                       f"seed must be an integer in [0, {_MAX_SEED}], got {_show(seed)}", wall0)
    seed = int(seed)
    if world not in WORLDS:
        return _failed(name, seed, MissionStatus.INVALID_SCENARIO,
                       f"world must be one of {', '.join(WORLDS)}, got {_show(world)}", wall0)
    try:
        loaded = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        if overrides:
            loaded = apply_overrides(loaded, overrides)
        elif isinstance(scenario, Scenario):
            validate_scenario(loaded)  # built in code: not checked by a loader yet
        run = _composition(loaded, seed, world)
    except (TaskError, LTLSyntaxError) as exc:
        return _failed(name, seed, MissionStatus.INVALID_TASK, f"the task cannot be used: {exc}", wall0)
    except TaskInfeasible as exc:
        return _failed(name, seed, MissionStatus.INFEASIBLE, f"the task cannot be done: {exc}", wall0)
    except RipOptError as exc:
        return _failed(name, seed, MissionStatus.INVALID_SCENARIO, f"the scenario cannot be used: {exc}", wall0)
    except Exception as exc:  # an internal error must not escape: it becomes a result with status error
        return _internal(name, seed, exc, wall0)
    try:
        return run()
    except Exception as exc:
        return _internal(loaded.name, seed, exc, wall0)


def _composition(scenario: Scenario, seed: int, world: str) -> Callable[[], MissionResult]:
    """The agent and the world of one run, ready to go (the whole architecture loads here)."""
    from rip_opt.agent import Agent, Knowledge
    from rip_opt.sim.loop import run_agent

    if scenario.robots:  # a team (also a team of one listed with [[robots]]): docs/concepts/teams.md
        from rip_opt.sim.team_loop import run_team, team_controller

        controller = team_controller(scenario)  # a bad team task fails here, before the run (invalid_task)
        if world == "irsim":
            from rip_opt.sim.irsim_world import _import_irsim

            _import_irsim()  # a missing extra fails here, as for one robot
        return lambda: run_team(scenario, seed, controller, world)

    if world == "irsim":
        from rip_opt.sim.irsim_world import IrSimWorld

        irsim = IrSimWorld(scenario)
        agent = Agent(Knowledge.from_scenario(scenario), seed=seed)
        return lambda: run_agent(agent, irsim, np.random.default_rng([seed, 1]), scenario.name, seed)
    from rip_opt.sim.builtin_world import BuiltinWorld

    rng = np.random.default_rng(seed)
    agent = Agent(Knowledge.from_scenario(scenario), rng=rng)
    builtin = BuiltinWorld(scenario)
    return lambda: run_agent(agent, builtin, rng, scenario.name, seed)
