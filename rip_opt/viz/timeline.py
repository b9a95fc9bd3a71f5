"""A mission as a timeline: what the viewers (HTML, MCAP) show at each time, from a result's public fields.

:func:`mission_timeline` reads a :class:`~rip_opt.sim.result.MissionResult` and its scenario and derives
what the trace does not store itself:

* **range scans** — recomputed at each trace pose with the simulator's sensor model
  (:func:`rip_opt.reactive.range_sensor.simulate_range_scan` against the true obstacles and the
  objects not held), which is deterministic, so the scan equals the one the robot had;
* **when each sensed obstacle appeared** — the first trace time at which a ray of that scan hits the
  obstacle's true geometry (the trace keeps only the final shape the robot built of it);
* **the task's progress over time** — the task's :class:`~rip_opt.symbolic.SymbolicController`
  replayed on the executed word (``report_success`` for the symbolic actions, ``execute`` for the
  Fix-mode steps, ``report_failure`` for the failed actions), giving after each step the remaining
  plan (the obligations a user reads: the atoms still to make true), whether the word so far is
  accepted, and the set of Büchi states; a result without an executed word replays its symbolic
  actions and skips Fix mode.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Point
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import RipOptError, ScenarioError, TaskInfeasible
from rip_opt.sim.result import MissionResult
from rip_opt.world.scenario import Scenario, load_scenario

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class TimelineEvent:
    """One event on the mission's timeline.

    ``kind`` is ``"action_start"``, ``"action_end"``, ``"plan"``, ``"replan"``, ``"fix"``, ``"brake"``
    (the safety filter's answer was refused) or ``"collision"``; ``level`` is ``"info"``, ``"warning"``
    (replanning, Fix mode, braking) or ``"error"`` (a failed action, a collision).
    """

    time: float
    kind: str
    level: str
    text: str
    position: tuple[float, float] | None = None


@dataclass(frozen=True)
class SensedShape:
    """A sensed unknown obstacle: the shape the robot built of it and the first time a ray hit it."""

    name: str
    vertices: np.ndarray
    first_seen: float


@dataclass(frozen=True)
class AutomatonStep:
    """The task's progress from ``time`` on, after the step ``after``.

    ``todo`` and ``cycle`` are the atoms of the symbolic controller's remaining plan (the actions still
    to do once, then those to repeat forever; an empty ``cycle`` means the robot may idle once ``todo``
    is done); ``satisfied`` is whether the executed word is accepted: the prefix is done and, for a
    task to repeat, the cycle was completed at least once (``SymbolicController.is_satisfied``);
    ``infeasible`` is set when no plan is left.  ``states`` are the Büchi states (sorted labels) and
    ``holding`` the gripper.
    """

    time: float
    states: tuple[str, ...]
    holding: str | None
    after: str
    todo: tuple[str, ...] = ()
    cycle: tuple[str, ...] = ()
    satisfied: bool = False
    infeasible: bool = False

    def obligations(self) -> str:
        """The remaining obligations in words: what is still to do, or that the task is satisfied."""
        if self.infeasible:
            return "no plan left: the task cannot be satisfied any more"
        repeat = f"repeat {' → '.join(self.cycle)}" if self.cycle else ""
        if self.satisfied:
            return ("task satisfied: the executed word is accepted"
                    + (f"; keep going: {repeat}" if repeat else ""))
        if self.todo:
            return "still to do: " + " → ".join(self.todo) + (f", then {repeat}" if repeat else "")
        return f"still to do: {repeat}" if repeat else "nothing left to do"


@dataclass(frozen=True)
class Scan:
    """One range scan: world-frame ray ``angles``, ``ranges`` (``max_range`` where nothing was hit)."""

    time: float
    angles: np.ndarray
    ranges: np.ndarray
    hit_index: np.ndarray
    max_range: float


@dataclass(frozen=True, eq=False)
class MissionTimeline:
    """Everything the viewers draw, indexed by time (see the module docstring for what is derived).

    Attributes
    ----------
    scenario : Scenario
        The scenario the mission ran on.
    result : MissionResult
        The run itself.
    scans : tuple of Scan
        The range scans recomputed at the trace samples.
    sensed : tuple of SensedShape
        The sensed unknown obstacles with the time each was first hit by a ray.
    automaton : tuple of AutomatonStep
        The task's progress after each step of the executed word: the actions still to do, acceptance,
        the automaton states (empty when the task cannot be replayed).
    events : tuple of TimelineEvent
        Actions, planner calls, replanning, Fix, braking and collision events in time order.
    """

    scenario: Scenario
    result: MissionResult
    scans: tuple[Scan, ...]
    sensed: tuple[SensedShape, ...]
    automaton: tuple[AutomatonStep, ...]
    events: tuple[TimelineEvent, ...]


def resolve_scenario(result: MissionResult, scenario: Scenario | str | None) -> Scenario:
    """The scenario of ``result``: ``scenario`` when given, else the built-in or TOML named by the result.

    Raises
    ------
    ScenarioError
        When ``scenario`` is None and ``result.scenario`` names no built-in scenario or file.
    """
    if isinstance(scenario, Scenario):
        return scenario
    name = result.scenario if scenario is None else scenario
    try:
        return load_scenario(name)
    except ScenarioError as exc:
        raise ScenarioError(f"cannot find the scenario {name!r} of this result ({exc}); pass scenario=... "
                            "(the Scenario object or the TOML path the mission ran on)") from exc


def rings(geometry: BaseGeometry) -> list[np.ndarray]:
    """Exterior rings ``(n, 2)`` (without the closing vertex) of a polygon or multipolygon."""
    out = []
    for poly in getattr(geometry, "geoms", [geometry]):
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        out.append(np.asarray(poly.exterior.coords)[:-1, :2])
    return out


def compute_scans(scenario: Scenario, result: MissionResult, stride: int = 1) -> tuple[Scan, ...]:
    """The range scans at every ``stride``-th trace sample (true obstacles and the objects not held).

    Parameters
    ----------
    scenario : Scenario
        The scenario the mission ran on (true world, sensing range, number of rays).
    result : MissionResult
        The run; its trace gives the poses, the object positions and which object was held.
    stride : int
        Keep one trace sample in ``stride`` (1 = all).

    Returns
    -------
    tuple of Scan
        One scan per kept sample, in time order.
    """
    from rip_opt.reactive.range_sensor import simulate_range_scan

    trace = result.trace
    if stride < 1:
        raise ScenarioError(f"stride must be a positive integer, got {stride}")
    obstacles = [o.geometry for o in scenario.all_obstacles]
    radii = np.array([o.radius for o in scenario.objects])
    n_rays, max_range = scenario.controller.n_rays, scenario.robot.sensing_range
    scans = []
    for k in range(0, trace.times.shape[0], stride):
        held = int(trace.holding[k]) if trace.holding.size else -1
        disks = [Point(c).buffer(r, quad_segs=16) for j, (c, r) in enumerate(zip(trace.object_positions[k], radii,
                                                                                   strict=True)) if j != held]
        scan = simulate_range_scan(trace.poses[k], [*obstacles, *disks], n_rays, max_range)
        scans.append(Scan(float(trace.times[k]), np.asarray(scan.angles), np.asarray(scan.ranges),
                          np.asarray(scan.hit_index), float(scan.max_range)))
    return tuple(scans)


def _sensed(scenario: Scenario, result: MissionResult, scans: tuple[Scan, ...]) -> tuple[SensedShape, ...]:
    offset = len(scenario.workspace.obstacles)
    first: dict[str, float] = {}
    for scan in scans:
        for idx in np.unique(scan.hit_index[scan.hit_index >= offset]):
            k = int(idx) - offset
            if k < len(scenario.unknown_obstacles):
                first.setdefault(scenario.unknown_obstacles[k].name, scan.time)
    end = float(result.trace.times[-1]) if result.trace.times.size else 0.0
    return tuple(SensedShape(name, np.asarray(vertices, dtype=float), first.get(name, end))
                 for name, vertices in result.trace.sensed_obstacles)


def _state_labels(states: object) -> tuple[str, ...]:
    """Sorted labels of a set of automaton states (ints when explicit, structured when built lazily)."""
    items = list(states)  # type: ignore[call-overload]
    try:
        items.sort()
    except TypeError:
        items.sort(key=str)
    return tuple(str(q) for q in items)


def _replay_steps(result: MissionResult) -> list[tuple[float, str, frozenset[str] | None, bool, bool]]:
    """``(time, label, letter, fix, success)`` in execution order.

    With an executed word in the result, its letters (Fix steps included) are the successful steps
    and the failed symbolic actions are added at their end times; without one, the symbolic actions
    of the action log are replayed and Fix-mode actions are skipped.
    """
    word = tuple(getattr(result, "word", ()) or ())
    steps: list[tuple[float, str, frozenset[str] | None, bool, bool]] = []
    if word:
        for w in word:
            letter = frozenset(w.letter)
            label = ", ".join(sorted(letter)) or "∅"
            steps.append((float(w.time), label + (" [Fix]" if w.fix else ""), letter, bool(w.fix), True))
        steps += [(a.end_time, a.atom, None, False, False) for a in result.actions if not a.success and not a.fix]
    else:
        steps += [(a.end_time, a.atom, None, False, a.success) for a in result.actions if not a.fix]
    steps.sort(key=lambda step: step[0])
    return steps


def _automaton(scenario: Scenario, result: MissionResult) -> tuple[AutomatonStep, ...]:
    from rip_opt.symbolic import Action, SymbolicController
    from rip_opt.symbolic import controller as controller_module

    try:
        controller = SymbolicController(scenario.task, scenario.object_names, scenario.region_names)
    except RipOptError as exc:
        logger.info("no automaton replay: %s", exc)
        return ()
    word_step = getattr(controller_module, "WordStep", None)
    execute = getattr(controller, "execute", None)

    def step(time: float, after: str, infeasible: bool = False) -> AutomatonStep:
        states, holding = _state_labels(controller.states), controller.holding
        if infeasible:
            return AutomatonStep(time, states, holding, after, infeasible=True)
        plan = controller.plan()
        return AutomatonStep(time, states, holding, after, tuple(a.atom for a in plan.prefix),
                             tuple(a.atom for a in plan.cycle), controller.is_satisfied())

    steps = [step(0.0, "start")]
    for time, label, letter, fix, success in _replay_steps(result):
        atom = next(iter(letter)) if letter else label
        action = Action.from_atom(atom)
        try:
            if fix or (letter is not None and action is None):
                if execute is None or word_step is None:
                    continue  # a controller without Fix-step tracking: the step cannot be replayed
                held = action.obj if action is not None and action.kind == "grasp" else None
                execute(word_step(letter, held))
            elif action is None:
                continue
            elif success:
                controller.report_success(action)
            else:
                controller.report_failure(action)
        except TaskInfeasible as exc:
            logger.info("automaton replay: no plan left after %s: %s", label, exc)
            steps.append(step(time, label if success else f"{label} (failed)", infeasible=True))
            break
        except RipOptError as exc:
            logger.info("automaton replay stopped at %s: %s", label, exc)
            break
        steps.append(step(time, label if success else f"{label} (failed)"))
    return tuple(steps)


def _text(value: object) -> str:
    """An enum's value (statuses, conditions, kinds are ``str`` enums) or the string itself."""
    return str(getattr(value, "value", value))


def _running(result: MissionResult, time: float) -> int:
    """Index of the latest-started action running at ``time`` (−1 when none)."""
    running = [a.index for a in result.actions if a.start_time <= time + 1e-9 and time <= a.end_time + 1e-9]
    return max(running) if running else -1


def _events(result: MissionResult) -> tuple[TimelineEvent, ...]:
    """Every event, in causal order: by time, and at one instant by the action it belongs to (the action
    log's order: an action ends before the next starts, a Fix action starts inside the one it helps)
    and, within one action, start, Fix mode's reason, replanning, the planner call it causes, end."""
    keyed: list[tuple[tuple[float, int, int], TimelineEvent]] = []

    def add(index: int, phase: int, event: TimelineEvent) -> None:
        keyed.append(((round(event.time, 6), index, phase), event))

    for a in result.actions:
        tag = " [Fix]" if a.fix else ""
        add(a.index, 0, TimelineEvent(a.start_time, "action_start", "info", f"start {a.atom}{tag}"))
        verdict = "done" if a.success else f"FAILED: {a.reason}"
        add(a.index, 6, TimelineEvent(a.end_time, "action_end", "info" if a.success else "error",
                                      f"{a.atom}{tag} {verdict}"))
        for p in a.plans:
            add(a.index, 3, TimelineEvent(p.time, "plan", "info",
                                          f"plan for {p.object}: {_text(p.status)}, {p.n_waypoints} waypoints, "
                                          f"cost {p.final_cost:.4g} ({p.source})"))
        for ev in a.replans:
            add(a.index, 2, TimelineEvent(ev.time, "replan", "warning",
                                          f"replan for {ev.object} ({_text(ev.condition)}) at waypoint "
                                          f"{ev.waypoint_index}: {ev.detail}",
                                          (float(ev.position[0]), float(ev.position[1]))))
    owned = {id(ev) for a in result.actions for ev in a.replans}
    for ev in result.replans:  # replanning events the action log does not hold (none expected)
        if id(ev) not in owned:
            add(_running(result, ev.time), 2, TimelineEvent(
                ev.time, "replan", "warning", f"replan for {ev.object} ({_text(ev.condition)}) at waypoint "
                f"{ev.waypoint_index}: {ev.detail}", (float(ev.position[0]), float(ev.position[1]))))
    for fx in result.fixes:
        add(_running(result, fx.time), 1, TimelineEvent(
            fx.time, "fix", "warning", f"Fix mode: move {fx.blocker} from ({fx.start[0]:.2f}, {fx.start[1]:.2f}) to "
            f"({fx.destination[0]:.2f}, {fx.destination[1]:.2f}) so {fx.blocked_action} can go on: {fx.reason}",
            (float(fx.start[0]), float(fx.start[1]))))
    for brake in getattr(result, "brakes", ()):
        add(_running(result, brake.time), 4, TimelineEvent(
            brake.time, "brake", "warning", f"safety filter answer refused ({_text(brake.filter_status)}): braked",
            (float(brake.position[0]), float(brake.position[1]))))
    collision = getattr(result, "collision", None)
    if collision is not None:
        add(_running(result, collision.time), 5, TimelineEvent(
            collision.time, "collision", "error", f"COLLISION: {collision.describe()}",
            (float(collision.position[0]), float(collision.position[1]))))
    keyed.sort(key=lambda item: item[0])
    return tuple(event for _, event in keyed)


def mission_timeline(result: MissionResult, scenario: Scenario | str | None = None,
                     scan_stride: int = 1) -> MissionTimeline:
    """Collect what the viewers show of ``result`` (see the module docstring).

    Parameters
    ----------
    result : MissionResult
        The run (from :func:`rip_opt.run_mission`).
    scenario : Scenario or str, optional
        The scenario it ran on; by default the built-in scenario named ``result.scenario``.
    scan_stride : int
        Keep the range scan of one trace sample in ``scan_stride``.

    Returns
    -------
    MissionTimeline
        Scans, sensed shapes with their first-seen times, automaton steps and the event list.

    Raises
    ------
    ScenarioError
        When the scenario cannot be found or the result has an empty trace.
    """
    scen = resolve_scenario(result, scenario)
    if result.trace.times.size == 0:
        raise ScenarioError(f"the result of {result.scenario!r} has an empty trace ({result.status}: "
                            f"{result.reason}); there is nothing to show")
    scans = compute_scans(scen, result, scan_stride)
    return MissionTimeline(scenario=scen, result=result, scans=scans, sensed=_sensed(scen, result, scans),
                           automaton=_automaton(scen, result), events=_events(result))


def belief_ellipse(mean: np.ndarray, cov: np.ndarray, n_sigma: float = 3.0) -> tuple[float, float, float, float, float]:
    """``(cx, cy, a, b, angle)`` of the ``n_sigma`` ellipse of a 2×2 covariance: semi-axes ``a ≥ b`` (m), angle (rad)
    of the major axis, from ``Σ = V diag(λ) Vᵀ``: ``a = n √λ_max``, ``b = n √λ_min``."""
    vals, vecs = np.linalg.eigh(np.asarray(cov, dtype=float))
    vals = np.clip(vals, 0.0, None)
    angle = float(np.arctan2(vecs[1, 1], vecs[0, 1]))
    return (float(mean[0]), float(mean[1]), float(n_sigma * np.sqrt(vals[1])), float(n_sigma * np.sqrt(vals[0])),
            angle)
