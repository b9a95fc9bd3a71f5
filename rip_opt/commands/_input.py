"""Input of the commands: a scenario argument checked before the scenario loader reads it, names the user
may have mistyped (a "did you mean" from :mod:`difflib`), and the ``--pyrobosim`` options shared by ``show``,
``plan`` and ``run``."""

from __future__ import annotations

import argparse
import difflib
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rip_opt.errors import ParameterError, ScenarioError

if TYPE_CHECKING:
    from rip_opt.world import Scenario
    from rip_opt.world.pyrobosim_world import PyrobosimImport

#: Suffixes of pyrobosim world files.
YAML_SUFFIXES = (".yaml", ".yml")


def load_cli_scenario(name_or_path: str) -> Scenario:
    """:func:`rip_opt.world.load_scenario`, after checking that ``name_or_path`` is not a folder or a YAML file.

    Raises
    ------
    ScenarioError
        When ``name_or_path`` names a folder (the loader would say the file does not exist) or a YAML
        file (a pyrobosim world: the message suggests ``--pyrobosim``), and for everything the loader rejects.
    """
    from rip_opt.world import builtin_scenarios, load_scenario

    try:
        folder = Path(name_or_path).is_dir()
    except (OSError, ValueError):  # a name too long for the file system, a NUL byte: the loader explains
        folder = False
    if folder:
        raise ScenarioError(f"{name_or_path!r} is a folder, not a scenario file; give the path of a .toml file "
                            "in it or a built-in scenario name (rip-opt list)")
    if Path(name_or_path).suffix.lower() in YAML_SUFFIXES:
        raise ScenarioError(f"{name_or_path!r} is a YAML file, not a scenario (.toml); if it is a pyrobosim world, "
                            f"give it as --pyrobosim {name_or_path}")
    try:
        return load_scenario(name_or_path)
    except ScenarioError as exc:
        text, prefix = str(exc), f"unknown scenario {name_or_path!r}"
        hint = did_you_mean(name_or_path, builtin_scenarios())
        if not hint or not text.startswith(prefix):
            raise
        raise ScenarioError(f"{prefix} ({hint}){text[len(prefix):]}") from exc


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    """``"did you mean X?"`` (or ``"X or Y"``) for the choices closest to ``name``, ``""`` when none is close."""
    close = difflib.get_close_matches(name, list(choices), n=2, cutoff=0.6)
    return f"did you mean {' or '.join(close)}?" if close else ""


def check_object(scenario: Scenario, name: str) -> str:
    """``name`` when it is one of the scenario's objects.

    Raises
    ------
    ScenarioError
        Naming the scenario's objects (and the closest, if one is close).
    """
    names = scenario.object_names
    if name in names:
        return name
    hint = did_you_mean(name, names)
    raise ScenarioError(f"unknown object {name!r}{f' ({hint})' if hint else ''}; the objects of {scenario.name} are "
                        f"{', '.join(names) or '(none)'}")


def add_pyrobosim_options(parser: argparse.ArgumentParser) -> None:
    """``--pyrobosim WORLD.yaml`` and its load options (:class:`rip_opt.world.pyrobosim_world.PyrobosimOptions`)."""
    group = parser.add_argument_group("pyrobosim worlds (extra: pyrobosim)")
    group.add_argument("--pyrobosim", metavar="WORLD.yaml", help="read a pyrobosim world file instead of a scenario")
    group.add_argument("--robot", metavar="NAME", default=None, help="the world's robot to use (default: the first)")
    group.add_argument("--prior-std", type=float, default=None, metavar="M",
                       help="standard deviation of each object's prior (m, default 0.2)")
    group.add_argument("--sensing-range", type=float, default=None, metavar="M",
                       help="camera and range-sensor range (m, default 2.5)")
    group.add_argument("--region-size", type=float, default=None, metavar="M",
                       help="side of the squares of each location's and room's region (m, default from the sizes)")


def check_scenario_source(args: argparse.Namespace) -> None:
    """Exactly one of a scenario and ``--pyrobosim``; the load options only with ``--pyrobosim``."""
    if (args.scenario is None) == (args.pyrobosim is None):
        raise ParameterError("give either a scenario or --pyrobosim WORLD.yaml, not both or neither")
    if args.pyrobosim is None:
        given = [f"--{name.replace('_', '-')}" for name in ("robot", "prior_std", "sensing_range", "region_size")
                 if getattr(args, name) is not None]
        if given:
            raise ParameterError(f"{', '.join(given)} only apply with --pyrobosim WORLD.yaml")


def load_pyrobosim_args(args: argparse.Namespace, task: str | None, seed: int) -> PyrobosimImport:
    """Read ``args.pyrobosim`` with the command line's load options, ``task`` and ``seed``; print the task's
    rewrites and the warnings of the reading to stdout."""
    from rip_opt.world.pyrobosim_world import PyrobosimOptions, import_pyrobosim_world

    options: dict[str, Any] = {"seed": seed, "robot_name": args.robot}
    if task is not None:
        options["task"] = task
    for name in ("prior_std", "sensing_range", "region_size"):
        if getattr(args, name) is not None:
            options[name] = getattr(args, name)
    imported = import_pyrobosim_world(args.pyrobosim, PyrobosimOptions(**options))
    report = imported.report()
    if report:
        sys.stdout.write(report + "\n")
    return imported
