"""The joint Gaussian belief over all object centres and its Kalman update (docs/concepts/models.md#belief).

State: ``p = [p_1ᵀ, …, p_Nᵀ]ᵀ ∈ R^{2N}``, belief ``N(μ, Σ)`` with mean stored as ``(N, 2)`` and the
covariance as ``(2N, 2N)``.  A camera reading of object ``i`` from pose ``(x, ψ)`` is
``y = Rot(ψ)ᵀ (p_i − x) + v``, ``v ~ N(0, s² I₂)``; mapped to the world frame it is
``z = x + Rot(ψ) y = p_i + Rot(ψ) v`` with covariance ``Rot(ψ) s² I Rot(ψ)ᵀ = s² I`` (isotropic), so the
update uses ``H_i = [0 … I₂ … 0]`` in world coordinates:

    S = H Σ Hᵀ + R,   K = Σ Hᵀ S⁻¹,   μ⁺ = μ + K (z − H μ),
    Σ⁺ = (I − K H) Σ (I − K H)ᵀ + K R Kᵀ          (Joseph form: symmetric and PSD by construction).

The noise level ``s = σ0 + κ ‖μ_i − x‖`` is evaluated at a *reference* mean (Assumption 1: R known):
by default the belief's mean before the batch, or the plan's offline mean when the caller passes it,
which makes the online covariance exactly the offline Riccati map's (the separation principle).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from rip_opt.belief.camera import Camera, Measurement
from rip_opt.errors import BeliefError

#: Relative tolerance on the asymmetry of a covariance matrix.
SYMMETRY_TOL = 1e-9


def check_covariance(cov: np.ndarray, what: str) -> np.ndarray:
    """Validate a symmetric positive-definite matrix; return its symmetrised copy."""
    cov = np.asarray(cov, dtype=float)
    if cov.ndim != 2 or cov.shape[0] != cov.shape[1]:
        raise BeliefError(f"{what}: expected a square matrix, got shape {cov.shape}")
    if not np.all(np.isfinite(cov)):
        raise BeliefError(f"{what}: entries must be finite (no NaN or inf)")
    scale = max(1.0, float(np.max(np.abs(cov))))
    if np.max(np.abs(cov - cov.T)) > SYMMETRY_TOL * scale:
        raise BeliefError(f"{what}: covariance must be symmetric")
    sym = 0.5 * (cov + cov.T)
    try:
        np.linalg.cholesky(sym)
    except np.linalg.LinAlgError:
        raise BeliefError(f"{what}: covariance must be positive definite") from None
    return sym


class PriorObject(Protocol):
    """What a prior needs of a movable object (:class:`~rip_opt.world.shapes.MovableObject` has it)."""

    @property
    def name(self) -> str: ...
    @property
    def prior_mean(self) -> tuple[float, float]: ...
    @property
    def prior_cov(self) -> tuple[tuple[float, float], tuple[float, float]]: ...


class PriorScenario(Protocol):
    """What a prior needs of a scenario (:class:`~rip_opt.world.scenario.Scenario` has it)."""

    @property
    def objects(self) -> Sequence[PriorObject]: ...
    def prior_covariance(self) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class Belief:
    """Joint Gaussian belief over the centres of the movable objects ``names``.

    Parameters
    ----------
    names : tuple of str
        The objects, in the order of the rows of ``mean``.
    mean : numpy.ndarray
        ``(N, 2)`` means of the object centres.
    covariance : numpy.ndarray
        ``(2N, 2N)`` joint covariance (symmetric positive definite), object ``j`` in rows ``2j, 2j+1``.

    Raises
    ------
    BeliefError
        For duplicate names, wrong shapes, non-finite values or a covariance that is not SPD.
    """

    names: tuple[str, ...]
    mean: np.ndarray
    covariance: np.ndarray
    _index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        names = tuple(self.names)
        if len(set(names)) != len(names):
            raise BeliefError(f"object names must be unique, got {names}")
        n = len(names)
        if n == 0:
            raise BeliefError("a belief needs at least one object")
        mean = np.array(self.mean, dtype=float)
        if mean.shape != (n, 2):
            raise BeliefError(f"mean must have shape ({n}, 2) for {n} objects, got {mean.shape}")
        if not np.all(np.isfinite(mean)):
            raise BeliefError("mean must be finite (no NaN or inf)")
        cov = check_covariance(np.array(self.covariance, dtype=float), "belief covariance")
        if cov.shape != (2 * n, 2 * n):
            raise BeliefError(f"covariance must have shape ({2 * n}, {2 * n}), got {cov.shape}")
        mean.setflags(write=False)
        cov.setflags(write=False)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "covariance", cov)
        object.__setattr__(self, "_index", {name: k for k, name in enumerate(names)})

    @classmethod
    def from_priors(cls, names: Sequence[str], means: object, covariances: Sequence[object]) -> Belief:
        """Block-diagonal belief from per-object priors (means ``(N, 2)``, covariances ``N × (2, 2)``)."""
        n = len(names)
        blocks = [check_covariance(np.asarray(c, dtype=float), f"prior covariance of {names[k]!r}")
                  for k, c in enumerate(covariances)]
        if len(blocks) != n or any(b.shape != (2, 2) for b in blocks):
            raise BeliefError("expected one 2x2 prior covariance per object")
        cov = np.zeros((2 * n, 2 * n))
        for k, block in enumerate(blocks):
            cov[2 * k:2 * k + 2, 2 * k:2 * k + 2] = block
        return cls(tuple(names), np.asarray(means, dtype=float).reshape(n, 2), cov)

    @classmethod
    def from_objects(cls, objects: Sequence[PriorObject]) -> Belief:
        """The prior belief of a scenario's movable objects (each has name, prior_mean, prior_cov)."""
        return cls.from_priors(
            [o.name for o in objects],
            [o.prior_mean for o in objects],
            [o.prior_cov for o in objects],
        )

    @classmethod
    def from_scenario(cls, scenario: PriorScenario) -> Belief:
        """The prior belief of a scenario: its objects' prior means with the joint prior covariance
        (``Scenario.prior_covariance``: the ``prior_cov`` blocks and the ``[[prior_correlations]]``)."""
        objects = scenario.objects
        return cls(tuple(o.name for o in objects), np.array([o.prior_mean for o in objects], dtype=float),
                   scenario.prior_covariance())

    @property
    def n_objects(self) -> int:
        return len(self.names)

    def index(self, name_or_index: str | int) -> int:
        """Index of an object given by name or index."""
        if isinstance(name_or_index, (int, np.integer)):
            if not 0 <= int(name_or_index) < self.n_objects:
                raise BeliefError(f"object index {name_or_index} out of range 0..{self.n_objects - 1}")
            return int(name_or_index)
        try:
            return self._index[name_or_index]
        except KeyError:
            raise BeliefError(f"unknown object {name_or_index!r}; the objects are "
                              f"{', '.join(self.names) or '(none)'}") from None

    def marginal_mean(self, obj: str | int) -> np.ndarray:
        return np.array(self.mean[self.index(obj)])

    def marginal_cov(self, obj: str | int) -> np.ndarray:
        r"""The $2\times 2$ marginal covariance $\Sigma_i$."""
        k = self.index(obj)
        return np.array(self.covariance[2 * k:2 * k + 2, 2 * k:2 * k + 2])

    def marginal_det(self, obj: str | int) -> float:
        r"""The uncertainty measure $\det\Sigma_i$ (docs/concepts/models.md#belief)."""
        return float(np.linalg.det(self.marginal_cov(obj)))

    @property
    def is_block_diagonal(self) -> bool:
        mask = np.kron(np.eye(self.n_objects), np.ones((2, 2))) == 0
        return bool(np.all(self.covariance[mask] == 0.0))

    def blocks(self) -> np.ndarray:
        """The 2×2 diagonal blocks as an ``(N, 2, 2)`` array."""
        return np.stack([self.marginal_cov(k) for k in range(self.n_objects)]) if self.n_objects else np.zeros(
            (0, 2, 2))

    def update(
        self,
        measurements: Sequence[Measurement],
        camera: Camera,
        reference_means: object | None = None,
    ) -> Belief:
        r"""Posterior after fusing ``measurements`` one by one (Joseph form).

        Per reading of object $i$ (world frame $z = x + \mathrm{Rot}(\psi)\, y$,
        $H = [0 \;\cdots\; I_2 \;\cdots\; 0]$, $R = s^2 I$):

        $$\begin{aligned} S &= H\Sigma H^\top + R, & K &= \Sigma H^\top S^{-1}, \\
        \mu^+ &= \mu + K(z - H\mu), & \Sigma^+ &= (I - KH)\,\Sigma\,(I - KH)^\top + K R K^\top. \end{aligned}$$

        ``reference_means`` (``(N, 2)``) is where $R_i$ is evaluated; default: this belief's mean.
        """
        if not measurements:
            return self
        ref = self.mean if reference_means is None else np.asarray(reference_means, dtype=float)
        if ref.shape != self.mean.shape or not np.all(np.isfinite(ref)):
            raise BeliefError(f"reference_means must be a finite array of shape {self.mean.shape}")
        mu = self.mean.reshape(-1).copy()
        sigma = self.covariance.copy()
        n2 = mu.size
        for m in measurements:
            i = m.object_index
            if not 0 <= i < self.n_objects:
                raise BeliefError(f"measurement of object index {i}, but the belief has {self.n_objects} objects")
            value = np.asarray(m.value, dtype=float)
            pose = np.asarray(m.pose, dtype=float)
            if not (np.all(np.isfinite(value)) and np.all(np.isfinite(pose))):
                raise BeliefError("measurement value and pose must be finite")
            z = m.world_position()
            s2 = float(camera.noise_variance(float(np.linalg.norm(ref[i] - pose[:2]))))
            sl = slice(2 * i, 2 * i + 2)
            innovation_cov = sigma[sl, sl] + s2 * np.eye(2)
            gain = np.linalg.solve(innovation_cov, sigma[sl, :]).T  # K = Σ Hᵀ S⁻¹, shape (2N, 2)
            mu = mu + gain @ (z - mu[sl])
            ikh = np.eye(n2)
            ikh[:, sl] -= gain
            sigma = ikh @ sigma @ ikh.T + s2 * gain @ gain.T
            sigma = 0.5 * (sigma + sigma.T)
        return Belief(self.names, mu.reshape(-1, 2), sigma)

    def with_known_position(self, obj: str | int, position: object, floor: float = 1e-6) -> Belief:
        """The belief after object ``obj`` is placed at a known ``position`` (released by the robot).

        Its mean becomes ``position``, its correlations with the others vanish and its covariance
        collapses to ``floor · I₂`` (docs/concepts/models.md#belief).
        """
        if not floor > 0:
            raise BeliefError("floor must be positive")
        k = self.index(obj)
        pos = np.asarray(position, dtype=float)
        if pos.shape != (2,) or not np.all(np.isfinite(pos)):
            raise BeliefError("position must be a finite 2-vector")
        mean = np.array(self.mean)
        mean[k] = pos
        cov = np.array(self.covariance)
        sl = slice(2 * k, 2 * k + 2)
        cov[sl, :] = 0.0
        cov[:, sl] = 0.0
        cov[sl, sl] = floor * np.eye(2)
        return Belief(self.names, mean, cov)

    def with_mean(self, obj: str | int, position: object) -> Belief:
        """The same covariance with object ``obj``'s mean moved to ``position`` (e.g. carried by the robot)."""
        k = self.index(obj)
        mean = np.array(self.mean)
        mean[k] = np.asarray(position, dtype=float)
        return Belief(self.names, mean, self.covariance)
