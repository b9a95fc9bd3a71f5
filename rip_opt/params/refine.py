"""Parameters of the CasADi/IPOPT refinement of informative paths (docs/concepts/informative-planning.md#refinement)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from rip_opt.errors import ParameterError

#: IPOPT linear solvers the refinement may ask for (only MUMPS ships with the CasADi wheels).
LINEAR_SOLVERS = ("mumps", "ma27", "ma57", "ma77", "ma86", "ma97", "pardiso", "spral")


@dataclass(frozen=True)
class RefineParams:
    r"""Parameters of :func:`rip_opt.refine`.

    ``enabled`` switches the refinement on.  NLP model: ``tau`` is the width (m) of the sigmoid that
    smooths the sensing-range indicator in the final solve; ``tau_start`` (m, ``None`` = off) starts a
    continuation ``tau_start → tau`` over ``continuation_stages`` solves (geometric), each warm-started
    from the previous one, so waypoints out of range still feel the pull of the range edge;
    ``distance_smoothing`` is $\eta$ of the smoothed distance $\sqrt{\lVert w - \mu\rVert^2 + \eta^2}$;
    ``epsilon_margin`` tightens the NLP's terminal bound to
    $\det\Sigma_i(F+1) \le \varepsilon\,(1 - \mathtt{epsilon\_margin})$; ``step_max`` (m,
    ``None`` = the longest move of the tree path) bounds every move.

    Cells: each is the box around its tree segment grown by ``cell_margin`` (m), cut by half-planes
    kept ``cell_clearance`` (m) off every obstacle; ``cell_rows`` is the smallest number of
    half-planes per cell the solver is built for (cells are padded to a multiple of it so solvers
    are reused); ``max_cell_planes`` bounds the separating planes of one cell.

    IPOPT: ``max_iter`` and ``max_cpu_time`` (s, per solve) bound it; ``tol`` is its tolerance;
    ``linear_solver`` its linear solver; ``warm_start`` seeds it with the tree path.

    Horizon reduction (after the solve at the tree's horizon): with ``horizon_reduction`` up to
    ``reduction_rounds`` further solves at shorter horizons ``F'``, each from the greedy shortcut of
    the best path so far resampled to ``F'`` moves (:func:`rip_opt.informative.refine.refine`).
    """

    enabled: bool = True
    tau: float = 0.05
    tau_start: float | None = 0.5
    continuation_stages: int = 3
    distance_smoothing: float = 0.01
    epsilon_margin: float = 0.01
    step_max: float | None = None
    cell_margin: float = 1.5
    cell_clearance: float = 1e-3
    cell_rows: int = 12
    max_cell_planes: int = 48
    max_iter: int = 200
    max_cpu_time: float = 2.0
    tol: float = 1e-6
    linear_solver: str = "mumps"
    warm_start: bool = True
    horizon_reduction: bool = True
    reduction_rounds: int = 3

    def __post_init__(self) -> None:
        def positive(name: str) -> None:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be a positive finite number, got {value!r}")

        for name in ("tau", "distance_smoothing", "cell_margin", "cell_clearance", "max_cpu_time", "tol"):
            positive(name)
        for name in ("tau_start", "step_max"):
            if getattr(self, name) is not None:
                positive(name)
        if self.tau_start is not None and self.tau_start < self.tau:
            raise ParameterError(f"tau_start ({self.tau_start}) must be at least tau ({self.tau}), or omitted")
        if not (isinstance(self.epsilon_margin, (int, float)) and 0.0 <= self.epsilon_margin < 1.0):
            raise ParameterError(f"epsilon_margin must lie in [0, 1), got {self.epsilon_margin!r}")
        for name, low in (("continuation_stages", 1), ("reduction_rounds", 1), ("cell_rows", 4),
                          ("max_cell_planes", 1), ("max_iter", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}")
        if self.linear_solver not in LINEAR_SOLVERS:
            raise ParameterError(f"linear_solver must be one of {list(LINEAR_SOLVERS)} (mumps ships with CasADi), "
                                 f"got {self.linear_solver!r}")
        if not all(isinstance(getattr(self, n), bool) for n in ("enabled", "warm_start", "horizon_reduction")):
            raise ParameterError("enabled, warm_start and horizon_reduction must be true or false")

    @property
    def tau_schedule(self) -> tuple[float, ...]:
        """The sigmoid widths of the successive solves, ending at ``tau``."""
        if self.tau_start is None or self.continuation_stages == 1 or self.tau_start == self.tau:
            return (self.tau,)
        n = self.continuation_stages
        ratio = (self.tau / self.tau_start) ** (1.0 / (n - 1))
        return (*(self.tau_start * ratio**j for j in range(n - 1)), self.tau)
