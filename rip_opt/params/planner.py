"""Parameters of the informative tree planner (DESIGN §5)."""

from __future__ import annotations

from dataclasses import dataclass

from rip_opt.errors import ParameterError


@dataclass(frozen=True)
class TreePlannerParams:
    """Parameters of :class:`rip_opt.InformativeTreePlanner`.

    ``n_headings`` headings of length ``step`` plus an optional "stay" input form the input set U;
    ``p_v``/``p_u`` are the biases of the sampling densities f_V and f_U (both < 1, which is what
    probabilistic completeness rests on); the run stops after ``max_iterations`` or
    ``time_budget`` seconds, whichever comes first; ``epsilon`` is the localisation threshold on
    ``det Σ_i``; ``grid`` is the cell size that groups nodes into the sets V_k (default: step / 2).
    """

    n_headings: int = 16
    step: float = 0.5
    include_stay: bool = True
    p_v: float = 0.7
    p_u: float = 0.7
    max_iterations: int = 2000
    time_budget: float = 2.0
    epsilon: float = 1e-3
    seed: int = 0
    grid: float | None = None
    stop_at_first: bool = False

    def __post_init__(self) -> None:
        if self.n_headings < 1:
            raise ParameterError("n_headings must be at least 1")
        if not self.step > 0:
            raise ParameterError("step must be positive")
        for name in ("p_v", "p_u"):
            value = getattr(self, name)
            if not 0.0 <= value < 1.0:
                raise ParameterError(f"{name} must lie in [0, 1) (probabilistic completeness needs < 1)")
        if self.max_iterations < 1:
            raise ParameterError("max_iterations must be at least 1")
        if not self.time_budget > 0:
            raise ParameterError("time_budget must be positive (seconds)")
        if not self.epsilon > 0:
            raise ParameterError("epsilon must be positive")
        if self.grid is not None and not self.grid > 0:
            raise ParameterError("grid must be positive")
