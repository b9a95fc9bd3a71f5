"""The camera: one observation model shared by the simulated truth, the filter and the planners.

docs/concepts/models.md#camera.  Object ``i`` is measured from robot position ``x`` iff ``‖p_i − x‖ ≤ range`` and the
segment
``x → p_i`` crosses no obstacle.  The measurement is the object's position in the robot frame,

    y_i = Rot(ψ)ᵀ (p_i − x) + v_i,   v_i ~ N(0, R_i),   R_i = (σ0 + κ ‖p_i − x‖)² I₂.

The filter and the planners evaluate ``R_i`` and visibility at the mean ``μ_i`` (Assumption 1 of the
paper: R is known).  Because ``R_i`` is isotropic, the information a measurement adds is ``R_i⁻¹``
whatever the heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rip_opt.errors import BeliefError
from rip_opt.world.geometry import SightChecker, as_points
from rip_opt.world.scenario import RobotSpec


def rotation(psi: float) -> np.ndarray:
    """The planar rotation matrix ``Rot(ψ)``."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True)
class Measurement:
    r"""One camera reading of object ``object_index`` taken from ``pose`` $= (x, y, \psi)$.

    ``value`` is the object's position in the robot frame; ``covariance`` is $R_i$ ($2\times 2$).
    """

    object_index: int
    value: tuple[float, float]
    pose: tuple[float, float, float]
    covariance: tuple[tuple[float, float], tuple[float, float]]

    def world_position(self) -> np.ndarray:
        r"""The reading mapped back to the world frame: $x + \mathrm{Rot}(\psi)\, y$."""
        x, y, psi = self.pose
        return np.array([x, y]) + rotation(psi) @ np.asarray(self.value)


@dataclass(frozen=True)
class Camera:
    """Range-limited camera with distance-dependent isotropic noise ``σ(d) = σ0 + κ d``.

    Parameters
    ----------
    sensing_range : float
        Objects farther than this (m) are not measured.
    sigma0 : float
        Noise standard deviation at zero distance (m), the floor that keeps ``R`` positive definite.
    kappa : float
        Growth of the standard deviation per metre of distance.
    """

    sensing_range: float
    sigma0: float = 0.01
    kappa: float = 0.05

    def __post_init__(self) -> None:
        for name in ("sensing_range", "sigma0", "kappa"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise BeliefError(f"camera {name} must be finite, got {value}")
        if self.sensing_range <= 0:
            raise BeliefError(f"camera sensing_range must be positive, got {self.sensing_range}")
        if self.sigma0 <= 0:
            raise BeliefError(f"camera sigma0 must be positive (keeps R positive definite), got {self.sigma0}")
        if self.kappa < 0:
            raise BeliefError(f"camera kappa must be non-negative, got {self.kappa}")

    @classmethod
    def for_robot(cls, robot: RobotSpec) -> Camera:
        """The camera described by a scenario's robot entry."""
        return cls(robot.sensing_range, robot.sigma0, robot.kappa)

    def noise_std(self, distance: np.ndarray | float) -> np.ndarray:
        """``σ(d) = σ0 + κ d`` elementwise (distances must be finite and non-negative)."""
        d = np.asarray(distance, dtype=float)
        if not (np.all(np.isfinite(d)) and np.all(d >= 0)):
            raise BeliefError("camera noise needs finite, non-negative distances")
        return self.sigma0 + self.kappa * d

    def noise_variance(self, distance: np.ndarray | float) -> np.ndarray:
        """The scalar ``s²`` with ``R = s² I₂``."""
        return self.noise_std(distance) ** 2

    def visibility(self, positions: object, targets: object, sight: SightChecker | None = None) -> np.ndarray:
        """``(n, m)`` bool: target ``j`` is measurable from position ``k`` (range and line of sight)."""
        x = as_points(positions, "positions")
        p = as_points(targets, "targets")
        dist = np.linalg.norm(p[None, :, :] - x[:, None, :], axis=2)
        visible = dist <= self.sensing_range
        if sight is not None and not sight.is_empty and np.any(visible):
            rows, cols = np.nonzero(visible)
            clear = sight.visible(x[rows], p[cols])
            visible[rows[~clear], cols[~clear]] = False
        return visible

    def measure(
        self,
        pose: object,
        true_positions: object,
        sight: SightChecker | None,
        rng: np.random.Generator,
    ) -> tuple[Measurement, ...]:
        """Simulate the readings of every visible object from ``pose`` (truth: all obstacles in ``sight``).

        The returned covariance is ``R_i`` at the *true* distance; the filter re-evaluates it at the mean.
        """
        pose_arr = np.asarray(pose, dtype=float)
        if pose_arr.shape != (3,) or not np.all(np.isfinite(pose_arr)):
            raise BeliefError(f"pose must be a finite (x, y, psi), got {pose!r}")
        p = as_points(true_positions, "true_positions")
        x = pose_arr[:2]
        visible = self.visibility(x[None, :], p, sight)[0]
        rot_t = rotation(float(pose_arr[2])).T
        readings = []
        for i in np.flatnonzero(visible):
            d = float(np.linalg.norm(p[i] - x))
            s = float(self.noise_std(d))
            y = rot_t @ (p[i] - x) + s * rng.standard_normal(2)
            readings.append(
                Measurement(
                    object_index=int(i),
                    value=(float(y[0]), float(y[1])),
                    pose=(float(pose_arr[0]), float(pose_arr[1]), float(pose_arr[2])),
                    covariance=((s * s, 0.0), (0.0, s * s)),
                )
            )
        return tuple(readings)
