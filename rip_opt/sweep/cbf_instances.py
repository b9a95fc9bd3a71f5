"""Seeded CBF-QP filter problems for the solver sweep (also used by benchmarks/bench_cbf_qp.py).

Robot heading ``ψ ~ U(−π, π)``; nominal input ``v ~ U(0.3, 1) v_max``, ``ω ~ U(−0.5, 0.5) ω_max``;
barrier gradients point from the obstacle to the look-ahead point, at bearing ``ψ + π + N(0, 0.8)``
(obstacles mostly ahead); barrier values ``h ~ U(−0.02, 0.4)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

V_MAX, OMEGA_MAX = 0.5, 2.0


@dataclass(frozen=True)
class CbfInstance:
    """One filter problem: nominal input, heading, barrier values and gradients."""

    u_nom: np.ndarray
    psi: float
    h: np.ndarray
    grad_h: np.ndarray


def cbf_instance(n_barriers: int, seed: int) -> CbfInstance:
    """The problem of ``seed`` with ``n_barriers`` barriers."""
    rng = np.random.default_rng([int(seed), int(n_barriers)])
    psi = float(rng.uniform(-math.pi, math.pi))
    u_nom = np.array([rng.uniform(0.3, 1.0) * V_MAX, rng.uniform(-0.5, 0.5) * OMEGA_MAX])
    bearing = psi + math.pi + rng.normal(0.0, 0.8, size=n_barriers)
    grad = np.column_stack([np.cos(bearing), np.sin(bearing)]).reshape(n_barriers, 2)
    h = rng.uniform(-0.02, 0.4, size=n_barriers)
    return CbfInstance(u_nom=u_nom, psi=psi, h=h, grad_h=grad)


def cbf_spec(n_slots: int) -> Any:
    """The filter spec of the benchmark: controller defaults, ``n_slots`` slots, the bounds above."""
    from rip_opt.formulations.cbf_qp import CbfQpSpec
    from rip_opt.params.controller import ControllerParams

    d = ControllerParams()
    return CbfQpSpec(n_slots=max(d.n_slots, n_slots), v_max=V_MAX, omega_max=OMEGA_MAX, lookahead=d.lookahead,
                     alpha=d.alpha, slack_penalty=d.slack_penalty)
