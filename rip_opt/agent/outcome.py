"""Outcomes of the agent's primitives (drive, grasp, release, Fix mode): success or a typed cause.

A failed primitive says *why* with a :class:`FailureKind` (what the caller branches on) and a
message for people (what the log and the mission's reason show); nobody parses the message.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np


class FailureKind(str, enum.Enum):
    """Why a primitive failed (the documented kinds a failed action may report)."""

    ALREADY_HOLDING = "already_holding"
    """``grasp`` asked while the gripper holds another object."""
    NOT_HELD = "not_held"
    """``release`` of an object the gripper does not hold."""
    PLANNER_CANNOT_START = "planner_cannot_start"
    """The informative planner rejected the start (pose not free for every disk it was asked with)."""
    NO_INFORMATIVE_PATH = "no_informative_path"
    """The tree found no path reaching ``det Σ_i ≤ ε`` within its budget."""
    NO_GRASP_POINT = "no_grasp_point"
    """No free point on the grasp circle around the estimate."""
    NOT_LOCALISED = "not_localised"
    """Replanning ran out (``max_replans``) or ``det Σ_i > ε`` at the grasp point."""
    GRASP_POINT_UNREACHABLE = "grasp_point_unreachable"
    """The drive to the grasp point failed farther than the arm's reach."""
    OUT_OF_REACH = "out_of_reach"
    """The true object is farther than ``grasp_tolerance`` from the gripper at the grasp point."""
    STALLED = "stalled"
    """A drive made no progress for ``stall_time`` s."""
    DRIVE_TIME_LIMIT = "drive_time_limit"
    """A drive did not arrive within ``max_drive_time`` s."""
    NO_ROUTE = "no_route"
    """A stalled drive found no grid route in the known and sensed map."""
    RELEASE_BLOCKED = "release_blocked"
    """The carried object cannot be brought to the region and no object is to blame."""
    NOT_IN_REGION = "not_in_region"
    """The released object's centre did not end inside the region."""
    FIX_EXHAUSTED = "fix_exhausted"
    """Fix mode ran ``max_fixes`` times and the release is still blocked."""
    FIX_NO_SPOT = "fix_no_spot"
    """No free spot to put the held object or the blocker down."""
    FIX_FORBIDDEN = "fix_forbidden"
    """Every Fix plan found would leave the task unsatisfiable (the reason names the constraint)."""
    FIX_STEP_FAILED = "fix_step_failed"
    """A step of an admissible Fix plan failed (its own cause is in the message)."""

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Outcome:
    """Result of one primitive: ``ok``, else its ``cause`` and a ``message``.

    A grasp also reports, whenever it got that far, ``det_at_grasp`` (``det Σ_i`` at the grasp point) and
    the estimate then, ``estimate_at_grasp`` (the mean and the 2×2 covariance of the object's centre): the
    robot's own numbers, which an audit holding the truth can check (e.g. whether the true centre lay in
    the 3-σ ellipse).
    """

    ok: bool
    cause: FailureKind | None = None
    message: str = ""
    det_at_grasp: float | None = None
    estimate_at_grasp: Estimate | None = None

    def __post_init__(self) -> None:
        if self.ok != (self.cause is None):
            raise ValueError("an Outcome has a cause exactly when it failed")

    @property
    def reason(self) -> str:
        """The message (empty on success)."""
        return self.message

    @staticmethod
    def success(det_at_grasp: float | None = None, estimate_at_grasp: Estimate | None = None) -> Outcome:
        return Outcome(True, None, "", det_at_grasp, estimate_at_grasp)

    @staticmethod
    def failure(cause: FailureKind, message: str, det_at_grasp: float | None = None,
                estimate_at_grasp: Estimate | None = None) -> Outcome:
        return Outcome(False, cause, message, det_at_grasp, estimate_at_grasp)


@dataclass(frozen=True)
class Estimate:
    """The robot's estimate of an object's centre: ``mean`` and 2×2 ``covariance`` (plain tuples)."""

    mean: tuple[float, float]
    covariance: tuple[tuple[float, float], tuple[float, float]]

    @classmethod
    def of(cls, mean: object, covariance: object) -> Estimate:
        m = [float(x) for x in np.asarray(mean, dtype=float).reshape(2)]
        c = np.asarray(covariance, dtype=float).reshape(2, 2)
        return cls((m[0], m[1]), ((float(c[0, 0]), float(c[0, 1])), (float(c[1, 0]), float(c[1, 1]))))

    def contains(self, point: object, sigmas: float = 3.0) -> bool:
        """Whether ``point`` lies in the ``sigmas``-σ ellipse: ``(p − μ)ᵀ Σ⁻¹ (p − μ) ≤ sigmas²``."""
        err = np.asarray(point, dtype=float).reshape(2) - np.asarray(self.mean)
        return bool(err @ np.linalg.solve(np.asarray(self.covariance), err) <= sigmas * sigmas)
