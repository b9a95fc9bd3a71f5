"""Parameters of the reactive controller, its diffeomorphism and its CBF-QP filter (DESIGN §7)."""

from __future__ import annotations

from dataclasses import dataclass

from rip_opt.errors import ParameterError


@dataclass(frozen=True)
class ControllerParams:
    """Parameters of :class:`rip_opt.ReactiveController`.

    Diffeomorphism (semnav defaults): ``p`` (R-function exponent), ``epsilon`` and ``varepsilon``
    (switch widths, m), ``mu_1``, ``mu_2``.  Field: gains ``k_linear``, ``k_angular``; range sensor with
    ``n_rays`` rays.  CBF-QP: look-ahead ``lookahead`` (m), class-K gain ``alpha``, safety ``margin`` (m),
    ``n_slots`` constraint slots, slack penalty, ``qp_solver`` name.  Replanning thresholds
    ``eps_sigma`` and ``eps_mu`` (m); waypoint ``arrive_tolerance`` (m).
    """

    p: float = 20.0
    epsilon: float = 0.4
    varepsilon: float = 0.4
    mu_1: float = 0.8
    mu_2: float = 0.05
    k_linear: float = 1.0
    k_angular: float = 1.0
    n_rays: int = 90
    lookahead: float = 0.05
    alpha: float = 2.0
    margin: float = 0.02
    n_slots: int = 12
    slack_penalty: float = 1e4
    qp_solver: str = "CLARABEL"
    use_filter: bool = True
    eps_sigma: float = 1e-3
    eps_mu: float = 0.3
    arrive_tolerance: float = 0.1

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
