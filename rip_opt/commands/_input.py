"""Input paths of the commands: a scenario argument checked before the scenario loader reads it."""

from __future__ import annotations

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
    from rip_opt.world import load_scenario

    try:
        folder = Path(name_or_path).is_dir()
    except (OSError, ValueError):  # a name too long for the file system, a NUL byte: the loader explains
        folder = False
    if folder:
        raise ScenarioError(f"{name_or_path!r} is a folder, not a scenario file; give the path of a .toml file "
                            "in it or a built-in scenario name (rip-opt list)")
    return load_scenario(name_or_path)
