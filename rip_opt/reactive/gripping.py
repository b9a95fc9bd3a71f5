"""Gripping: the disk that holds robot and object, and its contact Jacobian
(docs/concepts/reactive-control.md#gripping).

The object (radius ρ) is held in front of the robot (radius r), touching it: its centre is
``x + (r + ρ)[cosψ, sinψ]``.  The smallest disk holding both has radius ``ρ + r`` and centre
``x_c = x + ρ [cosψ, sinψ]``; under the unicycle ``ẋ = v e(ψ), ψ̇ = ω``,

    ẋ_c = T(ψ) (v, ω),   T(ψ) = [[cosψ, −ρ sinψ], [sinψ, ρ cosψ]],   det T = ρ > 0,

so a fully actuated law for ``x_c`` maps to ``(v, ω) = T(ψ)⁻¹ u_c``.
"""

from __future__ import annotations

import math

import numpy as np

from rip_opt.errors import GeometryError


def _check_radius(object_radius: float) -> float:
    if not (math.isfinite(object_radius) and object_radius > 0):
        raise GeometryError(f"object radius must be positive and finite, got {object_radius!r}")
    return float(object_radius)


def held_object_center(pose: object, robot_radius: float, object_radius: float) -> np.ndarray:
    """Centre of the held object ``x + (r + ρ) e(ψ)``."""
    q = np.asarray(pose, dtype=float)
    rho = _check_radius(object_radius)
    return q[:2] + (robot_radius + rho) * np.array([math.cos(q[2]), math.sin(q[2])])


def gripped_disk(pose: object, robot_radius: float, object_radius: float) -> tuple[np.ndarray, float]:
    """Centre ``x + ρ e(ψ)`` and radius ``ρ + r`` of the disk holding robot and object."""
    q = np.asarray(pose, dtype=float)
    rho = _check_radius(object_radius)
    return q[:2] + rho * np.array([math.cos(q[2]), math.sin(q[2])]), rho + robot_radius


def gripping_jacobian(psi: float, object_radius: float) -> np.ndarray:
    """``T_{i,c}(ψ)`` with ``ẋ_c = T (v, ω)``."""
    rho = _check_radius(object_radius)
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -rho * s], [s, rho * c]])


def gripping_inputs(u_center: object, psi: float, object_radius: float) -> np.ndarray:
    """``(v, ω) = T(ψ)⁻¹ u_c`` (closed form: ``v = e·u_c``, ``ω = e⊥·u_c / ρ``)."""
    rho = _check_radius(object_radius)
    u = np.asarray(u_center, dtype=float).reshape(2)
    c, s = math.cos(psi), math.sin(psi)
    return np.array([c * u[0] + s * u[1], (-s * u[0] + c * u[1]) / rho])
