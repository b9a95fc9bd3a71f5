"""Fix mode (``DisassembleObject``, docs/concepts/reactive-control.md#fix-mode): clear a blocked release or way.

Following the paper's rearrangement run, a Fix plan for the held object ``i`` blocked by ``j`` is

    put i down at x**  →  grasp(j)  →  put j down at x***  →  grasp(i),

``x**`` and ``x***`` free spots off the path of the blocked release (:mod:`rip_opt.agent.placement`).
Every step is a letter of the task's word (docs/concepts/reactive-control.md#fix-mode): ``grasp(o)`` is
``{grasp(o)}``, a put-down with the object's centre inside region ``r`` is ``{release(o, r)}``, outside every
region ``∅``.  A Fix
plan is run only if the symbolic controller admits its letters (the task stays satisfiable from the
automaton states they lead to).  Put-down spots are chosen so their letter is certain: the object ends
within ``r + arrive_tolerance`` of the spot the combined disk is driven to, so an ``∅`` spot keeps that
distance from every region and a region spot lies in the region shrunk by it.

Plans tried, in order (the first admissible one with free spots is run; when the blocker is an object the
task already delivered, plan 2 comes first, so delivered work is undone only when no other spot exists, and
the log says so):

1. the paper's plan, both put-downs outside every region (letters ``∅, {grasp(j)}, ∅, {grasp(i)}``);
2. no Fix at all: release ``i`` at another free spot of the target region (same letter as planned; only
   the object's centre must land in the region, checked on arrival, so the region is not shrunk);
3. the blocker put down inside another region ``r'`` (``∅, {grasp(j)}, {release(j, r')}, {grasp(i)}``);
4. the held object put down inside another region ``r''`` first, the blocker outside or in ``r'``.

A movable object that blocks the way to an object to grasp (the informative planner finds a path only
with the objects ignored, and the path crosses its disk) is cleared the same way, nothing held:
``{grasp(j)}, ∅`` (:meth:`FixMode.clear_way`).

When no plan is admissible the release fails with :attr:`FailureKind.FIX_FORBIDDEN` and the reason
names the constraint ("clearing l1 needs grasp(m2), which the task forbids: …").  After a failed step
the originally held object is grasped again, so the gripper state matches what the symbolic controller
believes; when even that fails the mission is aborted.  Steps done are always executed in the symbolic
controller (a recovery put-down included), so the word it judges is the word the robot wrote.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import shapely
from shapely.geometry import Point

from rip_opt.agent.action_log import ActionLog
from rip_opt.agent.estimates import estimated_disks
from rip_opt.agent.knowledge import Knowledge
from rip_opt.agent.messages import Command, Observation
from rip_opt.agent.outcome import FailureKind, Outcome
from rip_opt.agent.placement import choose_out_of_way_spot, choose_release_spot, choose_spot_in_region
from rip_opt.agent.records import ActionKind, ActionRecord, FixEvent
from rip_opt.agent.routing import blocking_object
from rip_opt.agent.sensed_map import SensedMap
from rip_opt.belief import Belief
from rip_opt.errors import RipOptError
from rip_opt.symbolic import SymbolicController
from rip_opt.symbolic.controller import WordStep
from rip_opt.world.scenario import RobotSpec
from rip_opt.world.workspace import FreeSpace

Act = Generator[Command, Observation, Outcome]


class MissionAborted(RipOptError):
    """The robot ended in a state the symbolic controller cannot know (e.g. lost its object)."""


class FixRunner(Protocol):
    """What Fix mode needs of the agent: what it knows (map, regions, belief, what it holds), its log and
    symbolic controller (every step is a letter), its generator, and the primitives it composes."""

    knowledge: Knowledge
    robot: RobotSpec
    notes: list[str]
    names: tuple[str, ...]
    radii: np.ndarray
    pose: np.ndarray
    time: float
    holding: int | None
    belief: Belief
    memory: SensedMap
    rng: np.random.Generator
    log: ActionLog
    fixes: list[FixEvent]
    symbolic: SymbolicController | None

    def grasp_free_space(self) -> FreeSpace: ...

    def known_position(self, obj: int) -> np.ndarray: ...

    def drive_routed(self, goal: np.ndarray, accept_within: float = 0.0) -> Act: ...

    def grasp(self, obj: int) -> Act: ...

    def put_down(self) -> Generator[Command, Observation, None]: ...

    def pause(self, what: str) -> Generator[Command, Observation, bool]: ...


@dataclass(frozen=True)
class FixPlan:
    """Where the two put-downs of a Fix plan go: inside a region (its name) or outside every region (None)."""

    drop_region: str | None = None
    away_region: str | None = None


def release_letter(obj: str, region: str | None) -> frozenset[str]:
    """``{release(obj, region)}``, or ``∅`` for a put-down outside every region."""
    return frozenset() if region is None else frozenset({f"release({obj}, {region})"})


class FixMode:
    """Fix mode of one agent (uses its primitives; holds no state of its own but :attr:`released_at` and
    :attr:`refused`)."""

    def __init__(self, runner: FixRunner) -> None:
        self.runner = runner
        self.released_at: np.ndarray | None = None
        """Set by :meth:`run` when plan 2 chose another release spot in the target region."""
        self.refused = ""
        """Set with :attr:`released_at`: why the plans that move the blocker were refused (empty if none was),
        so a failed release at the other spot can name the constraint."""

    # ------------------------------------------------------------------ letters
    @property
    def _spread(self) -> float:
        """How far the put-down object's centre may end from the spot the combined disk is driven to."""
        run = self.runner
        return run.robot.radius + run.knowledge.controller.arrive_tolerance + 0.02

    def region_at(self, point: np.ndarray) -> str | None:
        """The region a put-down at ``point`` is a release into (:meth:`Workspace.region_at`), or None."""
        return self.runner.knowledge.workspace.region_at(point)

    def plan_steps(self, obj: int, blocker: int, plan: FixPlan) -> list[WordStep]:
        run = self.runner
        i, j = run.names[obj], run.names[blocker]
        return [WordStep(release_letter(i, plan.drop_region), None), WordStep(frozenset({f"grasp({j})"}), j),
                WordStep(release_letter(j, plan.away_region), None), WordStep(frozenset({f"grasp({i})"}), i)]

    def record_step(self, index: int, letter: frozenset[str], holding_after: str | None) -> None:
        """Append a Fix step to the word and advance the symbolic controller by it (may raise
        :class:`~rip_opt.errors.TaskInfeasible` when the step leaves the task unsatisfiable)."""
        run = self.runner
        run.log.letter(run.time, letter, index, fix=True)
        if run.symbolic is not None:
            run.symbolic.execute(WordStep(letter, holding_after))

    # ------------------------------------------------------------------ who blocks
    def blocker_at(self, obj: int, goal: np.ndarray) -> int | None:
        """Another object whose estimated disk occupies the release spot of ``obj``."""
        run = self.runner
        reach = run.robot.radius + float(run.radii[obj])
        for j in range(len(run.names)):
            if j == obj:
                continue
            if np.linalg.norm(run.belief.mean[j] - goal) < reach + run.radii[j] + 0.05:
                return j
        return None

    def nearest_object(self, obj: int, within: float) -> int | None:
        """The object (other than ``obj`` and the one held) nearest to the robot, within ``within``: by its
        estimated disk, or by the disk the last range scan recognised (an object found away from its
        estimate is where the scan saw it)."""
        run = self.runner
        scanned = run.memory.scanned_objects()
        best, best_d = None, within
        for j in range(len(run.names)):
            if j in (obj, run.holding):
                continue
            d = float(np.linalg.norm(run.belief.mean[j] - run.pose[:2])) - run.radii[j]
            seen = scanned.get(run.names[j])
            if seen is not None:
                d = min(d, float(np.linalg.norm(np.asarray(seen.center) - run.pose[:2])) - seen.radius)
            if d < best_d:
                best, best_d = j, d
        return best

    def route_blocker(self, obj: int, goal: np.ndarray, within: float) -> int | None:
        """The movable object that stops the way to ``goal``: one within ``within`` of the robot
        (:meth:`nearest_object`), else the one whose disk alone separates the robot from ``goal``
        (:func:`~rip_opt.agent.routing.blocking_object`) for its narrowest body: ``r + m`` with nothing held,
        ``max(r, ρ) + m`` carrying an object of radius ρ (the pair passes straight through a gap wider than
        ``2 max(r, ρ)``, :mod:`rip_opt.agent.carry_route`), ``m`` the safety filter's margin.  ``obj`` (the
        object to grasp or the one held) is never the blocker."""
        near = self.nearest_object(obj, within)
        if near is not None:
            return near
        run = self.runner
        scanned = run.memory.scanned_objects()
        held = 0.0 if run.holding is None else float(run.radii[run.holding])
        body = max(run.robot.radius, held) + run.knowledge.controller.margin
        candidates = [j for j in range(len(run.names)) if j not in (obj, run.holding)]
        estimates = estimated_disks(run.names, run.belief, run.radii, exclude=(obj, run.holding))
        movable = {j: [disk, *([scanned[run.names[j]]] if run.names[j] in scanned else [])]
                   for j, disk in zip(candidates, estimates, strict=True)}

        def distance(j: int) -> float:
            return min(float(np.linalg.norm(np.asarray(d.center) - run.pose[:2])) for d in movable[j])

        ordered = {j: movable[j] for j in sorted(movable, key=distance)}
        return blocking_object(run.knowledge.workspace, run.memory.planning_obstacles(), ordered, body,
                               run.pose[:2], np.asarray(goal, dtype=float))

    # ------------------------------------------------------------------ the plan
    def _spot(self, disk_radius: float, path_start: np.ndarray, path_goal: np.ndarray,
              exclude: int) -> np.ndarray | None:
        run = self.runner
        others = [j for j in range(len(run.names)) if j != exclude and j != run.holding]
        regions = run.knowledge.workspace.regions
        keep = [r.centroid for r in regions]
        args = (run.grasp_free_space(), run.pose[:2], path_start, path_goal, [run.belief.mean[j] for j in others],
                [float(run.radii[j]) for j in others], keep, disk_radius)
        # The put-down must not close a hallway: the free space of the planning disk among the map and the
        # other objects' estimates keeps its pieces with the put-down object anywhere it may end.
        disks = estimated_disks(run.names, run.belief, run.radii, exclude=(exclude, run.holding))
        passage = run.knowledge.workspace.free_space(run.knowledge.planning_radius,
                                                     [*run.memory.planning_obstacles(), *disks])
        extent = self._spread + disk_radius - run.robot.radius  # the object's disk, wherever it ends
        spot = choose_out_of_way_spot(*args, run.rng, passage=passage, extent=extent)
        if spot is None or not regions:
            return spot
        # The put-down must read as the empty letter: if the object could end in a region, draw again
        # among the spots at least the spread away from every region.
        avoid = shapely.union_all([r.geometry for r in regions]).buffer(self._spread)
        if not avoid.intersects(Point(float(spot[0]), float(spot[1]))):
            return spot
        return choose_out_of_way_spot(*args, run.rng, avoid=avoid, passage=passage, extent=extent)

    def delivered(self, obj: int) -> str | None:
        """The region ``obj`` was delivered to — its last letter is a release into that region by the task's own
        plan (not a Fix step) — or None."""
        name = self.runner.names[obj]
        for step in reversed(self.runner.log.word):
            mine = [atom for atom in step.letter if f"({name}" in atom]
            if mine:
                atom = mine[0]
                if atom.startswith("release(") and not step.fix:
                    return atom[len(f"release({name}, "):-1]
                return None
        return None

    def _candidates(self, target: str, blocker: int | None = None) -> list[FixPlan | None]:
        """Fix plans in the order tried (module docstring); None stands for "release elsewhere in the target".
        A blocker the task already delivered is moved only when no other spot of the target fits: then the
        plan that leaves it in place comes first."""
        others = [r.name for r in self.runner.knowledge.workspace.regions if r.name != target]
        plans: list[FixPlan | None] = [FixPlan(), None]
        if blocker is not None and self.delivered(blocker) is not None:
            plans = [None, FixPlan()]
        plans += [FixPlan(None, r) for r in others]
        plans += [FixPlan(d, a) for d in others for a in (None, *others)]
        return plans

    def run(self, obj: int, blocker: int, goal: np.ndarray, reason: str, target: str) -> Act:
        """Clear the release of the held ``obj`` in region ``target`` blocked by ``blocker`` (module docstring).

        Returns success when the release may go on (to ``goal``, or to the spot in
        :attr:`released_at` when plan 2 released the object already).
        """
        run = self.runner
        self.released_at = None
        self.refused = ""
        first_refusal = ""
        no_spot = ""
        symbolic = run.symbolic
        kept = self.delivered(blocker)
        for plan in self._candidates(target, blocker):
            if plan is None:
                spot = self._target_spot(obj, target)
                if spot is None:
                    continue
                self.released_at = spot
                self.refused = first_refusal
                return Outcome.success()
            if kept is not None and plan.drop_region is None and plan.away_region is None:
                run.notes.append(f"t={run.time:.1f} s: Fix mode moves {run.names[blocker]}, delivered to {kept}, "
                                 f"out of the way: no other spot of {target} fits {run.names[obj]}")
            if symbolic is not None:
                steps = self.plan_steps(obj, blocker, plan)
                admission = symbolic.admits(steps)
                if not admission.ok:
                    first_refusal = first_refusal or self._refusal(steps, target, admission.reason)
                    continue
            outcome = yield from self._run_plan(obj, blocker, goal, reason, plan)
            if outcome.ok or outcome.cause is not FailureKind.FIX_NO_SPOT or run.holding != obj:
                return outcome
            no_spot = no_spot or outcome.reason
        if first_refusal and not no_spot:
            return Outcome.failure(FailureKind.FIX_FORBIDDEN,
                                   f"{first_refusal}; no other Fix plan is admissible and no other free spot in "
                                   f"{target} fits {run.names[obj]}")
        return Outcome.failure(FailureKind.FIX_NO_SPOT, no_spot or f"no free spot to clear {target}")

    def _refusal(self, steps: list[WordStep], target: str, reason: str) -> str:
        """Name the constraint: the first step whose letter the task forbids, else the controller's reason."""
        symbolic = self.runner.symbolic
        assert symbolic is not None
        for k in range(1, len(steps) + 1):
            if not symbolic.admits(steps[:k]).ok:
                letter = steps[k - 1].letter
                what = ", ".join(sorted(letter)) if letter else "a put-down outside every region"
                return f"clearing {target} needs {what}, which the task forbids ({reason})"
        return f"clearing {target}: {reason}"

    def _target_spot(self, obj: int, region: str) -> np.ndarray | None:
        """Plan 2: another spot of the target region for the held ``obj``; only its centre must land in the
        region (the release checks that on arrival, turning in place if needed), the robot needs free space."""
        run = self.runner
        others = [j for j in range(len(run.names)) if j != obj]
        return choose_release_spot(run.grasp_free_space(), run.knowledge.workspace.region(region).geometry,
                                   run.pose[:2], [run.belief.mean[j] for j in others],
                                   [float(run.radii[j]) for j in others], float(run.radii[obj]), run.rng)

    def _region_spot(self, obj: int, region: str, exclude: int | None = None) -> np.ndarray | None:
        """A spot for the combined disk inside ``region`` from which the put-down object ends in it."""
        run = self.runner
        held = run.holding if exclude is None else exclude
        others = [j for j in range(len(run.names)) if j != held]
        inside = run.knowledge.workspace.region(region).geometry.buffer(-self._spread)
        return choose_spot_in_region(run.grasp_free_space(), inside, run.pose[:2],
                                     [run.belief.mean[j] for j in others], [float(run.radii[j]) for j in others],
                                     run.robot.radius + float(run.radii[held if held is not None else obj]),
                                     run.rng)

    def _place(self, obj: int, region: str | None, path_start: np.ndarray, goal: np.ndarray,
               exclude: int) -> np.ndarray | None:
        run = self.runner
        disk = run.robot.radius + float(run.radii[obj])
        if region is None:
            return self._spot(disk, path_start, goal, exclude=exclude)
        return self._region_spot(obj, region, exclude=exclude)

    def _run_plan(self, obj: int, blocker: int, goal: np.ndarray, reason: str, plan: FixPlan) -> Act:
        run = self.runner
        atom = f"release({run.names[obj]}, ...)"
        yield from run.pause("put-aside spot")  # planning, with the robot stopped
        drop = self._place(obj, plan.drop_region, run.pose[:2], goal, exclude=obj)
        if drop is None:
            return Outcome.failure(FailureKind.FIX_NO_SPOT, "no free spot to put the held object down")
        ok = yield from self._put_away(obj, drop, atom, reason)
        if not ok.ok:
            return ok
        grasped = yield from self._grasp(blocker)
        if not grasped.ok:
            return (yield from self._recover(obj, grasped))
        yield from run.pause("put-aside spot")
        away = self._place(blocker, plan.away_region, run.known_position(obj), goal, exclude=blocker)
        if away is None:
            return (yield from self._recover(obj, Outcome.failure(FailureKind.FIX_NO_SPOT,
                                                                  f"no free spot to move {run.names[blocker]} to")))
        moved = yield from self._put_away(blocker, away, atom, reason)
        if not moved.ok:
            if run.holding is not None:
                yield from self.put_down_here()
            return (yield from self._recover(obj, moved))
        return (yield from self._grasp(obj))

    def clear_way(self, target: int, blocker: int, reason: str) -> Act:
        """Clear the way to ``target`` blocked by the movable ``blocker`` (nothing held): ``grasp(blocker)``,
        then put it down at a free spot off the way, outside every region — the letters ``{grasp(j)}, ∅``,
        run only when the symbolic controller admits them (else :attr:`FailureKind.FIX_FORBIDDEN` naming the
        constraint).  The reactive rearrangement of Vasilopoulos et al. moves blockers of any navigation, not
        only of a release; this is that rule for the informative approach to a grasp."""
        run = self.runner
        i, j = run.names[target], run.names[blocker]
        steps = [WordStep(frozenset({f"grasp({j})"}), j), WordStep(frozenset(), None)]
        if run.symbolic is not None:
            admission = run.symbolic.admits(steps)
            if not admission.ok:
                return Outcome.failure(FailureKind.FIX_FORBIDDEN,
                                       self._refusal(steps, f"the way to {i}", admission.reason))
        grasped = yield from self._grasp(blocker)
        if not grasped.ok:
            assert grasped.cause is not None
            return Outcome.failure(grasped.cause, f"could not grasp {j} to clear the way to {i}: {grasped.reason}")
        yield from run.pause("put-aside spot")
        spot = self._spot(run.robot.radius + float(run.radii[blocker]), run.pose[:2], run.known_position(target),
                          exclude=blocker)
        if spot is None:
            yield from self.put_down_here()
            return Outcome.failure(FailureKind.FIX_NO_SPOT, f"no free spot off the way to {i} to put {j} down")
        moved = yield from self._put_away(blocker, spot, f"grasp({i})", reason)
        if not moved.ok:
            if run.holding is not None:
                yield from self.put_down_here()
            assert moved.cause is not None
            return Outcome.failure(moved.cause, f"could not move {j} off the way to {i}: {moved.reason}")
        return Outcome.success()

    def put_down_here(self) -> Generator[Command, Observation, None]:
        """Put the held object down where it is (a recovery step), as a letter of the word."""
        run = self.runner
        held = run.holding
        assert held is not None
        index = run.log.current
        yield from run.put_down()
        self.record_step(index, release_letter(run.names[held], self.region_at(run.known_position(held))), None)

    def _recover(self, obj: int, failure: Outcome) -> Act:
        """After a failed Fix step, grasp the originally held object again; a failure to do so aborts."""
        run = self.runner
        if run.holding is not None and run.holding != obj:
            yield from self.put_down_here()
        if run.holding != obj:
            again = yield from self._grasp(obj)
            if not again.ok:
                raise MissionAborted(f"Fix mode failed ({failure.reason}) and {run.names[obj]} could not be "
                                     f"grasped again: {again.reason}")
        return failure

    # ------------------------------------------------------------------ steps
    def _put_away(self, obj: int, destination: np.ndarray, blocked: str, reason: str) -> Act:
        """``DisassembleObject(obj, destination)``: carry the held ``obj`` there and put it down."""
        run = self.runner
        start_time = run.time
        start = run.known_position(obj)
        index = run.log.begin()
        outcome = yield from run.drive_routed(destination)
        if outcome.ok:
            yield from run.put_down()
            self.record_step(index, release_letter(run.names[obj], self.region_at(run.known_position(obj))), None)
        run.log.end(index, ActionRecord(index, f"disassemble({run.names[obj]}, x**)", ActionKind.DISASSEMBLE,
                                        run.names[obj], None, start_time, run.time, outcome.ok, outcome.reason,
                                        fix=True))
        if outcome.ok:
            end = run.known_position(obj)
            run.fixes.append(FixEvent(start_time, blocked, run.names[obj], (float(start[0]), float(start[1])),
                                      (float(end[0]), float(end[1])), reason))
        return outcome

    def _grasp(self, obj: int) -> Act:
        run = self.runner
        start_time = run.time
        index = run.log.begin()
        mark = run.log.mark()
        outcome = yield from run.grasp(obj)
        run.log.end(index, run.log.grasp_record(index, f"grasp({run.names[obj]})", run.names[obj], start_time,
                                                run.time, outcome, mark, fix=True))
        if outcome.ok:
            self.record_step(index, frozenset({f"grasp({run.names[obj]})"}), run.names[obj])
        return outcome
