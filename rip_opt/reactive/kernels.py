"""The control period's compiled loops, when the install built them (docs/concepts/reactive-control.md#compiled-loops).

``rip_opt/reactive/_kernels.c`` holds plain-float loops of the period's computations: the range sensor's ray
hits and disk terms (:mod:`rip_opt.reactive.range_sensor`), the signed distances to stacked polygons
(:mod:`rip_opt.reactive.distance`), the local free space's set-up and half-plane clips and the unicycle law's
convex cell (:mod:`rip_opt.reactive.local_freespace`), the field's obstacle points and the barrier rows
(:mod:`rip_opt.reactive.controller`) and Rvachev's conjunction (:mod:`rip_opt.reactive.switches`).  Each loop
performs the same IEEE operations in the same order as the numpy or plain-Python code beside it (built without
fused multiply-adds; matrix products stay in numpy), so both give the same floats and that code is the
reference the tests compare the loops with.

:data:`KERNELS` is the extension module, or ``None`` when it was not built (no C compiler at install: the
extension is optional) or when the environment variable ``RIP_OPT_PURE_PYTHON`` is set to a non-empty value
other than ``0`` (to time or check the numpy code).  It is read once, at import.
"""

from __future__ import annotations

import logging
import os
from types import ModuleType

_log = logging.getLogger(__name__)

PURE_PYTHON_VARIABLE = "RIP_OPT_PURE_PYTHON"
"""Set to a non-empty value other than ``0``, the numpy code runs even when the compiled loops are built."""


def _load() -> ModuleType | None:
    if os.environ.get(PURE_PYTHON_VARIABLE, "") not in ("", "0"):
        return None
    try:
        from rip_opt.reactive import _kernels
    except ImportError:
        _log.debug("compiled loops not built: the numpy code runs (the same floats, slower)")
        return None
    return _kernels


KERNELS: ModuleType | None = _load()
