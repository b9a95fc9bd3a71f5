"""The locked test environment (``.ci/test.lock``) agrees with ``pyproject.toml``.

The library keeps version ranges for its users; the README's test command and CI install the lock, a
universal resolution pinned with hashes (``.ci/lock`` refreshes it).  These checks fail when the two
drift apart: a dependency added to ``pyproject.toml`` and not locked, a pin outside its range, or a
package locked as a direct requirement that ``pyproject.toml`` no longer asks for.  They read both files
only (no resolver, no network), for each Python the project supports.
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from packaging.markers import Marker
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[2]
LOCK = ROOT / ".ci" / "test.lock"
BUILD = ROOT / ".ci" / "build-requirements.in"
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
PROJECT = canonicalize_name(PYPROJECT["project"]["name"])
#: The Pythons the lock must serve (``requires-python = ">=3.10"``), on Linux.
PYTHONS = ("3.10", "3.11", "3.12", "3.13")


@dataclass(frozen=True)
class Pin:
    """One entry of the lock: ``name==version`` under ``marker``, required ``via`` these sources."""

    name: str
    version: Version
    marker: Marker | None
    via: tuple[str, ...]
    hashes: int


def _environment(python: str) -> dict[str, str]:
    return {"python_version": python, "python_full_version": f"{python}.0", "sys_platform": "linux",
            "platform_system": "Linux", "os_name": "posix", "implementation_name": "cpython",
            "platform_python_implementation": "CPython", "platform_machine": "x86_64", "extra": ""}


def _pins() -> list[Pin]:
    """The lock's entries, parsed from uv's requirements format (``--annotation-style split``)."""
    pins: list[Pin] = []
    lines = LOCK.read_text(encoding="utf-8").splitlines()
    k = 0
    while k < len(lines):
        head = re.match(r"^([A-Za-z0-9._-]+)==([^ ;\\]+)(?: ; (.*?))? \\$", lines[k])
        k += 1
        if head is None:
            continue
        hashes, via = 0, []
        while k < len(lines) and lines[k].startswith("    "):
            text = lines[k].strip()
            if text.startswith("--hash="):
                hashes += 1
            elif text.startswith("# via "):
                via.append(text[len("# via "):])
            elif text.startswith("#   "):
                via.append(text[len("#   "):])
            k += 1
        marker = Marker(head.group(3)) if head.group(3) else None
        pins.append(Pin(canonicalize_name(head.group(1)), Version(head.group(2)), marker, tuple(via), hashes))
    return pins


def _direct_requirements() -> list[Requirement]:
    """The requirements of the ``test`` extra with the project's own extras expanded, plus the build tools."""
    extras = PYPROJECT["project"]["optional-dependencies"]
    out = [Requirement(r) for r in PYPROJECT["project"]["dependencies"]]
    todo, seen = ["test"], set()
    while todo:
        extra = todo.pop()
        if extra in seen:
            continue
        seen.add(extra)
        for text in extras[extra]:
            req = Requirement(text)
            if canonicalize_name(req.name) == PROJECT:
                todo.extend(req.extras)
            else:
                out.append(req)
    for line in BUILD.read_text(encoding="utf-8").splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            out.append(Requirement(line.strip()))
    return out


PINS = _pins()


def _pinned(name: str, python: str) -> list[Pin]:
    env = _environment(python)
    return [p for p in PINS if p.name == canonicalize_name(name) and (p.marker is None or p.marker.evaluate(env))]


def test_the_lock_parses_and_pins_every_entry_with_hashes() -> None:
    assert len(PINS) > 50
    assert all(p.hashes >= 1 for p in PINS), [p.name for p in PINS if p.hashes == 0]
    assert all(p.via for p in PINS), [p.name for p in PINS if not p.via]


@pytest.mark.parametrize("python", PYTHONS)
def test_every_dependency_of_pyproject_is_locked_within_its_range(python: str) -> None:
    env = _environment(python)
    problems = []
    for req in _direct_requirements():
        if req.marker is not None and not req.marker.evaluate(env):
            continue
        pins = _pinned(req.name, python)
        if len(pins) != 1:
            problems.append(f"{req.name}: {len(pins)} pins for Python {python} (run .ci/lock)")
        elif not req.specifier.contains(pins[0].version, prereleases=True):
            problems.append(f"{req.name}: locked {pins[0].version} is outside {req.specifier} (run .ci/lock)")
    assert not problems, problems


def test_every_locked_package_is_asked_for_by_pyproject_or_another_locked_package() -> None:
    """A direct pin (``via rip-opt (pyproject.toml)``) must be a dependency of pyproject.toml or of the build
    tools; any other pin must be required by a package that is itself locked."""
    direct = {canonicalize_name(r.name) for r in _direct_requirements()}
    locked = {p.name for p in PINS}
    problems = []
    for pin in PINS:
        for source in pin.via:
            if source.endswith("(pyproject.toml)") or source == "-r .ci/build-requirements.in":
                if pin.name not in direct:
                    problems.append(f"{pin.name} is locked as a direct dependency that pyproject.toml dropped")
            elif canonicalize_name(source.split(" ")[0].split("[")[0]) not in locked:
                problems.append(f"{pin.name} is locked via {source!r}, which is not locked itself")
    assert not problems, problems


def test_this_parser_sees_a_drifted_pin() -> None:
    """The checks above can fail: a range the locked numpy does not meet is reported."""
    numpy = _pinned("numpy", "3.11")[0]
    assert not Requirement(f"numpy>{numpy.version}").specifier.contains(numpy.version)
    assert Requirement("numpy>=1.26").specifier.contains(numpy.version)
