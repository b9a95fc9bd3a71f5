"""Growth of the informative tree (Kantaros et al.; Tzes et al.;
docs/concepts/informative-planning.md#growing-the-tree).

Nodes are ``q = [x, Σ]``; node ``n`` stores its position, the covariance after the measurement taken
there, its depth and its cost ``J(n) = J(parent) + det Σ_i(n)`` (``J(root) = det Σ_i(ξ(x0, Σ0))``,
see :mod:`rip_opt.informative.evaluation`).  The nodes whose positions fall in the same grid cell
(side ``params.cell_size``) form a set ``V_k``.  One iteration:

1. sample a set with ``f_V``: with probability ``p_V`` uniformly among the open sets that hold a node
   of maximal depth, otherwise uniformly among all open sets;
2. sample an input with ``f_U``: with probability ``p_U`` the input ``δ ∈ U`` that brings the set's
   representative position (its first node) closest to the target — by default in the grid geodesic
   distance to the target's grasp circle through free space (:class:`rip_opt.informative.model.GoalField`,
   so walls are gone around rather than run into); with ``goal_field = false`` in straight-line
   distance to the object's mean ``μ_i`` until the object is visible from there, then to the grasp
   point ``x*`` nearest to it — otherwise uniformly;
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
  the depth cap, nor nodes whose cost plus a lower bound on their cost-to-go
  (:meth:`rip_opt.informative.lower_bound.BoundModel.cost_to_go`, computed once an incumbent exists)
  is already ≥ the best feasible cost — exact branch and bound: no completion of such a node can win;
* the run stops as soon as the best cost is within ``gap_tolerance`` of the certified lower bound;
* dominance within a set (``params.prune_dominated``): a node is not extended while another node of
  its set has no larger cost, a covariance no larger in the Loewner order and (with a depth cap) no
  larger depth — the Pareto front of each cell is kept.  The covariance compared is what the future
  cost depends on: the target block for a block-diagonal belief (there the Loewner order is the order
  of ``det Σ_i``), the whole joint covariance otherwise (correlated priors: the other objects' blocks
  and cross terms shape every later ``Σ_i``).  At coincident positions this is exact (the Riccati map
  and the determinant are monotone in the Loewner order); across a cell it trades the exponential
  growth of the sets for resolution completeness at the scale of the cell;
* :meth:`TreeSearch.graft` adds a given path (moves of at most the longest input, free segments) as a
  chain of ordinary nodes — the planner's geodesic seeds; the tree then grows on from them;
* a set is *open* while it holds a node with an input left to try; when no set is open the search space
  (under the depth cap) has been exhausted and the best node found is optimal.

Implementation: after dominance pruning a set holds few nodes, so the per-iteration work (steps 1–2)
runs on plain Python lists — per node its cost, ``det Σ_i``, depth and a bit mask of the inputs it has
applied; per set its members and front; the open sets in increasing index order, overall and bucketed by
set depth — while the per-batch work (segments, Riccati map, cell codes, biased inputs of new sets) is
vectorised over the whole batch.  Comparisons within a cell involve only pairs with a new node (front
nodes never dominate each other).
"""

from __future__ import annotations

import bisect
import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np
import shapely

from rip_opt.belief import Camera, block_dets, marginal_dets, riccati_map, riccati_map_blocks, update_blocks
from rip_opt.informative.grasp import GraspCircle
from rip_opt.informative.lower_bound import BoundModel
from rip_opt.informative.model import GoalField, PlanningWorld
from rip_opt.params.planner import TreePlannerParams

logger = logging.getLogger(__name__)

#: Upper bound on the floats spent on joint covariances (8 bytes each): 32 MB.
JOINT_FLOAT_BUDGET = 4_000_000

_KEY_OFFSET = 1 << 20
_KEY_STRIDE = 1 << 21


def _set_bits(mask: int) -> tuple[int, ...]:
    """The indices of the set bits of ``mask``, in increasing order."""
    return tuple(j for j in range(mask.bit_length()) if mask >> j & 1)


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
        *,
        bound: BoundModel | None = None,
        lower: float = 0.0,
        field: GoalField | None = None,
    ) -> None:
        self._t0 = t0
        self.bound_model = bound if params.prune_bound else None
        self.lower = float(lower)
        self.field = field
        self.camera = camera
        self.world = world
        self.params = params
        self.inputs = inputs
        self.stay = stay
        self.grasp = grasp
        self.rng = rng
        # uniform draws taken from the generator in blocks (one numpy call per block instead of per draw);
        # an integer in [0, n) is floor(u n)
        self._uniforms: list[float] = []
        self._next_uniform = 0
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
        self.pos = np.zeros((cap, 2))
        self.parent = np.zeros(cap, dtype=np.int64)
        self.depth = np.zeros(cap, dtype=np.int64)
        self.cost = np.zeros(cap)
        self.det = np.zeros(cap)
        self.cov = np.zeros((cap, dim, dim))
        self.n = 0
        self.best_cost = math.inf
        # per-node values read one at a time by the bookkeeping, as Python lists (cheaper than numpy scalars);
        # ``_tried[n]`` is the bit mask of the inputs node n has applied
        self._cost: list[float] = []
        self._det: list[float] = []
        self._depth: list[int] = []
        self._tried: list[int] = []
        # ``_bound[n]`` = J(n) + a lower bound on its cost-to-go (J(n) alone without a bound model)
        self._bound: list[float] = []
        self._all_inputs = (1 << inputs.shape[0]) - 1
        self._bits: dict[int, tuple[int, ...]] = {}  # set bits of the input masks met so far
        # sets V_k: members (nodes with an input left), Pareto front, open flag, depth, biased input
        self._key_to_set: dict[int, int] = {}
        self._members: list[list[int]] = []
        self._front: list[list[int]] = []
        self._open: list[bool] = []
        self._set_depth: list[int] = []
        self._greedy: list[int] = []
        # the open sets in increasing index order, overall and per set depth
        self._open_sorted: list[int] = []
        self._by_depth: dict[int, list[int]] = {}
        self.outcome = SearchOutcome()
        # root: measure at the start
        root_cov = self._riccati(start[None, :], covariance[None, :, :])
        root_det = self._det_of(root_cov)
        self._append(start[None, :], np.array([-1]), np.array([0]), root_det.copy(), root_det, root_cov)

    # ------------------------------------------------------------------ model
    def _riccati(self, positions: np.ndarray, covs: np.ndarray) -> np.ndarray:
        """``ξ(x_new, Σ)`` on a batch (target block or joint covariance)."""
        if self.joint:
            return riccati_map(positions, covs, self.means, self.camera, self.world.sight)
        return riccati_map_blocks(positions, covs[:, None, :, :], self.mean_i, self.camera, self.world.sight)[:, 0]

    def _det_of(self, covs: np.ndarray) -> np.ndarray:
        return marginal_dets(covs, self.target) if self.joint else block_dets(covs)

    # ------------------------------------------------------------------ storage
    def _grow(self, needed: int) -> None:
        cap = self.pos.shape[0]
        if needed <= cap:
            return
        new_cap = max(needed, min(2 * cap, self.max_nodes))
        for name in ("pos", "parent", "depth", "cost", "det", "cov"):
            old = getattr(self, name)
            arr = np.zeros((new_cap, *old.shape[1:]), dtype=old.dtype)
            arr[:cap] = old
            setattr(self, name, arr)

    def _append(self, pos: np.ndarray, parent: np.ndarray, depth: np.ndarray, cost: np.ndarray,
                det: np.ndarray, cov: np.ndarray, seen: np.ndarray | None = None) -> None:
        """Store new nodes and add the expandable ones to their sets; ``seen`` (optional) tells whether the
        target is visible from each new position (it saves a visibility query for the biased inputs)."""
        m = pos.shape[0]
        self._grow(self.n + m)
        first = self.n
        sl = slice(first, first + m)
        self.pos[sl] = pos
        self.parent[sl] = parent
        self.depth[sl] = depth
        self.cost[sl] = cost
        self.det[sl] = det
        self.cov[sl] = cov
        self.n += m
        self._cost.extend(cost.tolist())
        self._det.extend(det.tolist())
        self._depth.extend(depth.tolist())
        self._tried.extend([0] * m)
        feasible = det <= self.params.epsilon
        bound = cost
        if self.bound_model is not None and math.isfinite(self.best_cost) and not np.all(feasible):
            bound = self._with_cost_to_go(pos, cov, cost, feasible)
        self._bound.extend(bound.tolist())
        if np.any(feasible):
            j = int(np.argmin(np.where(feasible, cost, np.inf)))
            if cost[j] < self.best_cost:
                first_incumbent = not math.isfinite(self.best_cost)
                self._improve(first + j, float(cost[j]))
                if first_incumbent and self.bound_model is not None:
                    # the cost-to-go bounds matter only against an incumbent: compute them for every node now
                    n = self.n
                    every = self._with_cost_to_go(self.pos[:n], self.cov[:n], self.cost[:n],
                                                  self.det[:n] <= self.params.epsilon)
                    self._bound[:] = every.tolist()
                    bound = every[first:]
        expandable = ~feasible & (depth < self.max_depth) & (bound < self.best_cost)
        if np.any(expandable):
            rows = np.flatnonzero(expandable)
            self._assign(rows + first, None if seen is None else seen[rows])

    def _with_cost_to_go(self, pos: np.ndarray, cov: np.ndarray, cost: np.ndarray,
                         feasible: np.ndarray) -> np.ndarray:
        """``J + `` the cost-to-go bound of the nodes not yet localised (``J`` for the others)."""
        assert self.bound_model is not None
        bound = np.array(cost, dtype=float)
        rows = np.flatnonzero(~feasible)
        if rows.size:
            bound[rows] += self.bound_model.cost_to_go(pos[rows], cov[rows], self.joint, self.params.epsilon)
        return bound

    def _improve(self, node: int, cost: float) -> None:
        elapsed = time.perf_counter() - self._t0
        self.best_cost = cost
        self.outcome.best = node
        self.outcome.history.append((float(self.outcome.iterations), elapsed, cost))
        if self.outcome.time_to_first is None:
            self.outcome.time_to_first = elapsed
        logger.debug("iteration %d: new best cost %.6g at node %d", self.outcome.iterations, cost, node)

    # ------------------------------------------------------------------ sets V_k
    def _assign(self, ids: np.ndarray, seen: np.ndarray | None) -> None:
        """Add new nodes (increasing indices) to the sets of their cells; new sets are numbered by cell code."""
        cell = self.params.cell_size
        k = np.floor(self.pos[ids] / cell).astype(np.int64) + _KEY_OFFSET
        codes = (k[:, 0] * _KEY_STRIDE + k[:, 1]).tolist()
        groups: dict[int, list[int]] = {}
        for node, code in zip(ids.tolist(), codes, strict=True):
            group = groups.get(code)
            if group is None:
                groups[code] = [node]
            else:
                group.append(node)
        new_sets: list[int] = []
        representatives: list[int] = []
        row_of = {node: row for row, node in enumerate(ids.tolist())} if seen is not None else {}
        for code in sorted(groups):
            group = groups[code]
            s = self._key_to_set.get(code)
            if s is None:
                kept = self._undominated(group, 0) if len(group) > 1 else group
                s = self._new_set(code, kept)
                new_sets.append(s)
                representatives.append(kept[0])
            else:
                self._add_to_set(s, group)
        if new_sets:
            rep_seen = None if seen is None else seen[[row_of[node] for node in representatives]]
            greedy = self._greedy_inputs(self.pos[representatives], rep_seen)
            for s, u in zip(new_sets, greedy.tolist(), strict=True):
                self._greedy[s] = u

    def _add_to_set(self, s: int, ids: list[int]) -> None:
        front = self._front[s]
        n_front = len(front)
        pool = front + ids
        kept = self._undominated(pool, n_front)
        n_old = sum(1 for node in kept if node < ids[0]) if kept else 0
        if n_old == len(kept):
            return  # no new node survives: the set is left as it was
        fresh = kept[n_old:]
        self._front[s] = kept
        members = self._members[s] if self._open[s] else []
        if n_old < n_front and members:
            survivors = set(kept[:n_old])
            dropped = [node for node in front if node not in survivors]
            gone = set(dropped)
            members = [node for node in members if node not in gone]
        members = members + fresh
        self._members[s] = members
        depth = self._depth
        self._set_depth_of(s, max(depth[node] for node in members))

    def _undominated(self, pool: list[int], n_front: int) -> list[int]:
        """The nodes of ``pool`` (one cell, increasing indices, the first ``n_front`` its Pareto front) that no
        other node of ``pool`` dominates (:meth:`_dominated`).

        Front nodes never dominate each other (each entered its front undominated by the others, and the
        relation does not change), so only the pairs with a new node are compared.
        """
        if not self.params.prune_dominated:
            return pool
        if self.joint or self.params.dominance_radius is not None or len(pool) * (len(pool) - n_front) > 64:
            ids = np.array(pool, dtype=np.int64)
            return ids[~self._dominated(ids, n_front)].tolist()
        cost, det, depth = self._cost, self._det, self._depth
        capped = self.params.max_depth is not None
        keys = [(cost[n], det[n], depth[n] if capped else 0) for n in pool]
        kept = []
        for b, (cb, db, hb) in enumerate(keys):
            rivals = range(len(pool)) if b >= n_front else range(n_front, len(pool))
            for a in rivals:
                ca, da, ha = keys[a]
                if ca <= cb and da <= db and ha <= hb and a != b and (a < b or ca != cb or da != db or ha != hb):
                    break
            else:
                kept.append(pool[b])
        return kept

    def _dominated(self, ids: np.ndarray, n_front: int = 0) -> np.ndarray:
        """Which of ``ids`` (one cell) another node of ``ids`` dominates.

        ``a`` dominates ``b`` when ``J(a) ≤ J(b)``, ``Σ_i(a) ⪯ Σ_i(b)`` and (with a depth cap)
        ``depth(a) ≤ depth(b)``, the positions being at most ``params.dominance_radius`` apart (the
        whole cell when None); ties keep the earlier node.  The first ``n_front`` of ``ids`` are a Pareto
        front: pairs of them are not compared again.  With a block-diagonal belief
        ``Σ_i = (Σ_i(0)⁻¹ + a I)⁻¹`` for a scalar information ``a`` (isotropic readings), so the
        Loewner order is the order of the determinants; with a joint belief every future ``Σ_i``
        depends on the whole joint covariance, so ``Σ(a) ⪯ Σ(b)`` is checked on all of it (the Riccati
        map and the marginal determinant are monotone in that order).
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
        if n_front > 1:
            dom[:n_front, :n_front] = False
        if self.joint and np.any(dom):
            # the whole joint covariance in the Loewner order: Σ(b) − Σ(a) ⪰ 0; a negative diagonal entry of
            # the difference already rules it out, the eigenvalues decide the rest
            a, b = np.nonzero(dom)
            cov = self.cov[ids]
            scale = 1e-12 * np.maximum(np.abs(cov).max(axis=(1, 2)), 1e-300)
            diag = np.einsum("nii->ni", cov)
            maybe = np.all(diag[b] - diag[a] >= -scale[b, None], axis=1)
            ok = np.zeros(a.size, dtype=bool)
            if np.any(maybe):
                diff = cov[b[maybe]] - cov[a[maybe]]
                ok[maybe] = np.linalg.eigvalsh(0.5 * (diff + np.swapaxes(diff, 1, 2)))[:, 0] >= -scale[b[maybe]]
            dom[a[~ok], b[~ok]] = False
        return np.any(dom, axis=0)

    def _new_set(self, code: int, ids: list[int]) -> int:
        s = len(self._members)
        self._key_to_set[code] = s
        self._members.append(ids)
        self._front.append(ids)
        self._open.append(False)
        self._set_depth.append(0)
        self._greedy.append(0)
        self._set_depth_of(s, max(self._depth[node] for node in ids))
        return s

    def _set_depth_of(self, s: int, depth: int) -> None:
        """Open set ``s`` (if closed) with set depth ``depth``, keeping the sorted open lists."""
        if self._open[s]:
            old = self._set_depth[s]
            if old == depth:
                return
            self._unlist(self._by_depth, old, s)
        else:
            self._open[s] = True
            bisect.insort(self._open_sorted, s)
        self._set_depth[s] = depth
        bucket = self._by_depth.get(depth)
        if bucket is None:
            self._by_depth[depth] = [s]
        else:
            bisect.insort(bucket, s)

    def _close(self, s: int) -> None:
        self._members[s] = []
        self._open[s] = False
        self._unlist(self._by_depth, self._set_depth[s], s)
        del self._open_sorted[bisect.bisect_left(self._open_sorted, s)]

    @staticmethod
    def _unlist(buckets: dict[int, list[int]], depth: int, s: int) -> None:
        bucket = buckets[depth]
        del bucket[bisect.bisect_left(bucket, s)]
        if not bucket:
            del buckets[depth]

    def _greedy_inputs(self, x: np.ndarray, seen: np.ndarray | None = None) -> np.ndarray:
        """The inputs of ``f_U``'s bias from positions ``x`` ``(n, 2)``: toward ``μ_i`` until the object is
        visible from there (``seen``, computed when None), then toward the grasp point ``x*`` nearest to it."""
        if self.field is not None:
            reach = x[:, None, :] + self.inputs[None, :, :]
            h = self.field.values(reach)
            if np.all(np.isfinite(h.min(axis=1))):
                gap = reach - self.mean_i[None, :, :]
                # ties (e.g. "stay" at the goal) go to the input nearest to the mean
                return np.argmin(h + 1e-9 * np.sqrt(np.einsum("nij,nij->ni", gap, gap)), axis=1)
        goal = np.repeat(self.mean_i, x.shape[0], axis=0)
        if self.grasp.has_free_point:
            if seen is None:
                seen = self.camera.visibility(x, self.mean_i, self.world.sight)[:, 0]
            if np.any(seen):
                near, found = self.grasp.nearest_each(x[seen])
                rows = np.flatnonzero(seen)[found]
                goal[rows] = near[found]
        reach = x[:, None, :] + self.inputs[None, :, :] - goal[:, None, :]
        return np.argmin(np.einsum("nij,nij->ni", reach, reach), axis=1)

    # ------------------------------------------------------------------ growth
    def run(self, max_iterations: int | None = None) -> SearchOutcome:
        """Grow the tree until the budget or the search space is exhausted (module docstring).

        Each iteration samples a set ``V_k`` from ``f_V`` (probability ``p_V`` spread over the sets holding
        a node of maximal depth, ``1 − p_V`` uniform over all sets), an input ``δ`` from ``f_U``
        (probability ``p_U`` on the input closest to the target, the rest uniform), and extends every
        node of ``V_k``: ``x_new = x + δ`` (segment collision-free), ``Σ_new = ξ(x_new, Σ)``,
        ``J(new) = J(parent) + det Σ_i(new)``.
        """
        params = self.params
        uniform = self._uniform
        out = self.outcome
        budget = params.max_iterations if max_iterations is None else int(max_iterations)
        deadline = math.inf if params.time_budget is None else self._t0 + params.time_budget
        target = (1.0 + params.gap_tolerance) * self.lower if self.lower > 0 else -math.inf
        open_sorted, by_depth = self._open_sorted, self._by_depth
        while True:
            if params.stop_at_first and out.best >= 0:
                out.stop_reason = "first_feasible"
                break
            if self.best_cost <= target:
                out.stop_reason = "within_bound"
                break
            if out.iterations >= budget:
                out.stop_reason = "iterations"
                break
            if time.perf_counter() >= deadline:
                out.stop_reason = "time"
                break
            if self.n >= self.max_nodes:
                out.stop_reason = "node_limit"
                break
            if not open_sorted:
                out.stop_reason = "exhausted"
                break
            rounds = min(params.batch_size, budget - out.iterations)
            chosen_parents: list[int] = []
            chosen_inputs: list[int] = []
            for _ in range(rounds):
                if not open_sorted:
                    break
                out.iterations += 1
                if uniform() < params.p_v:
                    candidates = by_depth[max(by_depth)]
                    s = candidates[int(uniform() * len(candidates))] if len(candidates) > 1 else candidates[0]
                else:
                    s = open_sorted[int(uniform() * len(open_sorted))] if len(open_sorted) > 1 else open_sorted[0]
                u = self._choose(s, chosen_parents)
                if u >= 0:
                    chosen_inputs.extend([u] * (len(chosen_parents) - len(chosen_inputs)))
            if chosen_parents:
                self._extend(chosen_parents, chosen_inputs)
        return out

    def _uniform(self) -> float:
        """The next uniform draw in [0, 1) of the seeded generator."""
        k = self._next_uniform
        if k >= len(self._uniforms):
            self._uniforms = self.rng.random(4096).tolist()
            k = 0
        self._next_uniform = k + 1
        return self._uniforms[k]

    def _choose(self, s: int, parents: list[int]) -> int:
        """Draw an input for set ``s`` from ``f_U`` among the inputs its nodes have left; mark it applied.

        Appends the nodes of ``s`` that take the input to ``parents`` and returns the input's index
        (−1 when the set had nothing left: it is closed).
        """
        ids = self._members[s]
        bound, tried = self._bound, self._tried
        best = self.best_cost
        if len(ids) == 1:
            if bound[ids[0]] >= best:
                ids = []
        elif any(bound[node] >= best for node in ids):
            ids = [node for node in ids if bound[node] < best]
        biased = self._uniform() < self.params.p_u
        everything = self._all_inputs
        done = everything
        for node in ids:
            done &= tried[node]
        usable = everything & ~done
        if not ids or not usable:
            self._close(s)
            return -1
        greedy = self._greedy[s]
        if biased and usable >> greedy & 1:
            u = greedy
        else:
            choices = self._bits.get(usable)
            if choices is None:
                choices = self._bits[usable] = _set_bits(usable)
            u = choices[int(self._uniform() * len(choices))] if len(choices) > 1 else choices[0]
        bit = 1 << u
        remaining = []
        for node in ids:
            mask = tried[node]
            if not mask & bit:
                parents.append(node)
                mask |= bit
                tried[node] = mask
            if mask != everything:
                remaining.append(node)
        if not remaining:
            self._close(s)
            return u
        self._members[s] = remaining
        depth = self._depth
        self._set_depth_of(s, depth[remaining[0]] if len(remaining) == 1 else max(depth[node] for node in remaining))
        return u

    def _extend(self, parent_list: list[int], input_list: list[int]) -> None:
        """Apply the chosen inputs to their nodes in one vectorised batch (segments, Riccati map, sets).

        For each (parent, δ): ``x = x_parent + δ``, kept iff the swept disk is free; ``Σ = ξ(x, Σ_parent)``
        (block ``s² Σ (Σ + s² I)⁻¹`` when the object is visible at its mean); ``J = J_parent + det Σ_i``.
        """
        parents = np.array(parent_list, dtype=np.int64)
        u = np.array(input_list, dtype=np.int64)
        self.outcome.expansions += int(parents.size)
        start = self.pos[parents]
        end = start + self.inputs[u]
        moving = u != self.stay if self.stay is not None else np.ones(u.size, dtype=bool)
        if np.any(moving):
            free = np.ones(u.size, dtype=bool)
            free[moving] = self._segments_free(start[moving], end[moving])
            if not np.all(free):
                parents, end = parents[free], end[free]
                if parents.size == 0:
                    return
        room = self.max_nodes - self.n
        if parents.size > room:
            parents, end = parents[:room], end[:room]
        if self.joint:
            covs = riccati_map(end, self.cov[parents], self.means, self.camera, self.world.sight)
            seen = None
        else:
            # riccati_map_blocks on the target block, with the visibility kept for the biased inputs
            dist = np.linalg.norm(self.mean_i[None, :, :] - end[:, None, :], axis=2)
            visible = self.camera.visibility(end, self.mean_i, self.world.sight)
            covs = update_blocks(self.cov[parents][:, None], self.camera.noise_variance(dist), visible)[:, 0]
            seen = visible[:, 0]
        dets = self._det_of(covs)
        self._append(end, parents, self.depth[parents] + 1, self.cost[parents] + dets, dets, covs, seen)

    def _segments_free(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """:meth:`FreeSpace.segments_free` of the tree space on finite, non-degenerate segments (no re-validation)."""
        if np.any(np.all(starts == ends, axis=1)):
            return self.world.tree_space.segments_free(starts, ends)
        lines = shapely.linestrings(np.stack([starts, ends], axis=1))
        return np.asarray(shapely.covers(self.world.tree_space.region, lines), dtype=bool)

    # ------------------------------------------------------------------ seeds
    def graft(self, waypoints: np.ndarray, *, stays: int = 0) -> int:
        """Add the path ``waypoints`` ``(n, 2)`` (``waypoints[0]`` = the root's position) as a chain of nodes.

        Each move must be at most the longest input ``δ`` and its swept disk free; the chain stops at the
        first waypoint that breaks either rule, at the first node with ``det Σ_i ≤ ε``, at the depth cap or
        at ``max_nodes``.  After the last waypoint up to ``stays`` zero moves (further readings from there)
        are added while the target is not localised.  The nodes are computed like every other node
        (``Σ = ξ(x, Σ_parent)``, ``J = J_parent + det Σ_i``) and join the sets ``V_k``, so the tree grows on
        from them with its own inputs.  Returns the index of the last node added (0 when none was).
        """
        w = np.asarray(waypoints, dtype=float).reshape(-1, 2)
        if w.shape[0] == 0 or not np.allclose(w[0], self.pos[0], rtol=0.0, atol=1e-12):
            return 0
        reach = float(np.max(np.linalg.norm(self.inputs, axis=1))) * (1.0 + 1e-9)
        ends = [*w[1:], *([w[-1]] * stays)]
        node = 0
        for x in ends:
            done = self._det[node] <= self.params.epsilon or self._depth[node] >= self.max_depth
            if done or self.n >= self.max_nodes:
                break
            here = self.pos[node]
            move = float(np.hypot(*(x - here)))
            if move > reach:
                break
            if move > 0.0 and not bool(self.world.tree_space.segments_free(here[None, :], x[None, :])[0]):
                break
            cov = self._riccati(x[None, :], self.cov[node][None])
            det = self._det_of(cov)
            self._append(x[None, :], np.array([node]), np.array([self._depth[node] + 1]),
                         np.array([self._cost[node]]) + det, det, cov)
            node = self.n - 1
        return node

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
