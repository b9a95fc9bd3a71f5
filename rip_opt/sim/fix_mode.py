"""Fix mode (``DisassembleObject``, DESIGN §7): clear a blocked release by moving the blocker away.

Following the paper's rearrangement run, a Fix plan for the held object ``i`` blocked by ``j`` is

    put i down at x**  →  grasp(j)  →  put j down at x***  →  grasp(i),

``x**`` and ``x***`` free spots off the path of the blocked release (:mod:`rip_opt.sim.placement`).
After a failed step the originally held object is grasped again, so the gripper state matches what the
symbolic controller believes; when even that fails the mission is aborted.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from rip_opt.errors import RipOptError
from rip_opt.sim.outcome import FailureKind, Outcome
from rip_opt.sim.placement import choose_out_of_way_spot
from rip_opt.sim.result import ActionKind, ActionRecord, FixEvent

if TYPE_CHECKING:
    from rip_opt.sim.runner import MissionRunner


class MissionAborted(RipOptError):
    """The simulated robot ended in a state the symbolic controller cannot know (e.g. lost its object)."""


class FixMode:
    """Fix mode of one runner (uses its primitives; holds no state of its own)."""

    def __init__(self, runner: MissionRunner) -> None:
        self.runner = runner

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
        """The object (other than ``obj``) whose estimated disk is nearest to the robot, within ``within``."""
        run = self.runner
        best, best_d = None, within
        for j in range(len(run.names)):
            if j == obj:
                continue
            d = float(np.linalg.norm(run.belief.mean[j] - run.pose[:2])) - run.radii[j]
            if d < best_d:
                best, best_d = j, d
        return best

    # ------------------------------------------------------------------ the plan
    def _spot(self, disk_radius: float, path_start: np.ndarray, path_goal: np.ndarray,
              exclude: int) -> np.ndarray | None:
        run = self.runner
        others = [j for j in range(len(run.names)) if j != exclude and j != run.holding]
        keep = [r.centroid for r in run.scenario.workspace.regions]
        return choose_out_of_way_spot(
            run.grasp_free_space(), run.pose[:2], path_start, path_goal,
            [run.belief.mean[j] for j in others], [float(run.radii[j]) for j in others], keep, disk_radius,
            run.rng)

    def run(self, obj: int, blocker: int, goal: np.ndarray, reason: str) -> Outcome:
        """Put ``obj`` down off the path, move ``blocker`` away, grasp ``obj`` again (module docstring)."""
        run = self.runner
        atom = f"release({run.names[obj]}, ...)"
        carried = run.robot.radius + float(run.radii[obj])
        drop = self._spot(carried, run.pose[:2], goal, exclude=obj)
        if drop is None:
            return Outcome.failure(FailureKind.FIX_NO_SPOT, "no free spot to put the held object down")
        ok = self._put_away(obj, drop, atom, reason)
        if not ok.ok:
            return ok
        grasped = self._grasp(blocker)
        if not grasped.ok:
            return self._recover(obj, grasped)
        away = self._spot(run.robot.radius + float(run.radii[blocker]), run.true_positions[obj], goal,
                          exclude=blocker)
        if away is None:
            return Outcome.failure(FailureKind.FIX_NO_SPOT, f"no free spot to move {run.names[blocker]} to")
        moved = self._put_away(blocker, away, atom, reason)
        if not moved.ok:
            if run.holding is not None:
                run.put_down()
            return self._recover(obj, moved)
        return self._grasp(obj)

    def _recover(self, obj: int, failure: Outcome) -> Outcome:
        """After a failed Fix step, grasp the originally held object again; a failure to do so aborts."""
        run = self.runner
        if run.holding is not None and run.holding != obj:
            run.put_down()
        if run.holding != obj:
            again = self._grasp(obj)
            if not again.ok:
                raise MissionAborted(f"Fix mode failed ({failure.reason}) and {run.names[obj]} could not be "
                                     f"grasped again: {again.reason}")
        return failure

    # ------------------------------------------------------------------ steps
    def _put_away(self, obj: int, destination: np.ndarray, blocked: str, reason: str) -> Outcome:
        """``DisassembleObject(obj, destination)``: carry the held ``obj`` there and put it down."""
        run = self.runner
        start_time = run.time
        start = run.true_positions[obj].copy()
        index = run.log.begin()
        outcome = run.drive_routed(destination)
        if outcome.ok:
            run.put_down()
        run.log.end(index, ActionRecord(index, f"disassemble({run.names[obj]}, x**)", ActionKind.DISASSEMBLE,
                                        run.names[obj], None, start_time, run.time, outcome.ok, outcome.reason,
                                        fix=True))
        if outcome.ok:
            run.fixes.append(FixEvent(start_time, blocked, run.names[obj], (float(start[0]), float(start[1])),
                                      (float(run.true_positions[obj][0]), float(run.true_positions[obj][1])),
                                      reason))
        return outcome

    def _grasp(self, obj: int) -> Outcome:
        run = self.runner
        start_time = run.time
        index = run.log.begin()
        mark = run.log.mark()
        outcome = run.grasp(obj)
        run.log.end(index, run.log.grasp_record(index, f"grasp({run.names[obj]})", run.names[obj], start_time,
                                                run.time, outcome, mark, fix=True))
        return outcome
