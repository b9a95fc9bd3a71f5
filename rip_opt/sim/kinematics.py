"""Exact integration of the unicycle and the rigid grip of a held object (DESIGN §3).

Unicycle ``ẋ = v cos ψ, ẏ = v sin ψ, ψ̇ = ω`` with constant ``(v, ω)`` over ``dt`` integrates exactly to

    ψ⁺ = ψ + ω dt,
    x⁺ = x + (v/ω)(sin ψ⁺ − sin ψ),   y⁺ = y − (v/ω)(cos ψ⁺ − cos ψ)     (ω ≠ 0),
    x⁺ = x + v dt cos ψ,              y⁺ = y + v dt sin ψ               (ω → 0, the limit).

A held object of radius ``ρ`` sits in front of the gripper: its centre is ``x + (r + ρ)[cos ψ, sin ψ]``.
"""

from __future__ import annotations

import math

import numpy as np


def integrate_unicycle(pose: np.ndarray, v: float, omega: float, dt: float) -> np.ndarray:
    """Pose after applying ``(v, ω)`` for ``dt`` seconds (exact)."""
    x, y, psi = (float(c) for c in pose)
    psi_next = psi + omega * dt
    if abs(omega * dt) < 1e-9:
        mid = psi + 0.5 * omega * dt
        x_next = x + v * dt * math.cos(mid)
        y_next = y + v * dt * math.sin(mid)
    else:
        x_next = x + (v / omega) * (math.sin(psi_next) - math.sin(psi))
        y_next = y - (v / omega) * (math.cos(psi_next) - math.cos(psi))
    psi_next = math.atan2(math.sin(psi_next), math.cos(psi_next))
    return np.array([x_next, y_next, psi_next])


def gripped_position(pose: np.ndarray, robot_radius: float, object_radius: float) -> np.ndarray:
    """Centre of an object held in the gripper: ``x + (r + ρ) [cos ψ, sin ψ]``."""
    x, y, psi = (float(c) for c in pose)
    reach = robot_radius + object_radius
    return np.array([x + reach * math.cos(psi), y + reach * math.sin(psi)])
