"""Scenarios: the whole problem instance, loaded from TOML with strict validation (docs/concepts/missions.md#scenarios).

A scenario file has the tables ``[workspace]`` (``boundary``, ``[[workspace.obstacles]]`` = the known
map), ``[[unknown_obstacles]]`` (truth only), ``[[regions]]``, ``[[objects]]``, ``[robot]``,
``[task]``, the optional ``[[prior_correlations]]`` (cross-covariances between objects' priors,
:class:`PriorCorrelation`) and the optional parameter tables ``[planner]``, ``[refine]``,
``[controller]`` and ``[mission]``.  Every error names the entry at fault, e.g. ``objects[0].prior_cov``, and is a
:class:`~rip_opt.errors.ScenarioError`; nothing else escapes :func:`load_scenario`.

Limits.  Sizes and magnitudes are bounded so that a mistyped or hostile file is refused with a
message instead of overflowing, hanging a solver or a figure:

==========================================  ====================================================
quantity                                    limit
==========================================  ====================================================
file size                                   ``MAX_FILE_BYTES`` = 2,000,000 bytes, UTF-8 text
every coordinate ``|x|``, ``|y|``           ``MAX_COORDINATE`` = 1,000 m
workspace bounding box, each side           ``MAX_WORKSPACE_SIZE`` = 100 m
any other number (radius, range, angle …)   ``MAX_MAGNITUDE`` = 1e6 in magnitude
prior covariance eigenvalues                ``MIN_VARIANCE`` = 1e-12 m² … ``MAX_VARIANCE`` = 1e4 m²
vertices of one polygon                     ``MAX_VERTICES`` = 1,000
vertices of all polygons together           ``MAX_TOTAL_VERTICES`` = 5,000
known obstacles / unknown obstacles         ``MAX_OBSTACLES`` = 100 each
objects / regions                           ``MAX_OBJECTS`` = 20 / ``MAX_REGIONS`` = 50
scenario name                               ``MAX_SCENARIO_NAME`` = 100 characters
names of obstacles, regions and objects     ``MAX_NAME`` = 64 characters
description                                 ``MAX_DESCRIPTION`` = 10,000 characters
task formula ``task.ltl``                   ``MAX_TASK_LENGTH`` = 10,000 characters (the symbolic
                                            controller then bounds its size and nesting)
integration step ``mission.dt``             ``dt ≤ DT_FRACTION · radius / v_max`` (a quarter of the
                                            radius per step) and ``time_limit / dt ≤ MAX_STEPS`` =
                                            2,000,000 steps (:mod:`rip_opt.params.mission`)
==========================================  ====================================================

Known and unknown obstacles must overlap the workspace (one lying entirely outside is a typo), objects
and the robot's start disk must lie inside it and in free space.  Regions must not overlap (one release
letter per put-down, docs/concepts/symbolic-controller.md#letters-and-feasible-edges) and each must hold a free
placement of the smallest object; object and
region names must be identifiers of the task syntax and not LTL keywords (``F``, ``G``, ``true``, ...).
Numbers are plain floats in every message.

Layout.  This module is the address; the code lives in three rooms: the value types and limits
(:mod:`rip_opt.world.scenario_model`), the TOML reader and the built-in files
(:mod:`rip_opt.world.scenario_reader`) and the semantic checks (:mod:`rip_opt.world.scenario_checks`).
"""

from __future__ import annotations

from rip_opt.world.scenario_checks import LTL_KEYWORDS as LTL_KEYWORDS
from rip_opt.world.scenario_checks import _check_spd as _check_spd
from rip_opt.world.scenario_checks import validate_scenario as validate_scenario
from rip_opt.world.scenario_model import MAX_COORDINATE as MAX_COORDINATE
from rip_opt.world.scenario_model import MAX_DESCRIPTION as MAX_DESCRIPTION
from rip_opt.world.scenario_model import MAX_FILE_BYTES as MAX_FILE_BYTES
from rip_opt.world.scenario_model import MAX_MAGNITUDE as MAX_MAGNITUDE
from rip_opt.world.scenario_model import MAX_NAME as MAX_NAME
from rip_opt.world.scenario_model import MAX_OBJECTS as MAX_OBJECTS
from rip_opt.world.scenario_model import MAX_OBSTACLES as MAX_OBSTACLES
from rip_opt.world.scenario_model import MAX_REGIONS as MAX_REGIONS
from rip_opt.world.scenario_model import MAX_SCENARIO_NAME as MAX_SCENARIO_NAME
from rip_opt.world.scenario_model import MAX_TASK_LENGTH as MAX_TASK_LENGTH
from rip_opt.world.scenario_model import MAX_TOTAL_VERTICES as MAX_TOTAL_VERTICES
from rip_opt.world.scenario_model import MAX_VARIANCE as MAX_VARIANCE
from rip_opt.world.scenario_model import MAX_VERTICES as MAX_VERTICES
from rip_opt.world.scenario_model import MAX_WORKSPACE_SIZE as MAX_WORKSPACE_SIZE
from rip_opt.world.scenario_model import MIN_VARIANCE as MIN_VARIANCE
from rip_opt.world.scenario_model import PriorCorrelation as PriorCorrelation
from rip_opt.world.scenario_model import RobotSpec as RobotSpec
from rip_opt.world.scenario_model import Scenario as Scenario
from rip_opt.world.scenario_model import TeamRobot as TeamRobot
from rip_opt.world.scenario_reader import SCENARIO_PACKAGE as SCENARIO_PACKAGE
from rip_opt.world.scenario_reader import builtin_scenarios as builtin_scenarios
from rip_opt.world.scenario_reader import load_scenario as load_scenario
from rip_opt.world.scenario_reader import loads_scenario as loads_scenario
from rip_opt.world.scenario_reader import parse_scenario as parse_scenario

__all__ = [
    "LTL_KEYWORDS",
    "MAX_COORDINATE",
    "MAX_DESCRIPTION",
    "MAX_FILE_BYTES",
    "MAX_MAGNITUDE",
    "MAX_NAME",
    "MAX_OBJECTS",
    "MAX_OBSTACLES",
    "MAX_REGIONS",
    "MAX_SCENARIO_NAME",
    "MAX_TASK_LENGTH",
    "MAX_TOTAL_VERTICES",
    "MAX_VARIANCE",
    "MAX_VERTICES",
    "MAX_WORKSPACE_SIZE",
    "MIN_VARIANCE",
    "SCENARIO_PACKAGE",
    "PriorCorrelation",
    "RobotSpec",
    "Scenario",
    "TeamRobot",
    "builtin_scenarios",
    "load_scenario",
    "loads_scenario",
    "parse_scenario",
    "validate_scenario",
]
