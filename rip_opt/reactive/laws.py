"""Model-space navigation laws and their pull-back to the robot (docs/concepts/reactive-control.md#unicycle-law).

Fully actuated (Arslan & Koditschek): ``u = k (Π_LF(y*) − y)`` in the model space, pulled back to the
physical space by ``ẋ = Dh⁻¹ u``.

Unicycle (model heading ``ξ = ∠ê``, ``ê = Dh [cosψ, sinψ]``, unit ``n = ê/‖ê‖``):

    v̂ = k_v · n·(Π_{LF ∩ H_N}(y*) − y)                 H_N = the heading line through y
    ω̂ = k_ω · atan( n⊥·(g − y) / n·(g − y) ),          g = (Π_{LF ∩ H_G}(y*) + Π_LF(y*)) / 2
                                                        H_G = the line through y and y*

and back to the robot through ``ẏ = ê v`` and ``ξ̇ = (∂ξ/∂x · e) v + (dξ/dψ) ω`` with
``dξ/dψ = det(Dh)/‖ê‖²`` and ``∂ξ/∂xₖ = (ê × ∂ₖê)/‖ê‖²``, ``∂ₖê = ∂ₖ(Dh) e``:

    v = v̂/‖ê‖,   ω = (ω̂ − (∂ξ/∂x · e) v) / (dξ/dψ).

Both are saturated jointly (one common factor) to ``|v| ≤ v_max``, ``|ω| ≤ ω_max`` and return
zeros (never NaN) when LF is empty.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rip_opt.reactive.convex import vector_norm
from rip_opt.reactive.diffeomorphism import DiffeoJet
from rip_opt.reactive.local_freespace import ConvexCell, project_on_lf


@dataclass(frozen=True)
class ModelCommand:
    """Model-space inputs and the local goals they steer to."""

    v_hat: float
    omega_hat: float
    linear_goal: np.ndarray
    angular_goal: np.ndarray


def _atan_ratio(a: float, b: float) -> float:
    """``atan(a/b)`` continued to ``±π/2`` at ``b = 0`` (0 when both vanish)."""
    if abs(b) < 1e-12:
        if abs(a) < 1e-12:
            return 0.0
        return math.copysign(0.5 * math.pi, a * (1.0 if b >= 0 else -1.0))
    return math.atan(a / b)


def unicycle_model_command(
    lf: np.ndarray, y: np.ndarray, heading: np.ndarray, goal: np.ndarray, k_linear: float, k_angular: float
) -> ModelCommand:
    """``(v̂, ω̂)`` of the sensor-based unicycle law; ``heading`` is the unit model heading."""
    if len(lf) == 0:
        return ModelCommand(0.0, 0.0, y.copy(), y.copy())
    cell = ConvexCell(lf)  # edge normals shared by the three projections below
    lin = cell.along(y, heading, goal)
    v_hat = k_linear * float(heading.dot(lin - y))
    to_goal = goal - y
    dist = vector_norm(to_goal)
    g_lf = cell.project(goal)
    g_line = cell.along(y, to_goal / dist, goal) if dist > 1e-12 else y.copy()
    g = 0.5 * (g_line + g_lf)
    d = g - y
    perp = np.array([-heading[1], heading[0]])
    omega_hat = k_angular * _atan_ratio(float(perp.dot(d)), float(heading.dot(d)))
    return ModelCommand(v_hat, omega_hat, lin, g)


def _heading_frame(jet: DiffeoJet, psi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float] | None:
    """``e = [cos ψ, sin ψ]``, ``Dh``, ``ê = Dh e``, ``‖ê‖²`` and ``det Dh``; None where Dh is degenerate."""
    e = np.array([math.cos(psi), math.sin(psi)])
    J = jet.jacobian
    eh = J.dot(e)
    n2 = float(eh.dot(eh))
    det = float(np.linalg.det(J))
    if not (n2 > 1e-18 and det > 1e-12 and math.isfinite(n2) and math.isfinite(det)):
        return None
    return e, J, eh, n2, det


def pull_back_unicycle(
    jet: DiffeoJet, psi: float, v_hat: float, omega_hat: float, v_max: float, omega_max: float
) -> tuple[float, float]:
    """Physical ``(v, ω)`` that realise the model inputs, saturated; zeros if Dh is degenerate."""
    frame = _heading_frame(jet, psi)
    if frame is None:
        return 0.0, 0.0
    e, _, eh, n2, det = frame
    v = v_hat / math.sqrt(n2)
    hessian = jet.hessian
    de = hessian[:, 0, :] * e[0] + hessian[:, 1, :] * e[1]  # ∂ê_i/∂x_k: einsum("ijk,j->ik")'s floats
    grad_xi = (eh[0] * de[1] - eh[1] * de[0]) / n2
    dxi_dpsi = det / n2
    omega = (omega_hat - float(grad_xi.dot(e)) * v) / dxi_dpsi
    if not (math.isfinite(v) and math.isfinite(omega)):
        return 0.0, 0.0
    return saturate_jointly(v, omega, v_max, omega_max)


def saturate_jointly(v: float, omega: float, v_max: float, omega_max: float) -> tuple[float, float]:
    """Scale ``(v, ω)`` by one factor ``s = min(1, v_max/|v|, ω_max/|ω|)``.

    ``(v, ω)`` is linear in the model inputs ``(v̂, ω̂)``, so a common factor is a positive time
    rescaling of the model-space closed loop: the paths, hence safety and convergence, are kept
    (clipping each input on its own would change the curvature and can trap the robot on a circle).
    """
    scale = 1.0
    if abs(v) > v_max:
        scale = v_max / abs(v)
    if abs(omega) * scale > omega_max:
        scale = omega_max / abs(omega)
    return v * scale, omega * scale


def pull_back_unicycle_heading(
    jet: DiffeoJet, psi: float, v_hat: float, angular_goal: np.ndarray, k_angular: float,
    v_max: float, omega_max: float,
) -> tuple[float, float]:
    """Physical ``(v, ω)`` with the angular law applied to the pulled-back goal direction.

    ``v = v̂/‖ê‖`` as in :func:`pull_back_unicycle`; ``ω = k_ω atan(e⊥·d / e·d)`` with
    ``d = Dh⁻¹ (g − y)``, the physical direction whose image is the model-space direction to the
    angular goal ``g``.  The heading equilibria are those of the model law (``ê ∥ g − y`` iff
    ``e ∥ d``), but the heading error is measured where the robot turns, so a strongly anisotropic
    Dh (``dξ/dψ`` ranging over orders of magnitude near a polygon's corner) cannot make the
    discretised heading overshoot and spin.
    """
    frame = _heading_frame(jet, psi)
    if frame is None:
        return 0.0, 0.0
    e, J, _, n2, _ = frame
    v = v_hat / math.sqrt(n2)
    d = np.linalg.solve(J, np.asarray(angular_goal, dtype=float) - jet.h)
    omega = k_angular * _atan_ratio(float(-e[1] * d[0] + e[0] * d[1]), float(e.dot(d)))
    if not (math.isfinite(v) and math.isfinite(omega)):
        return 0.0, 0.0
    return saturate_jointly(v, omega, v_max, omega_max)


def fully_actuated_model_input(lf: np.ndarray, y: np.ndarray, goal: np.ndarray, k: float) -> np.ndarray:
    """``u = k (Π_LF(y*) − y)`` (zero when LF is empty)."""
    if len(lf) == 0:
        return np.zeros(2)
    return k * (project_on_lf(lf, goal) - y)


def pull_back_fully_actuated(jet: DiffeoJet, u_model: np.ndarray) -> np.ndarray:
    """``ẋ = Dh⁻¹ u``; zero if Dh is singular."""
    J = jet.jacobian
    det = float(np.linalg.det(J))
    if not (abs(det) > 1e-12 and math.isfinite(det)):
        return np.zeros(2)
    out = np.linalg.solve(J, u_model)
    return out if np.all(np.isfinite(out)) else np.zeros(2)
