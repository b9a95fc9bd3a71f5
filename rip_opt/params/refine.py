"""Parameters of the CasADi/IPOPT refinement of informative paths (DESIGN §6)."""

from __future__ import annotations

from dataclasses import dataclass

from rip_opt.errors import ParameterError


@dataclass(frozen=True)
class RefineParams:
    """Parameters of :func:`rip_opt.refine`.

    ``enabled`` switches the refinement on; ``tau`` is the width (m) of the sigmoid that smooths the
    sensing-range indicator; ``max_iter`` and ``max_cpu_time`` bound IPOPT; ``tol`` is its tolerance;
    ``linear_solver`` its linear solver; ``warm_start`` seeds IPOPT with the tree path.
    """

    enabled: bool = True
    tau: float = 0.05
    max_iter: int = 200
    max_cpu_time: float = 2.0
    tol: float = 1e-6
    linear_solver: str = "mumps"
    warm_start: bool = True

    def __post_init__(self) -> None:
        if not self.tau > 0:
            raise ParameterError("tau must be positive")
        if self.max_iter < 1:
            raise ParameterError("max_iter must be at least 1")
        if not self.max_cpu_time > 0:
            raise ParameterError("max_cpu_time must be positive")
        if not self.tol > 0:
            raise ParameterError("tol must be positive")
