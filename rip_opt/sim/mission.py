"""``rip_opt.run_mission``: load a scenario, apply overrides, run it, never let an exception escape."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from rip_opt.errors import ParameterError, RipOptError
from rip_opt.params import from_table
from rip_opt.sim.result import MissionResult, MissionStatus, Trace
from rip_opt.sim.runner import MissionRunner
from rip_opt.world.scenario import RobotSpec, Scenario, load_scenario, validate_scenario

_TABLES = ("planner", "refine", "controller", "mission")
_ROBOT_FIELDS = {f.name for f in dataclasses.fields(RobotSpec)}


def apply_overrides(scenario: Scenario, overrides: Mapping[str, Any]) -> Scenario:
    """A copy of ``scenario`` with parameter overrides.

    ``planner=``, ``refine=``, ``controller=``, ``mission=`` take mappings of that table's keys;
    ``robot=`` a mapping of robot fields (e.g. ``sensing_range``); ``task=`` a new LTL string; any other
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
        The copy with the overrides applied (validated again when the robot changed).

    Raises
    ------
    ParameterError
        For an unknown table field or robot field, or an invalid value.
    """
    changes: dict[str, Any] = {}
    mission_fields: dict[str, Any] = {}
    for key, value in overrides.items():
        if key in _TABLES:
            current = getattr(scenario, key)
            merged = {**dataclasses.asdict(current), **dict(value)}
            changes[key] = from_table(type(current), merged, key)
        elif key == "robot":
            unknown = sorted(set(value) - _ROBOT_FIELDS)
            if unknown:
                raise ParameterError(f"robot: unknown field(s) {', '.join(unknown)}; allowed: {sorted(_ROBOT_FIELDS)}")
            changes["robot"] = dataclasses.replace(scenario.robot, **dict(value))
        elif key == "task":
            changes["task"] = str(value)
        else:
            mission_fields[key] = value
    if mission_fields:
        base = changes.get("mission", scenario.mission)
        changes["mission"] = from_table(type(base), {**dataclasses.asdict(base), **mission_fields}, "mission")
    updated = dataclasses.replace(scenario, **changes)
    if "robot" in changes:
        validate_scenario(updated)
    return updated


def _failed(name: str, seed: int, status: str, reason: str, wall0: float) -> MissionResult:
    empty = np.zeros((0,))
    trace = Trace(times=empty, poses=np.zeros((0, 3)), action_index=empty.astype(int), holding=empty.astype(int),
                  object_positions=np.zeros((0, 0, 2)), object_names=(), belief_times=empty,
                  belief_means=np.zeros((0, 0, 2)), belief_covariances=np.zeros((0, 0, 0)))
    return MissionResult(scenario=name, seed=seed, success=False, status=MissionStatus(status), reason=reason,
                         actions=(),
                         replans=(), fixes=(), min_clearance={}, path_length=0.0, sim_time=0.0,
                         wall_time=time.perf_counter() - wall0, trace=trace)


def run_mission(scenario: Scenario | str, seed: int = 0, **overrides: Any) -> MissionResult:
    """Run the whole architecture on ``scenario`` (a :class:`Scenario`, built-in name or TOML path).

    Returns a :class:`MissionResult` in every case: bad scenarios, bad tasks and bad overrides end
    with ``success = False`` and a reason instead of an exception.

    Parameters
    ----------
    scenario : Scenario or str
        The scenario, a built-in name or the path of a TOML file.
    seed : int
        Seed of every random choice of the run (non-negative); a seed reproduces a run exactly.
    **overrides
        Parameter overrides, as in :func:`apply_overrides` (``planner=``, ``refine=``,
        ``controller=``, ``mission=``, ``robot=``, ``task=``, or ``[mission]`` fields).

    Returns
    -------
    MissionResult
        Status, reason, action log with replanning and Fix events, clearances, times and the trace.
    """
    wall0 = time.perf_counter()
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        return _failed(str(getattr(scenario, "name", scenario)), 0, "invalid_scenario",
                       f"seed must be a non-negative integer, got {seed!r}", wall0)
    name = scenario.name if isinstance(scenario, Scenario) else str(scenario)
    try:
        loaded = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        loaded = apply_overrides(loaded, overrides) if overrides else loaded
    except RipOptError as exc:
        return _failed(name, seed, "invalid_scenario", f"the scenario cannot be used: {exc}", wall0)
    try:
        runner = MissionRunner(loaded, seed=seed)
    except RipOptError as exc:
        return _failed(name, seed, "invalid_scenario", f"the scenario cannot be used: {exc}", wall0)
    return runner.run()
