"""Lazy re-exports for a package ``__init__`` (PEP 562): names load from their modules on first use.

``__getattr__, __dir__ = lazy_exports(__name__, {"name": "module.path", …})`` in a package makes
``package.name`` import ``module.path`` the first time it is read and keeps the value in the
package's namespace, so later reads cost nothing; ``dir(package)`` lists the lazy names too.
Standard library only, so any package may use it.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(package: str, exports: Mapping[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package`` for the lazy ``exports`` (name → module)."""
    names = dict(exports)

    def get_attribute(name: str) -> Any:
        module_name = names.get(name)
        if module_name is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module_name), name)
        vars(sys.modules[package])[name] = value
        return value

    def list_names() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(names))

    return get_attribute, list_names


__all__ = ["lazy_exports"]
