"""Exact scoring of waypoint sequences on the planner's model (docs/concepts/models.md#workspace,
docs/concepts/informative-planning.md#the-tree).

A path ``w(0..F)`` is scored by measuring at every waypoint (the paper's eq. Prob1):

    Σ(0) = prior,   Σ(k+1) = ξ(w(k), Σ(k))   (k = 0..F),
    J = Σ_{k=0}^{F} det Σ_i(k+1),              feasible iff det Σ_i(F+1) ≤ ε,

with the foundation's Riccati map ξ (visibility = range and line of sight judged at the mean ``μ``
against the given obstacles, no smoothing).  The tree planner's node costs are exactly these sums:
the root holds ``Σ(1) = ξ(x0, Σ(0))`` with ``J(root) = det Σ_i(1)`` and each child adds its own
``det Σ_i``.  (The paper also writes ``J(root) = det Σ(0)``; that reading adds the same constant to
every path and drops the measurement at ``x0``, so we use eq. obj1, which the refinement shares.)

The refinement re-scores its paths with :func:`evaluate_path`; :func:`evaluate_paths` does the same
for a batch of equally long paths at once (target block only).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rip_opt.belief import Belief, Camera, block_dets, marginal_dets, riccati_map, riccati_map_blocks
from rip_opt.errors import PlanningError
from rip_opt.world.geometry import SightChecker
from rip_opt.world.workspace import FreeSpace


class PathScore(NamedTuple):
    """Offline statistics of one path: joint covariances ``(F+2, 2N, 2N)``, target dets ``(F+2,)``, cost."""

    covariances: np.ndarray
    dets: np.ndarray
    cost: float


def path_cost(dets: object) -> np.ndarray | float:
    r"""$J = \sum_{k=0}^{F} \det \Sigma_i(k+1)$ from ``dets`` $= [\det\Sigma_i(0), \dots, \det\Sigma_i(F+1)]$
    (last axis).

    Parameters
    ----------
    dets : array_like
        ``(..., F+2)`` determinants, the prior's first.

    Returns
    -------
    float or numpy.ndarray
        The cost (one per leading index).

    Raises
    ------
    PlanningError
        When the last axis holds fewer than two values.
    """
    d = np.asarray(dets, dtype=float)
    if d.ndim == 0 or d.shape[-1] < 2:
        raise PlanningError("dets must hold det Σ_i(k) for k = 0..F+1 (at least the prior and one measurement)")
    out = d[..., 1:].sum(axis=-1)
    return float(out) if out.ndim == 0 else out


def log_det_cost(dets: object) -> np.ndarray | float:
    r"""$\sum_{k=0}^{F} \log\det\Sigma_i(k+1)$ (the refinement's objective) from the same ``dets`` array."""
    d = np.asarray(dets, dtype=float)
    if d.ndim == 0 or d.shape[-1] < 2:
        raise PlanningError("dets must hold det Σ_i(k) for k = 0..F+1 (at least the prior and one measurement)")
    out = np.log(d[..., 1:]).sum(axis=-1)
    return float(out) if out.ndim == 0 else out


def _as_path(waypoints: object) -> np.ndarray:
    w = np.asarray(waypoints, dtype=float)
    if w.ndim != 2 or w.shape[1] != 2 or w.shape[0] < 1:
        raise PlanningError(f"waypoints must have shape (F+1, 2) with F >= 0, got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise PlanningError("waypoints must be finite")
    return w


def evaluate_path(
    waypoints: object,
    belief: Belief,
    object_id: str | int,
    camera: Camera,
    sight: SightChecker | None = None,
) -> PathScore:
    r"""Exact offline covariances, $\det\Sigma_i(k)$ ($k = 0, \dots, F+1$) and cost of one path (module docstring).

    Uses the block-diagonal Riccati map when the belief is block diagonal (then every block updates
    on its own) and the joint map otherwise.

    Parameters
    ----------
    waypoints : array_like
        ``(F+1, 2)`` path, the start first.
    belief : Belief
        The belief the path starts from.
    object_id : str or int
        The target object (name or index).
    camera : Camera
        The camera model.
    sight : SightChecker, optional
        Line-of-sight test against the planning map (none: everything in range is seen).

    Returns
    -------
    PathScore
        Joint covariances ``(F+2, 2N, 2N)``, the target's ``det Σ_i(k)`` ``(F+2,)`` and the cost.
    """
    w = _as_path(waypoints)
    i = belief.index(object_id)
    n_obj = belief.n_objects
    covs = np.zeros((w.shape[0] + 1, 2 * n_obj, 2 * n_obj))
    covs[0] = belief.covariance
    if belief.is_block_diagonal:
        blocks = belief.blocks()
        for k in range(w.shape[0]):
            blocks = riccati_map_blocks(w[k:k + 1], blocks, belief.mean, camera, sight)[0]
            for j in range(n_obj):
                covs[k + 1, 2 * j:2 * j + 2, 2 * j:2 * j + 2] = blocks[j]
    else:
        cov = belief.covariance
        for k in range(w.shape[0]):
            cov = riccati_map(w[k:k + 1], cov, belief.mean, camera, sight)[0]
            covs[k + 1] = cov
    dets = marginal_dets(covs, i)
    return PathScore(covs, dets, float(path_cost(dets)))


def evaluate_paths(
    paths: object,
    belief: Belief,
    object_id: str | int,
    camera: Camera,
    sight: SightChecker | None = None,
) -> np.ndarray:
    """``det Σ_i(k)`` for a batch of paths ``(B, F+1, 2)``: an array ``(B, F+2)`` (cost: :func:`path_cost`).

    Block-diagonal beliefs carry only the target block (the other objects do not influence ``Σ_i``);
    otherwise the joint map runs on all ``B`` covariances at once.
    """
    p = np.asarray(paths, dtype=float)
    if p.ndim != 3 or p.shape[2] != 2 or p.shape[1] < 1:
        raise PlanningError(f"paths must have shape (B, F+1, 2), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise PlanningError("paths must be finite")
    i = belief.index(object_id)
    n_paths, n_points = p.shape[0], p.shape[1]
    dets = np.zeros((n_paths, n_points + 1))
    if belief.is_block_diagonal:
        mean_i = belief.mean[i:i + 1]
        blocks = np.broadcast_to(belief.marginal_cov(i), (n_paths, 1, 2, 2))
        dets[:, 0] = belief.marginal_det(i)
        for k in range(n_points):
            blocks = riccati_map_blocks(p[:, k], blocks, mean_i, camera, sight)
            dets[:, k + 1] = block_dets(blocks[:, 0])
    else:
        cov = np.broadcast_to(belief.covariance, (n_paths, *belief.covariance.shape))
        dets[:, 0] = belief.marginal_det(i)
        for k in range(n_points):
            cov = riccati_map(p[:, k], cov, belief.mean, camera, sight)
            dets[:, k + 1] = marginal_dets(cov, i)
    return dets


def path_is_free(waypoints: object, free_space: FreeSpace) -> bool:
    """Every waypoint and every segment ``w(k) → w(k+1)`` lies in ``free_space``."""
    w = _as_path(waypoints)
    if not bool(np.all(free_space.contains(w))):
        return False
    if w.shape[0] < 2:
        return True
    return bool(np.all(free_space.segments_free(w[:-1], w[1:])))
