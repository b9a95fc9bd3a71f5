"""Parameters of the reactive controller, its diffeomorphism and its CBF-QP filter
(docs/concepts/reactive-control.md#safety-filter)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from rip_opt.errors import ParameterError
from rip_opt.formulations import qp_solvers

BUILTIN_QP_SOLVERS = tuple(qp_solvers.BUILTIN_BACKENDS)
"""Safety-filter paths that need no cvxpy (read from :data:`rip_opt.formulations.qp_solvers.BUILTIN_BACKENDS`)."""


def _check_qp_solver(name: object) -> None:
    """``qp_solver`` is a name of :mod:`rip_opt.formulations.qp_solvers` (which owns the names, their
    case rule and their meaning; cvxpy is imported only to check a cvxpy solver's name)."""
    try:
        qp_solvers.check_solver_name(name)
    except qp_solvers.QpSolverNameError as exc:
        raise ParameterError(f"qp_solver {exc}") from exc


@dataclass(frozen=True)
class DiffeoParams:
    """Parameters of the diffeomorphism h (semnav defaults, docs/concepts/reactive-control.md#diffeomorphism).

    ``p``: R-function exponent (``p >= 1``); ``epsilon``: width of the β-switch (m);
    ``varepsilon``: collar dilation (m); ``mu_1``, ``mu_2``: switch sharpness (``mu_1 ≈ epsilon²``).
    """

    p: float = 20.0
    epsilon: float = 0.4
    varepsilon: float = 0.4
    mu_1: float = 0.8
    mu_2: float = 0.05

    def __post_init__(self) -> None:
        for name in ("p", "epsilon", "varepsilon", "mu_1", "mu_2"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(f"diffeomorphism parameter {name} must be a finite number, got {value!r}")
        if self.p < 1:
            raise ParameterError(f"p (R-function exponent) must be at least 1, got {self.p}")
        for name in ("epsilon", "varepsilon", "mu_1", "mu_2"):
            if not getattr(self, name) > 0:
                raise ParameterError(f"{name} must be positive, got {getattr(self, name)}")


@dataclass(frozen=True)
class ControllerParams:
    r"""Parameters of :class:`rip_opt.ReactiveController`.

    Diffeomorphism (semnav defaults): ``p`` (R-function exponent), ``epsilon`` and ``varepsilon``
    (switch widths, m), ``mu_1``, ``mu_2``.  Field: gains ``k_linear``, ``k_angular``; range sensor with
    ``n_rays`` rays.  CBF-QP: look-ahead ``lookahead`` (m), class-K gain ``alpha``, safety ``margin`` (m),
    ``n_slots`` constraint slots, ``slack_penalty``, ``qp_solver`` name, ``use_filter`` (False: the
    field's input goes to the robot unfiltered).  Replanning thresholds
    ``eps_sigma`` and ``eps_mu`` (m); waypoint ``arrive_tolerance`` (m).  ``lf_disk_sides``: sides of
    the inscribed polygon that stands for the sensing disk in the local free space;
    ``barrier_inactive_value``: barrier value written into unused CBF slots.  ``field_margin`` (m):
    extra radius the navigation field gives the robot, so the field's safe set lies inside the
    filter's (choose it at least ``lookahead + max(margin, lookahead)``) and the filter only acts where
    the field's assumptions break; ``heading_law``: ``"model"`` turns by the
    semnav correction $\omega = (\hat\omega - (\partial\xi/\partial x \cdot e)\, v) / (d\xi/d\psi)$,
    ``"physical"`` aligns the heading
    with $Dh^{-1}$ of the model-space goal direction (same equilibria, robust where Dh is very
    anisotropic), ``"adaptive"`` (default) uses the model law where the condition number of Dh is at most
    ``anisotropy_limit`` and the physical law elsewhere; ``nominal_saturation``: the nominal input is saturated to this
    fraction of ``v_max``/``omega_max`` (an interior-point QP needs many more iterations when its
    optimum lies exactly on an input bound; the filter itself may still use the whole box).
    ``carry_barriers``: while holding, protect the robot and the carried object each by their own
    CBF-QP barriers (a second look-ahead point at the object's centre) instead of the circumscribed
    disk of radius ``r + ρ``, and let the field keep only ``max(r, ρ)`` clear, so the pair passes gaps
    it physically fits through (see :mod:`rip_opt.reactive.controller`; off by default: the paper's
    model).
    """

    p: float = 20.0
    epsilon: float = 0.4
    varepsilon: float = 0.4
    mu_1: float = 0.8
    mu_2: float = 0.05
    k_linear: float = 1.0
    k_angular: float = 3.0
    n_rays: int = 90
    lookahead: float = 0.05
    alpha: float = 2.0
    margin: float = 0.02
    n_slots: int = 12
    slack_penalty: float = 1e4
    qp_solver: str = "DAQP"
    use_filter: bool = True
    eps_sigma: float = 1e-3
    eps_mu: float = 0.3
    arrive_tolerance: float = 0.1
    lf_disk_sides: int = 32
    barrier_inactive_value: float = 1e3
    field_margin: float = 0.1
    heading_law: str = "adaptive"
    anisotropy_limit: float = 10.0
    nominal_saturation: float = 0.99
    carry_barriers: bool = False

    @property
    def diffeo(self) -> DiffeoParams:
        """The diffeomorphism's share of the table."""
        return DiffeoParams(self.p, self.epsilon, self.varepsilon, self.mu_1, self.mu_2)

    def __post_init__(self) -> None:
        if not self.p >= 1:
            raise ParameterError("p must be at least 1")
        for name in ("epsilon", "varepsilon", "mu_1", "mu_2", "k_linear", "k_angular", "alpha",
                     "slack_penalty", "arrive_tolerance", "eps_sigma", "eps_mu"):
            if not getattr(self, name) > 0:
                raise ParameterError(f"{name} must be positive")
        if self.lookahead < 0 or self.margin < 0:
            raise ParameterError("lookahead and margin must be non-negative")
        if self.n_rays < 8:
            raise ParameterError("n_rays must be at least 8")
        if self.n_slots < 1:
            raise ParameterError("n_slots must be at least 1")
        if self.lf_disk_sides < 8:
            raise ParameterError("lf_disk_sides must be at least 8")
        _check_qp_solver(self.qp_solver)
        if self.heading_law not in ("physical", "model", "adaptive"):
            raise ParameterError(
                f"heading_law must be 'physical', 'model' or 'adaptive', got {self.heading_law!r}")
        if not self.anisotropy_limit >= 1:
            raise ParameterError("anisotropy_limit must be at least 1")
        if self.field_margin < 0:
            raise ParameterError("field_margin must be non-negative")
        if not 0 < self.nominal_saturation <= 1:
            raise ParameterError("nominal_saturation must lie in (0, 1]")
        if not isinstance(self.carry_barriers, bool):
            raise ParameterError(f"carry_barriers must be true or false, got {self.carry_barriers!r}")
        if not self.barrier_inactive_value > 0:
            raise ParameterError("barrier_inactive_value must be positive")
        self.diffeo  # noqa: B018 - validates the diffeomorphism parameters
