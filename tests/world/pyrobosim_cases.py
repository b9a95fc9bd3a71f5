"""The pyrobosim worlds the tests load (shared by test_pyrobosim_worlds.py and test_pyrobosim_missions.py, which
skip when pyrobosim is not installed before importing this)."""

from __future__ import annotations

import functools
import os
from pathlib import Path

import pyrobosim

from rip_opt.world.pyrobosim_world import PyrobosimImport, PyrobosimOptions, import_pyrobosim_world, read_pyrobosim

DATA = Path(os.path.dirname(pyrobosim.__file__)) / "data"
PACKAGED = ("test_world", "test_world_multirobot", "pddlstream_simple_world", "roscon_2024_workshop_world")
TASK = "F(grasp(apple0) & F release(apple0, table0))"


@functools.lru_cache(maxsize=16)
def imported_world(name: str, seed: int = 0, task: str = "true") -> PyrobosimImport:
    """Packaged world ``name`` imported as a scenario with ``task`` and ``seed`` (cached)."""
    return import_pyrobosim_world(DATA / f"{name}.yaml", PyrobosimOptions(task=task, seed=seed))


def pyrobosim_world(name: str, seed: int = 0) -> object:
    """The world file ``name`` as pyrobosim's own loader reads it."""
    return read_pyrobosim(DATA / name, seed)
