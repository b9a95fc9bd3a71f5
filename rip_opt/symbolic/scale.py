"""Task families for the controller's scale study, and its first-action figures.

Families over ``n`` objects ``m1…mn`` and ``n`` regions ``l1…ln``:

* ``pick-and-place``: ``∧_i F(grasp(mi) & F release(mi, li))``;
* ``rotate``: ``∧_i F(grasp(mi) & F release(mi, l(i mod n + 1)))`` (object ``i`` to region ``i + 1``);
* ``mixed``: pick-and-place with a safety part ``∧_i G !release(mi, l(i mod n + 1))`` (``n ≥ 2``);
* ``coverage``: ``∧_i F grasp(mi)`` (every object picked up once; ``2n − 1`` actions).

:func:`first_action_figures` measures the time from the controller's construction to its first
``next_action()`` and, in a second run under :mod:`tracemalloc`, the peak memory allocated by it.
"""

from __future__ import annotations

import time
import tracemalloc
from typing import Any

from rip_opt.errors import TaskError

SCALE_FAMILIES = ("pick-and-place", "rotate", "mixed", "coverage")


def scale_task(family: str, n: int) -> tuple[str, list[str], list[str]]:
    """(task, objects, regions) of a scale-study family at size ``n``."""
    if family not in SCALE_FAMILIES or not isinstance(n, int) or n < 1 or (family == "mixed" and n < 2):
        raise TaskError(f"unknown scale task {family!r} of size {n!r}; use one of {SCALE_FAMILIES} with n >= 1 "
                        "(n >= 2 for mixed)")
    objects = [f"m{i}" for i in range(1, n + 1)]
    regions = [f"l{i}" for i in range(1, n + 1)]
    target = (lambda i: i % n + 1) if family == "rotate" else (lambda i: i)
    parts = [f"F(grasp(m{i}) & F release(m{i}, l{target(i)}))" for i in range(1, n + 1)]
    if family == "coverage":
        parts = [f"F grasp(m{i})" for i in range(1, n + 1)]
    if family == "mixed":
        parts += [f"G !release(m{i}, l{i % n + 1})" for i in range(1, n + 1)]
    return " & ".join(parts), objects, regions


def first_action_figures(family: str, n: int, method: str = "auto") -> dict[str, Any]:
    """Seconds to the first action, peak traced memory [MB], the method used and the plan length."""
    from rip_opt.symbolic.controller import SymbolicController

    task, objects, regions = scale_task(family, n)
    start = time.perf_counter()
    controller = SymbolicController(task, objects, regions, method=method)
    first = controller.next_action()
    seconds = time.perf_counter() - start
    tracemalloc.start()
    try:
        SymbolicController(task, objects, regions, method=method).next_action()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return {"first_action_s": seconds, "peak_mb": peak / 2**20, "method": controller.method.value,
            "first_action": str(first), "plan_actions": len(controller.plan().prefix)}
