"""Growth of the informative tree (Kantaros et al.; Tzes et al.; DESIGN §5).

Nodes are ``q = [x, Σ]``; node ``n`` stores its position, the covariance after the measurement taken
there, its depth and its cost ``J(n) = J(parent) + det Σ_i(n)`` (``J(root) = det Σ_i(ξ(x0, Σ0))``,
see :mod:`rip_opt.informative.evaluation`).  The nodes whose positions fall in the same grid cell
(side ``params.cell_size``) form a set ``V_k``.  One iteration:

1. sample a set with ``f_V``: with probability ``p_V`` uniformly among the open sets that hold a node
   of maximal depth, otherwise uniformly among all open sets;
2. sample an input with ``f_U``: with probability ``p_U`` the input ``δ ∈ U`` that brings the set's
   representative position (its first node) closest to the target — the object's mean ``μ_i`` until
   the object is visible from there, then the grasp point ``x*`` nearest to it — otherwise uniformly;
   both over the inputs that some node of the set has not applied yet (the uniform draw also when
   the biased input has been used up);
3. apply it to every node of the set at once (and, for speed, the draws of ``params.batch_size``
   consecutive iterations together — the sets' state is refreshed between batches):
   ``x_new = x + δ``; the disk swept along each segment must stay in free space (one vectorised
   shapely call); ``Σ_new = ξ(x_new, Σ)`` with the foundation's Riccati map on the whole batch.

Covariance carried per node: with a block-diagonal belief the target's 2×2 block only (a measurement
of object ``j`` changes block ``j`` alone, so the other objects cannot influence ``Σ_i``); otherwise the
joint ``2N × 2N`` covariance.

Bookkeeping that changes no result of the sampling scheme, only its waste:

* a node applies each input at most once (a repeated ``(node, δ)`` would recreate an identical child);
* nodes with ``det Σ_i ≤ ε`` are never extended (any extension only adds positive cost), nor nodes at
  the depth cap, nor nodes whose cost is already ≥ the best feasible cost (costs only grow);
* dominance within a set (``params.prune_dominated``): a node is not extended while another node of
  its set has no larger cost, no larger ``det Σ_i`` and (with a depth cap) no larger depth — the
  Pareto front of each cell is kept.  At coincident positions this is exact (the Riccati map and the
  determinant are monotone in the Loewner order); across a cell it trades the exponential growth of
  the sets for resolution completeness at the scale of the cell;
* a set is *open* while it holds a node with an input left to try; when no set is open the search space
  (under the depth cap) has been exhausted and the best node found is optimal.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from rip_opt.belief import Camera, block_dets, marginal_dets, riccati_map, riccati_map_blocks
from rip_opt.informative.grasp import GraspCircle
from rip_opt.informative.model import PlanningWorld
from rip_opt.params.planner import TreePlannerParams

logger = logging.getLogger(__name__)

#: Upper bound on the floats spent on joint covariances (8 bytes each): 32 MB.
JOINT_FLOAT_BUDGET = 4_000_000

_KEY_OFFSET = 1 << 20
_KEY_STRIDE = 1 << 21


@dataclass
class SearchOutcome:
    """What a run of :class:`TreeSearch` produced (indices refer to the search's node arrays)."""

    best: int = -1
    iterations: int = 0
    expansions: int = 0
    stop_reason: str = ""
    time_to_first: float | None = None
    history: list[tuple[float, float, float]] = field(default_factory=list)


class TreeSearch:
    """One tree growth toward the localisation of object ``target`` (module docstring)."""

    def __init__(
        self,
        start: np.ndarray,
        covariance: np.ndarray,
        means: np.ndarray,
        target: int,
        joint: bool,
        camera: Camera,
        world: PlanningWorld,
        params: TreePlannerParams,
        inputs: np.ndarray,
        stay: int | None,
        grasp: GraspCircle,
        rng: np.random.Generator,
        t0: float,
    ) -> None:
        self._t0 = t0
        self.camera = camera
        self.world = world
        self.params = params
        self.inputs = inputs
        self.stay = stay
        self.grasp = grasp
        self.rng = rng
        self.joint = joint
        self.target = target
        self.means = means
        self.mean_i = means[target:target + 1]
        self.max_depth = params.max_depth if params.max_depth is not None else np.iinfo(np.int64).max
        dim = covariance.shape[0]
        self.max_nodes = params.max_nodes
        if joint:
            self.max_nodes = max(1, min(self.max_nodes, JOINT_FLOAT_BUDGET // (dim * dim)))
        cap = min(self.max_nodes, 4096)
        n_inputs = inputs.shape[0]
        self.pos = np.zeros((cap, 2))
        self.parent = np.zeros(cap, dtype=np.int64)
        self.depth = np.zeros(cap, dtype=np.int64)
        self.cost = np.zeros(cap)
        self.det = np.zeros(cap)
        self.cov = np.zeros((cap, dim, dim))
        self.tried = np.zeros((cap, n_inputs), dtype=bool)
        self.n = 0
        self.best_cost = math.inf
        # sets V_k
        self._key_to_set: dict[int, int] = {}
        self._members: list[np.ndarray] = []
        self._front: list[np.ndarray] = []
        self._open = np.zeros(64, dtype=bool)
        self._set_depth = np.zeros(64, dtype=np.int64)
        self._greedy = np.zeros(64, dtype=np.int64)
        self._n_sets = 0
        self.outcome = SearchOutcome()
        # root: measure at the start
        root_cov = self._riccati(start[None, :], covariance[None, :, :])
        root_det = self._det(root_cov)
        self._append(start[None, :], np.array([-1]), np.array([0]), root_det.copy(), root_det, root_cov)

    # ------------------------------------------------------------------ model
    def _riccati(self, positions: np.ndarray, covs: np.ndarray) -> np.ndarray:
        """``ξ(x_new, Σ)`` on a batch (target block or joint covariance)."""
        if self.joint:
            return riccati_map(positions, covs, self.means, self.camera, self.world.sight)
        return riccati_map_blocks(positions, covs[:, None, :, :], self.mean_i, self.camera, self.world.sight)[:, 0]

    def _det(self, covs: np.ndarray) -> np.ndarray:
        return marginal_dets(covs, self.target) if self.joint else block_dets(covs)

    # ------------------------------------------------------------------ storage
    def _grow(self, needed: int) -> None:
        cap = self.pos.shape[0]
        if needed <= cap:
            return
        new_cap = max(needed, min(2 * cap, self.max_nodes))
        for name in ("pos", "parent", "depth", "cost", "det", "cov", "tried"):
            old = getattr(self, name)
            arr = np.zeros((new_cap, *old.shape[1:]), dtype=old.dtype)
            arr[:cap] = old
            setattr(self, name, arr)

    def _append(self, pos: np.ndarray, parent: np.ndarray, depth: np.ndarray, cost: np.ndarray,
                det: np.ndarray, cov: np.ndarray) -> np.ndarray:
        m = pos.shape[0]
        self._grow(self.n + m)
        sl = slice(self.n, self.n + m)
        self.pos[sl] = pos
        self.parent[sl] = parent
        self.depth[sl] = depth
        self.cost[sl] = cost
        self.det[sl] = det
        self.cov[sl] = cov
        ids = np.arange(self.n, self.n + m)
        self.n += m
        feasible = det <= self.params.epsilon
        if np.any(feasible):
            j = int(np.argmin(np.where(feasible, cost, np.inf)))
            if cost[j] < self.best_cost:
                self._improve(int(ids[j]), float(cost[j]))
        expandable = ~feasible & (depth < self.max_depth) & (cost < self.best_cost)
        if np.any(expandable):
            self._assign(ids[expandable])
        return ids

    def _improve(self, node: int, cost: float) -> None:
        elapsed = time.perf_counter() - self._t0
        self.best_cost = cost
        self.outcome.best = node
        self.outcome.history.append((float(self.outcome.iterations), elapsed, cost))
        if self.outcome.time_to_first is None:
            self.outcome.time_to_first = elapsed
        logger.debug("iteration %d: new best cost %.6g at node %d", self.outcome.iterations, cost, node)

    # ------------------------------------------------------------------ sets V_k
    def _assign(self, ids: np.ndarray) -> None:
        cell = self.params.cell_size
        k = np.floor(self.pos[ids] / cell).astype(np.int64) + _KEY_OFFSET
        codes = k[:, 0] * _KEY_STRIDE + k[:, 1]
        if codes.min() == codes.max():
            self._add_to_set(int(codes[0]), ids)
            return
        uniq, inverse = np.unique(codes, return_inverse=True)
        for g, code in enumerate(uniq):
            self._add_to_set(int(code), ids[inverse == g])

    def _add_to_set(self, code: int, ids: np.ndarray) -> None:
        s = self._key_to_set.get(code)
        if s is None:
            keep = ~self._dominated(ids) if self.params.prune_dominated else np.ones(ids.size, dtype=bool)
            self._new_set(code, ids[keep])
            return
        front = self._front[s]
        pool = np.concatenate([front, ids])
        keep = ~self._dominated(pool) if self.params.prune_dominated else np.ones(pool.size, dtype=bool)
        if not np.any(keep[front.size:]):
            return
        fresh = ids[keep[front.size:]]
        dropped = front[~keep[:front.size]]
        self._front[s] = pool[keep]
        members = self._members[s] if self._open[s] else ids[:0]
        if dropped.size and members.size:
            members = members[~np.isin(members, dropped)]
        members = np.concatenate([members, fresh])
        self._members[s] = members
        self._open[s] = True
        self._set_depth[s] = int(self.depth[members].max())

    def _dominated(self, ids: np.ndarray) -> np.ndarray:
        """Which of ``ids`` (one cell) another node of ``ids`` dominates.

        ``a`` dominates ``b`` when ``J(a) ≤ J(b)``, ``Σ_i(a) ⪯ Σ_i(b)`` and (with a depth cap)
        ``depth(a) ≤ depth(b)``, the positions being at most ``params.dominance_radius`` apart (the
        whole cell when None); ties keep the earlier node.  With a block-diagonal belief
        ``Σ_i = (Σ_i(0)⁻¹ + a I)⁻¹`` for a scalar information ``a`` (isotropic readings), so the
        Loewner order is the order of the determinants; for a joint belief the determinant order is
        used as the surrogate.
        """
        if ids.size < 2:
            return np.zeros(ids.size, dtype=bool)
        c = self.cost[ids]
        d = self.det[ids]
        le = (c[:, None] <= c[None, :]) & (d[:, None] <= d[None, :])
        eq = (c[:, None] == c[None, :]) & (d[:, None] == d[None, :])
        if self.params.max_depth is not None:
            h = self.depth[ids]
            le &= h[:, None] <= h[None, :]
            eq &= h[:, None] == h[None, :]
        radius = self.params.dominance_radius
        if radius is not None:
            x = self.pos[ids]
            gap = x[:, None, :] - x[None, :, :]
            le &= np.einsum("ijk,ijk->ij", gap, gap) <= radius * radius + 1e-18
        order = np.arange(ids.size)
        dom = le & (~eq | (order[:, None] < order[None, :]))
        np.fill_diagonal(dom, False)
        return np.any(dom, axis=0)

    def _new_set(self, code: int, ids: np.ndarray) -> int:
        s = self._n_sets
        if s >= self._open.shape[0]:
            grow = self._open.shape[0]
            self._open = np.concatenate([self._open, np.zeros(grow, dtype=bool)])
            self._set_depth = np.concatenate([self._set_depth, np.zeros(grow, dtype=np.int64)])
            self._greedy = np.concatenate([self._greedy, np.zeros(grow, dtype=np.int64)])
        self._n_sets += 1
        self._key_to_set[code] = s
        self._members.append(ids)
        self._front.append(ids)
        self._open[s] = True
        self._set_depth[s] = int(self.depth[ids].max())
        self._greedy[s] = self._greedy_input(self.pos[ids[0]])
        return s

    def _greedy_input(self, x: np.ndarray) -> int:
        """The input of ``f_U``'s bias: toward ``μ_i`` until the object is visible from ``x``, then ``x*``."""
        goal = self.mean_i[0]
        if self.grasp.has_free_point and bool(self.camera.visibility(x[None, :], self.mean_i, self.world.sight)[0, 0]):
            near = self.grasp.nearest(x)
            if near is not None:
                goal = near
        reach = x[None, :] + self.inputs - goal[None, :]
        return int(np.argmin(np.einsum("ij,ij->i", reach, reach)))

    # ------------------------------------------------------------------ growth
    def run(self) -> SearchOutcome:
        """Grow the tree until the budget or the search space is exhausted (module docstring)."""
        params = self.params
        rng = self.rng
        out = self.outcome
        deadline = self._t0 + params.time_budget
        while True:
            if params.stop_at_first and out.best >= 0:
                out.stop_reason = "first_feasible"
                break
            if out.iterations >= params.max_iterations:
                out.stop_reason = "iterations"
                break
            if time.perf_counter() >= deadline:
                out.stop_reason = "time"
                break
            if self.n >= self.max_nodes:
                out.stop_reason = "node_limit"
                break
            open_ids = np.flatnonzero(self._open[:self._n_sets])
            if open_ids.size == 0:
                out.stop_reason = "exhausted"
                break
            rounds = min(params.batch_size, params.max_iterations - out.iterations)
            chosen_parents: list[np.ndarray] = []
            chosen_inputs: list[int] = []
            for _ in range(rounds):
                if open_ids.size == 0:
                    break
                out.iterations += 1
                if rng.random() < params.p_v:
                    depths = self._set_depth[open_ids]
                    candidates = open_ids[depths == depths.max()]
                    s = int(candidates[rng.integers(candidates.size)])
                else:
                    s = int(open_ids[rng.integers(open_ids.size)])
                parents, u = self._choose(s)
                if parents.size:
                    chosen_parents.append(parents)
                    chosen_inputs.append(u)
                if not self._open[s]:
                    open_ids = open_ids[open_ids != s]
            if chosen_parents:
                self._extend(chosen_parents, chosen_inputs)
        return out

    def _choose(self, s: int) -> tuple[np.ndarray, int]:
        """Draw an input for set ``s`` from ``f_U`` among the inputs its nodes have left; mark it applied.

        Returns the nodes of ``s`` that take the input and the input's index.
        """
        ids = self._members[s]
        alive = self.cost[ids] < self.best_cost
        if not np.all(alive):
            ids = ids[alive]
        avail = ~self.tried[ids]
        usable = np.any(avail, axis=0)
        greedy = int(self._greedy[s])
        biased = self.rng.random() < self.params.p_u
        if ids.size == 0 or not usable.any():
            self._members[s] = ids[:0]
            self._open[s] = False
            return ids[:0], -1
        if biased and usable[greedy]:
            u = greedy
        else:
            choices = np.flatnonzero(usable)
            u = int(choices[self.rng.integers(choices.size)])
        pick = avail[:, u]
        parents = ids[pick]
        self.tried[parents, u] = True
        avail[pick, u] = False
        remaining = np.any(avail, axis=1)
        if not np.all(remaining):
            ids = ids[remaining]
        self._members[s] = ids
        if ids.size == 0:
            self._open[s] = False
        else:
            self._set_depth[s] = int(self.depth[ids].max())
        return parents, u

    def _extend(self, parent_groups: list[np.ndarray], inputs: list[int]) -> None:
        """Apply the chosen inputs to their nodes in one vectorised batch (segments, Riccati map, sets)."""
        parents = np.concatenate(parent_groups)
        sizes = np.array([g.size for g in parent_groups])
        u = np.repeat(np.array(inputs, dtype=np.int64), sizes)
        self.outcome.expansions += int(parents.size)
        start = self.pos[parents]
        end = start + self.inputs[u]
        moving = u != self.stay if self.stay is not None else np.ones(u.size, dtype=bool)
        if np.any(moving):
            free = np.ones(u.size, dtype=bool)
            free[moving] = self.world.tree_space.segments_free(start[moving], end[moving])
            if not np.all(free):
                parents, end = parents[free], end[free]
                if parents.size == 0:
                    return
        room = self.max_nodes - self.n
        if parents.size > room:
            parents, end = parents[:room], end[:room]
        covs = self._riccati(end, self.cov[parents])
        dets = self._det(covs)
        self._append(end, parents, self.depth[parents] + 1, self.cost[parents] + dets, dets, covs)

    # ------------------------------------------------------------------ results
    def branch(self, node: int) -> np.ndarray:
        """Node indices from the root to ``node``."""
        chain = []
        while node >= 0:
            chain.append(node)
            node = int(self.parent[node])
        return np.array(chain[::-1], dtype=np.int64)

    def most_informative(self) -> int:
        """The node with the smallest ``det Σ_i`` (ties: the cheaper)."""
        order = np.lexsort((self.cost[:self.n], self.det[:self.n]))
        return int(order[0])
