"""The distribution ships every package of the source tree.

An editable install finds subpackages on disk whether or not pyproject lists them; a wheel built for
a user holds only the listed ones.  The reference here is the source tree itself: every folder below
``rip_opt/`` (and ``formulations/``) with an ``__init__.py`` must be a listed package.
"""

from __future__ import annotations

import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[2]


def _packages_on_disk() -> set[str]:
    found = set()
    for init in (ROOT / "rip_opt").rglob("__init__.py"):
        rel = init.parent.relative_to(ROOT)
        found.add(".".join(rel.parts))
    for init in (ROOT / "formulations").rglob("__init__.py"):
        rel = init.parent.relative_to(ROOT / "formulations")
        found.add(".".join(("rip_opt", "formulations", *rel.parts)))
    return found


def test_every_package_on_disk_is_listed_in_pyproject() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    listed = set(config["tool"]["setuptools"]["packages"])
    missing = sorted(_packages_on_disk() - listed)
    assert not missing, f"add these packages to [tool.setuptools] packages in pyproject.toml: {missing}"


def test_every_listed_package_exists() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    listed = set(config["tool"]["setuptools"]["packages"])
    stale = sorted(listed - _packages_on_disk())
    assert not stale, f"pyproject.toml lists packages that do not exist: {stale}"


def test_every_data_file_is_covered_by_package_data() -> None:
    """Non-Python files inside packages (scenarios, py.typed, stubs) must match a package-data pattern;
    an extension module's C sources and the library built from them are the build's own."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = config["tool"]["setuptools"].get("package-data", {})
    extension_sources = {ROOT / source for ext in config["tool"]["setuptools"].get("ext-modules", [])
                         for source in ext["sources"]}
    uncovered = []
    for path in (ROOT / "rip_opt").rglob("*"):
        if not path.is_file() or path.suffix in {".py", ".pyc", ".so", ".pyd"} or "__pycache__" in path.parts:
            continue
        if path in extension_sources:
            continue
        package = ".".join(path.parent.relative_to(ROOT).parts)
        globs = patterns.get(package, [])
        if not any(path.match(g) for g in globs):
            uncovered.append(str(path.relative_to(ROOT)))
    assert not uncovered, f"add package-data patterns for: {uncovered}"


def test_every_extension_source_exists_and_has_its_stub() -> None:
    """An optional extension needs its sources in the tree and a stub beside them (mypy checks the callers
    on a machine that did not build it), and the stub must ship with the package."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = config["tool"]["setuptools"].get("package-data", {})
    for ext in config["tool"]["setuptools"].get("ext-modules", []):
        package, _, leaf = ext["name"].rpartition(".")
        assert all((ROOT / source).is_file() for source in ext["sources"]), ext
        stub = ROOT / Path(*package.split(".")) / f"{leaf}.pyi"
        assert stub.is_file(), f"add the stub {stub.relative_to(ROOT)}"
        assert any(stub.match(g) for g in patterns.get(package, [])), f"add {stub.name} to package-data of {package}"
