"""Parameters of the informative tree planner (docs/concepts/informative-planning.md#the-tree)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from rip_opt.errors import ParameterError


@dataclass(frozen=True)
class TreePlannerParams:
    r"""Parameters of :class:`rip_opt.InformativeTreePlanner`.

    Input set $U$: ``n_headings`` headings $2\pi j / n$ ($j = 0, \dots, n-1$, $n$ = ``n_headings``) of
    length ``step``, plus the
    zero move "stay" when ``include_stay`` (another measurement from the same spot).  ``inputs``, when
    given, replaces the headings by an explicit list of moves ``[[dx, dy], ...]`` (``include_stay``
    still adds the zero move if it is not in the list).

    Sampling: ``p_v``/``p_u`` are the biases of the densities $f_V$ and $f_U$ (both $< 1$, which is what
    probabilistic completeness rests on); ``grid`` is the cell size that groups nodes into the sets
    $V_k$ (default ``step / 2``).

    Budget: the run stops after ``max_iterations`` set expansions, or ``time_budget`` seconds when one
    is given (default ``None``: no clock, so a seed gives the same plan on any machine), or at the first
    feasible node when ``stop_at_first``, or when the tree holds ``max_nodes`` nodes, or as soon as the
    best cost is within ``gap_tolerance`` of the certified lower bound
    (:mod:`rip_opt.informative.lower_bound`: $J \le (1 + \mathtt{gap\_tolerance})\, LB$).  ``max_depth`` caps the
    horizon $F$ (number of moves; ``None`` = no cap).

    Escalation: when the budget ends with no feasible node, or with a certified gap $J / LB$ above
    ``escalate_gap`` (default 1.05), the same tree grows on with the budget multiplied by
    ``escalation_factor``, at most ``escalation_rounds`` times (default ×4 twice: 2,000 → 8,000 → 32,000
    iterations).  With ``geodesic_seeds`` the seeds of :mod:`rip_opt.informative.geodesic` — shortest
    paths into the target's view, pursued with moves of at most ``step`` — are grafted onto the tree
    before the first escalation round (or when the tree is exhausted with the gap still above
    ``escalate_gap``); the run stops there if they come within ``gap_tolerance`` of the bound.
    With ``tighten_bound``, a gap still above ``escalate_gap`` at the end has the bound tightened by the
    chord reach (:meth:`rip_opt.informative.lower_bound.BoundModel.tighten`: a real path is straight
    moves of at most ``step``, not any curve of that length; its budget is counts — at most 4 tubes of at most
    20,000 cells, about 1.5 s at worst on the hard instances — plus ``tighten_seconds`` of wall clock when one
    is given (default ``None``: no clock, as for ``time_budget``); not with ``stop_at_first``, which asks for
    speed over the certificate), and the plan carries the tighter certificate.

    ``prune_bound`` stops extending a node whose cost plus the lower bound on its cost-to-go is no
    less than the best feasible cost (:meth:`rip_opt.informative.lower_bound.BoundModel.cost_to_go`).
    ``goal_field`` steers the biased input of ``f_U`` by the grid geodesic distance to the target
    (cell ``step / 2``) instead of the straight-line distance.

    ``epsilon`` is the localisation threshold $\varepsilon$ on $\det\Sigma_i$; ``seed`` seeds the sampling.
    ``objects_as_obstacles`` keeps the robot's waypoints and edges off the disks of the movable
    objects placed at their means (docs/concepts/models.md#workspace: objects are obstacles while not held).
    ``grasp_samples`` is the number of points on the grasp circle searched when the nearest point of
    the circle is blocked.

    ``prune_dominated`` stops extending a node when another node of its set $V_k$ has no larger cost,
    no larger $\det\Sigma_i$ (and, with a depth cap, no larger depth) and lies within
    ``dominance_radius`` of it (default: anywhere in the cell); without it the sets grow
    exponentially with the depth.  ``dominance_radius = 0`` restricts it to coincident positions,
    where it is exact.  ``batch_size`` iterations are drawn in a row and their expansions computed in
    one vectorised batch (segments, Riccati map); the sets are updated after each batch.
    """

    n_headings: int = 16
    step: float = 0.5
    include_stay: bool = True
    p_v: float = 0.7
    p_u: float = 0.7
    max_iterations: int = 2000
    time_budget: float | None = None
    epsilon: float = 1e-3
    seed: int = 0
    grid: float | None = None
    stop_at_first: bool = False
    max_depth: int | None = None
    max_nodes: int = 200_000
    inputs: tuple[tuple[float, float], ...] | None = None
    objects_as_obstacles: bool = True
    grasp_samples: int = 720
    prune_dominated: bool = True
    dominance_radius: float | None = None
    batch_size: int = 64
    prune_bound: bool = True
    gap_tolerance: float = 0.01
    escalation_factor: int = 4
    escalation_rounds: int = 2
    escalate_gap: float = 1.05
    goal_field: bool = True
    geodesic_seeds: bool = True
    tighten_bound: bool = True
    tighten_seconds: float | None = None

    def __post_init__(self) -> None:
        if self.n_headings < 1:
            raise ParameterError("n_headings must be at least 1")
        if not (math.isfinite(self.step) and self.step > 0):
            raise ParameterError("step must be positive and finite")
        for name in ("p_v", "p_u"):
            value = getattr(self, name)
            if not 0.0 <= value < 1.0:
                raise ParameterError(f"{name} must lie in [0, 1) (probabilistic completeness needs < 1)")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"seed must be a non-negative integer, got {self.seed!r}")
        if self.max_iterations < 1:
            raise ParameterError("max_iterations must be at least 1")
        if self.time_budget is not None and not (self.time_budget > 0):
            raise ParameterError("time_budget must be positive (seconds), or omitted for no clock limit")
        if self.tighten_seconds is not None and not (math.isfinite(self.tighten_seconds) and self.tighten_seconds > 0):
            raise ParameterError("tighten_seconds must be positive and finite (seconds), or omitted for no clock limit")
        if not (math.isfinite(self.gap_tolerance) and self.gap_tolerance >= 0):
            raise ParameterError("gap_tolerance must be a non-negative fraction (0.01 = stop within 1 % of the bound)")
        if self.escalation_factor < 1:
            raise ParameterError("escalation_factor must be at least 1")
        if self.escalation_rounds < 0:
            raise ParameterError("escalation_rounds must be non-negative (0 = no escalation)")
        if not self.escalate_gap >= 1.0:
            raise ParameterError("escalate_gap must be at least 1 (a certified gap J / LB is never below 1)")
        if not self.epsilon > 0:
            raise ParameterError("epsilon must be positive")
        if self.grid is not None and not (math.isfinite(self.grid) and self.grid > 0):
            raise ParameterError("grid must be positive")
        if self.max_depth is not None and self.max_depth < 0:
            raise ParameterError("max_depth must be non-negative (or omitted for no cap)")
        if self.max_nodes < 1:
            raise ParameterError("max_nodes must be at least 1")
        if self.batch_size < 1:
            raise ParameterError("batch_size must be at least 1")
        if self.grasp_samples < 8:
            raise ParameterError("grasp_samples must be at least 8")
        if self.dominance_radius is not None and not (math.isfinite(self.dominance_radius)
                                                       and self.dominance_radius >= 0):
            raise ParameterError("dominance_radius must be non-negative (or omitted for the whole cell)")
        if self.inputs is not None:
            if len(self.inputs) == 0:
                raise ParameterError("inputs must hold at least one move [dx, dy]")
            for k, move in enumerate(self.inputs):
                if len(move) != 2 or not all(math.isfinite(float(c)) for c in move):
                    raise ParameterError(f"inputs[{k}] must be a finite move [dx, dy], got {move!r}")
            if len({(float(a), float(b)) for a, b in self.inputs}) != len(self.inputs):
                raise ParameterError("inputs must not repeat a move")

    @property
    def cell_size(self) -> float:
        """The grid cell size that groups nodes into the sets V_k."""
        return self.grid if self.grid is not None else self.step / 2.0
