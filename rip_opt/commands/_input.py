"""Input of the commands: a scenario argument checked before the scenario loader reads it, and names
the user may have mistyped (a "did you mean" from :mod:`difflib`)."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from rip_opt.errors import ScenarioError

if TYPE_CHECKING:
    from rip_opt.world import Scenario


def load_cli_scenario(name_or_path: str) -> Scenario:
    """:func:`rip_opt.world.load_scenario`, after checking that ``name_or_path`` is not a folder.

    Raises
    ------
    ScenarioError
        When ``name_or_path`` names a folder (the loader would say the file does not exist), and for
        everything the loader rejects.
    """
    from rip_opt.world import builtin_scenarios, load_scenario

    try:
        folder = Path(name_or_path).is_dir()
    except (OSError, ValueError):  # a name too long for the file system, a NUL byte: the loader explains
        folder = False
    if folder:
        raise ScenarioError(f"{name_or_path!r} is a folder, not a scenario file; give the path of a .toml file "
                            "in it or a built-in scenario name (rip-opt list)")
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
