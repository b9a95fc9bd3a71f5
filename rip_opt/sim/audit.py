"""Independent checks of a finished mission, for tests and benchmarks (issues 11 and 14).

* :func:`trace_clearance`: the minimum clearance recomputed from the trace alone with plain shapely
  distances against the true geometry: every sampled robot disk ``B(x_t, r)`` and, while an object is
  held, its disk ``B(c_t, ρ_i)``, against the boundary (``±dist(c, ∂Ω) − R``), every true obstacle
  (``dist(c, O) − R``, 0 inside, so any overlap shows as ``≤ −R``) and every object not held.
* :func:`word_satisfies`: whether the executed word read as ``w · ∅^ω`` satisfies the task, by the
  textbook semantics of LTL on a lasso (positions ``0..L−1``, the successor of the last one the loop
  start; ``U`` the least and ``R`` the greatest fixpoint of its unfolding), written apart from the
  automaton pipeline the runner uses.
* :func:`recurrence_satisfies`: the reading of a recurrence task (``GF …``) the robot claims when it
  stops after ``n`` passes through a cycle: some split ``w = u · c · t`` with ``c ≠ ε`` and ``t`` a
  prefix of ``c^ω`` (a pass in progress) such that ``u · c^ω`` satisfies the task — the robot could go
  on repeating ``c`` forever and the word it has executed is a prefix of that run.  Found by trying
  every split (``O(L²)`` lasso evaluations), again apart from the automaton.
* :func:`word_from_trace`: the executed word read off the trace alone (gripper transitions and where the
  object really was when put down), to compare with the word the robot reports.
* :func:`is_false_success`: a success whose word neither reading accepts, or whose trace collides.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely

from rip_opt.sim.result import MissionResult
from rip_opt.symbolic import ast
from rip_opt.symbolic.parser import parse_ltl
from rip_opt.world.scenario import Scenario


def trace_clearance(scenario: Scenario, result: MissionResult) -> float:
    """Minimum clearance over the trace (module docstring); ``inf`` for an empty trace."""
    trace = result.trace
    if len(trace.times) == 0:
        return float("inf")
    r = scenario.robot.radius
    radii = np.array([o.radius for o in scenario.objects])
    outline = scenario.workspace.boundary_geometry
    geoms = [o.geometry for o in scenario.all_obstacles]
    held = trace.holding >= 0
    rows = np.flatnonzero(held)
    bodies = [(trace.poses[:, :2], np.full(len(trace.times), r), trace.holding)]
    if rows.size:
        bodies.append((trace.object_positions[rows, trace.holding[rows]], radii[trace.holding[rows]],
                       trace.holding[rows]))
    worst = float("inf")
    for centers, body, holding in bodies:
        pts = shapely.points(centers)
        inside = shapely.contains(outline, pts)
        wall = np.where(inside, 1.0, -1.0) * shapely.distance(outline.exterior, pts) - body
        worst = min(worst, float(np.min(wall)))
        for g in geoms:
            worst = min(worst, float(np.min(shapely.distance(g, pts) - body)))
        for j in range(len(radii)):
            free = holding != j
            if np.any(free):
                obj = trace.object_positions[:, j] if centers.shape[0] == len(trace.times) else \
                    trace.object_positions[rows, j]
                gap = np.linalg.norm(centers[free] - obj[free], axis=1) - body[free] - radii[j]
                worst = min(worst, float(gap.min()))
    return worst


def _truth(node: ast.Formula, letters: Sequence[frozenset[str]], loop: int) -> list[bool]:
    n = len(letters)
    succ = [k + 1 if k + 1 < n else loop for k in range(n)]

    def fix(now: list[bool], keep: list[bool], least: bool) -> list[bool]:
        # least: x = now ∨ (keep ∧ X x) from all-false; greatest: x = now ∧ (keep ∨ X x) from all-true.
        x = [not least] * n
        for _ in range(n + 1):
            x = [(now[k] or (keep[k] and x[succ[k]])) if least else (now[k] and (keep[k] or x[succ[k]]))
                 for k in range(n)]
        return x

    def go(f: ast.Formula) -> list[bool]:
        if isinstance(f, ast.TrueConst):
            return [True] * n
        if isinstance(f, ast.FalseConst):
            return [False] * n
        if isinstance(f, ast.Atom):
            return [f.name in letter for letter in letters]
        if isinstance(f, ast.Not):
            return [not v for v in go(f.operand)]
        if isinstance(f, ast.Next):
            inner = go(f.operand)
            return [inner[succ[k]] for k in range(n)]
        if isinstance(f, ast.Finally):
            return fix(go(f.operand), [True] * n, least=True)
        if isinstance(f, ast.Globally):
            return fix(go(f.operand), [False] * n, least=False)
        if not isinstance(f, ast.Binary):
            raise TypeError(f"unknown formula node {type(f).__name__}")
        left, right = go(f.left), go(f.right)
        if isinstance(f, ast.And):
            return [a and b for a, b in zip(left, right, strict=True)]
        if isinstance(f, ast.Or):
            return [a or b for a, b in zip(left, right, strict=True)]
        if isinstance(f, ast.Implies):
            return [(not a) or b for a, b in zip(left, right, strict=True)]
        if isinstance(f, ast.Iff):
            return [a == b for a, b in zip(left, right, strict=True)]
        if isinstance(f, ast.Until):
            return fix(right, left, least=True)
        if isinstance(f, ast.Release):
            return fix(right, left, least=False)
        raise TypeError(f"unknown formula node {type(f).__name__}")

    return go(node)


def word_satisfies(task: str, letters: Sequence[frozenset[str]]) -> bool:
    """Whether ``letters · ∅^ω`` satisfies ``task`` (module docstring)."""
    word = [frozenset(x) for x in letters] + [frozenset()]
    return _truth(parse_ltl(task), word, len(word) - 1)[0]


def recurrence_satisfies(task: str, letters: Sequence[frozenset[str]]) -> bool:
    """Whether some split ``letters = u · c · t`` (``c ≠ ε``, ``t`` a prefix of ``c^ω``) has ``u · c^ω ⊨ task``."""
    formula = parse_ltl(task)
    word = [frozenset(x) for x in letters]
    n = len(word)
    for end in range(n, 0, -1):
        for start in range(end - 1, -1, -1):
            cycle = word[start:end]
            if any(word[end + i] != cycle[i % len(cycle)] for i in range(n - end)):
                continue
            if _truth(formula, word[:end], start)[0]:
                return True
    return False


def task_accepts(task: str, letters: Sequence[frozenset[str]]) -> bool:
    """:func:`word_satisfies` or :func:`recurrence_satisfies`: the executed word is a run of the task."""
    return word_satisfies(task, letters) or recurrence_satisfies(task, letters)


def word_from_trace(scenario: Scenario, result: MissionResult) -> tuple[frozenset[str], ...]:
    """The executed word rebuilt from the trace alone: a sample holding object ``o`` after one holding
    nothing is ``{grasp(o)}``; one holding nothing after one holding ``o`` is ``{release(o, r)}`` when the
    object's true centre then lies in region ``r``, else ``∅`` (the robot's letters, read off the truth)."""
    trace = result.trace
    letters: list[frozenset[str]] = []
    regions = scenario.workspace.regions
    for k in range(1, len(trace.times)):
        before, after = int(trace.holding[k - 1]), int(trace.holding[k])
        if before == after:
            continue
        if before >= 0:
            name = trace.object_names[before]
            x, y = (float(v) for v in trace.object_positions[k, before])
            inside = [r.name for r in regions if r.geometry.covers(shapely.points(x, y))]
            letters.append(frozenset({f"release({name}, {inside[0]})"}) if inside else frozenset())
        if after >= 0:
            letters.append(frozenset({f"grasp({trace.object_names[after]})"}))
    return tuple(letters)


def is_false_success(scenario: Scenario, result: MissionResult) -> bool:
    """A reported success whose word neither reading accepts, or whose trace has negative clearance."""
    if not result.success:
        return False
    task = result.task or scenario.task  # the task that ran (a task= override replaces the scenario's)
    return not task_accepts(task, result.letters) or trace_clearance(scenario, result) < 0.0
