"""The offline Riccati map ξ(w, Σ) of the informative planner (docs/concepts/models.md#belief,
docs/concepts/informative-planning.md#the-tree), vectorised.

Visibility of object ``i`` from waypoint ``w`` is judged at the mean ``μ_i`` against a given obstacle
set (known + sensed).  With ``V = diag(vis_i I₂)`` and ``S = diag(s_i² I₂)``, ``s_i = σ0 + κ‖μ_i − w‖``,
the covariance after measuring from ``w`` is the Kalman update with ``H = V``:

    ξ(w, Σ) = Σ − Σ V (V Σ V + S)⁻¹ V Σ,

computed as one rank-2 update per visible object (readings of different objects are independent).
Invisible objects contribute nothing (their rows of ``V`` vanish).  For a block-diagonal covariance each
2×2 block updates on its own: ``ξ_i = s² Σ_i (Σ_i + s² I)⁻¹`` with a closed-form 2×2 inverse, which is
what the tree planner calls in its inner loop (:func:`riccati_map_blocks`).  The mean does not change.
"""

from __future__ import annotations

import numpy as np

from rip_opt.belief.camera import Camera
from rip_opt.belief.gaussian import check_covariance
from rip_opt.errors import BeliefError
from rip_opt.world.geometry import SightChecker, as_points


def _noise_and_visibility(
    waypoints: np.ndarray, means: np.ndarray, camera: Camera, sight: SightChecker | None
) -> tuple[np.ndarray, np.ndarray]:
    dist = np.linalg.norm(means[None, :, :] - waypoints[:, None, :], axis=2)
    vis = camera.visibility(waypoints, means, sight)
    return camera.noise_variance(dist), vis


def riccati_map(
    waypoints: object,
    covariances: np.ndarray,
    means: object,
    camera: Camera,
    sight: SightChecker | None = None,
) -> np.ndarray:
    r"""$\xi(w_k, \Sigma_k)$ for every waypoint: ``(n, 2N, 2N)`` from ``(2N, 2N)`` or ``(n, 2N, 2N)`` covariances.

    A single ``(2N, 2N)`` covariance is checked to be symmetric positive definite; a batch to be finite.

    Parameters
    ----------
    waypoints : array_like
        ``(n, 2)`` measurement positions $w_k$.
    covariances : numpy.ndarray
        ``(2N, 2N)`` (one prior for every waypoint) or ``(n, 2N, 2N)`` covariances $\Sigma_k$.
    means : array_like
        ``(N, 2)`` object means at which range, sight and ``R`` are evaluated.
    camera : Camera
        The camera model.
    sight : SightChecker, optional
        Line-of-sight test (none: everything in range is seen).

    Returns
    -------
    numpy.ndarray
        ``(n, 2N, 2N)`` covariances after the measurement from each waypoint.

    Raises
    ------
    BeliefError
        For wrong shapes, non-finite values or a single covariance that is not SPD.
    """
    w = as_points(waypoints, "waypoints")
    mu = as_points(means, "means")
    cov = np.asarray(covariances, dtype=float)
    n, n_obj = w.shape[0], mu.shape[0]
    if cov.ndim == 2:
        cov = np.broadcast_to(check_covariance(cov, "covariance"), (n, *cov.shape))
    if cov.shape != (n, 2 * n_obj, 2 * n_obj):
        raise BeliefError(f"covariances must have shape ({2 * n_obj}, {2 * n_obj}) or (n, ...), got {cov.shape}")
    if not np.all(np.isfinite(cov)):
        raise BeliefError("covariances must be finite")
    s2, vis = _noise_and_visibility(w, mu, camera, sight)
    out = np.array(cov)
    # Sequential rank-2 updates, one object at a time (equal to the batch formula because the readings
    # of different objects are independent):  Σ ← Σ − Σ[:, i] (Σ_ii + s_i² I)⁻¹ Σ[i, :].
    for i in range(n_obj):
        rows = np.flatnonzero(vis[:, i])  # only the waypoints that see object i change
        if rows.size == 0:
            continue
        sl = slice(2 * i, 2 * i + 2)
        sub = out[rows]
        block = sub[:, sl, sl]
        s2_i = s2[rows, i]
        a, b, c = block[:, 0, 0] + s2_i, 0.5 * (block[:, 0, 1] + block[:, 1, 0]), block[:, 1, 1] + s2_i
        det = a * c - b * b
        inv = np.empty((rows.size, 2, 2))
        inv[:, 0, 0], inv[:, 0, 1], inv[:, 1, 0], inv[:, 1, 1] = c / det, -b / det, -b / det, a / det
        cols = sub[:, :, sl]  # Σ[:, i], shape (m, 2N, 2)
        new = sub - cols @ inv @ np.swapaxes(cols, 1, 2)
        out[rows] = 0.5 * (new + np.swapaxes(new, 1, 2))
    return out


def riccati_map_blocks(
    waypoints: object,
    blocks: np.ndarray,
    means: object,
    camera: Camera,
    sight: SightChecker | None = None,
) -> np.ndarray:
    """Block-diagonal ``ξ``: ``(n, N, 2, 2)`` from ``(N, 2, 2)`` or ``(n, N, 2, 2)`` blocks.

    Per block: ``Σ⁺ = s² Σ (Σ + s² I)⁻¹`` when visible, ``Σ`` otherwise (closed-form 2×2).
    """
    w = as_points(waypoints, "waypoints")
    mu = as_points(means, "means")
    b = np.asarray(blocks, dtype=float)
    n, n_obj = w.shape[0], mu.shape[0]
    if b.ndim == 3:
        b = np.broadcast_to(b, (n, *b.shape))
    if b.shape != (n, n_obj, 2, 2):
        raise BeliefError(f"blocks must have shape ({n_obj}, 2, 2) or ({n}, {n_obj}, 2, 2), got {b.shape}")
    s2, vis = _noise_and_visibility(w, mu, camera, sight)
    return update_blocks(b, s2, vis)


def update_blocks(blocks: np.ndarray, s2: np.ndarray, visible: np.ndarray) -> np.ndarray:
    """Closed-form 2×2 Kalman update ``s² Σ (Σ + s² I)⁻¹`` where ``visible``; shapes ``(..., 2, 2)``, ``(...)``."""
    a = blocks[..., 0, 0]
    b = 0.5 * (blocks[..., 0, 1] + blocks[..., 1, 0])
    c = blocks[..., 1, 1]
    ap, cp = a + s2, c + s2
    det = ap * cp - b * b
    # (Σ + s²I)⁻¹ = [[cp, −b], [−b, ap]] / det ;  Σ (Σ + s²I)⁻¹ then times s².
    f = s2 / det
    n00 = f * (a * cp - b * b)
    n01 = f * (b * ap - a * b)
    n11 = f * (c * ap - b * b)
    out = np.empty_like(blocks)
    out[..., 0, 0] = np.where(visible, n00, a)
    out[..., 0, 1] = np.where(visible, n01, b)
    out[..., 1, 0] = out[..., 0, 1]
    out[..., 1, 1] = np.where(visible, n11, c)
    return out


def block_dets(blocks: np.ndarray) -> np.ndarray:
    """``det`` of 2×2 blocks, closed form, shape ``(...)`` from ``(..., 2, 2)``."""
    return blocks[..., 0, 0] * blocks[..., 1, 1] - blocks[..., 0, 1] * blocks[..., 1, 0]


def marginal_dets(covariances: np.ndarray, obj: int) -> np.ndarray:
    """``det Σ_i`` of the marginal of object ``obj`` for a batch ``(n, 2N, 2N)`` of joint covariances."""
    sl = slice(2 * obj, 2 * obj + 2)
    return block_dets(np.asarray(covariances)[..., sl, sl])
