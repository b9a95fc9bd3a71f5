"""Kalman filter, Riccati map and camera against independent references (batch least squares, chi-square)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import stats

from rip_opt.belief import (
    Belief,
    Camera,
    Measurement,
    marginal_dets,
    riccati_map,
    riccati_map_blocks,
    rotation,
)
from rip_opt.errors import BeliefError
from rip_opt.world import PolygonObstacle, SightChecker


def random_spd(rng: np.random.Generator, n: int, scale: float = 0.3) -> np.ndarray:
    a = rng.normal(size=(n, n))
    return scale * (a @ a.T / n + 0.2 * np.eye(n))


def random_belief(rng: np.random.Generator, n_obj: int, joint: bool) -> Belief:
    names = [f"m{k}" for k in range(n_obj)]
    mean = rng.uniform(0, 6, (n_obj, 2))
    if joint:
        return Belief(tuple(names), mean, random_spd(rng, 2 * n_obj))
    return Belief.from_priors(names, mean, [random_spd(rng, 2) for _ in range(n_obj)])


def batch_posterior(prior: Belief, measurements: list[Measurement], camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least squares in information form: Ω = Σ0⁻¹ + Σ Hᵀ R⁻¹ H, η = Σ0⁻¹ μ0 + Σ Hᵀ R⁻¹ z."""
    n2 = 2 * prior.n_objects
    info = np.linalg.inv(prior.covariance)
    eta = info @ prior.mean.reshape(-1)
    for m in measurements:
        h = np.zeros((2, n2))
        rot = rotation(m.pose[2])
        h[:, 2 * m.object_index:2 * m.object_index + 2] = rot.T
        d = np.linalg.norm(prior.mean[m.object_index] - np.asarray(m.pose[:2]))
        r_inv = np.eye(2) / camera.noise_variance(d)
        y_shifted = np.asarray(m.value) + rot.T @ np.asarray(m.pose[:2])  # y + Rotᵀ x = Rotᵀ p + v
        info += h.T @ r_inv @ h
        eta += h.T @ r_inv @ y_shifted
    cov = np.linalg.inv(info)
    return cov @ eta, cov


def random_measurements(rng: np.random.Generator, belief: Belief, count: int) -> list[Measurement]:
    out = []
    for _ in range(count):
        i = int(rng.integers(belief.n_objects))
        pose = (*rng.uniform(0, 6, 2), float(rng.uniform(-np.pi, np.pi)))
        out.append(Measurement(i, tuple(rng.normal(0, 2, 2)), pose, ((1.0, 0.0), (0.0, 1.0))))
    return out


@given(seed=st.integers(0, 100_000), n_obj=st.integers(1, 4), joint=st.booleans(), count=st.integers(1, 8))
def test_sequential_kalman_equals_batch_least_squares(seed: int, n_obj: int, joint: bool, count: int) -> None:
    rng = np.random.default_rng(seed)
    camera = Camera(sensing_range=10.0, sigma0=0.05, kappa=0.05)
    prior = random_belief(rng, n_obj, joint)
    measurements = random_measurements(rng, prior, count)
    posterior = prior.update(measurements, camera)
    mean, cov = batch_posterior(prior, measurements, camera)
    assert np.allclose(posterior.mean.reshape(-1), mean, atol=1e-9, rtol=0)
    assert np.allclose(posterior.covariance, cov, atol=1e-9, rtol=0)


def test_filter_is_consistent_chi_square() -> None:
    """NEES of 2000 seeded runs (4 objects, 3 readings each) lies in the 99 % chi-square interval."""
    rng = np.random.default_rng(12345)
    camera = Camera(sensing_range=8.0)
    n_obj, runs = 4, 2000
    prior = random_belief(np.random.default_rng(1), n_obj, joint=True)
    total = 0.0
    chol = np.linalg.cholesky(prior.covariance)
    for _ in range(runs):
        truth = (prior.mean.reshape(-1) + chol @ rng.standard_normal(2 * n_obj)).reshape(n_obj, 2)
        readings: list[Measurement] = []
        for _ in range(3):
            pose = np.array([*rng.uniform(0, 6, 2), rng.uniform(-np.pi, np.pi)])
            for i in range(n_obj):
                # Noise at the reference (prior) mean, as the filter assumes (Assumption 1).
                s = float(camera.noise_std(np.linalg.norm(prior.mean[i] - pose[:2])))
                y = rotation(pose[2]).T @ (truth[i] - pose[:2]) + s * rng.standard_normal(2)
                readings.append(Measurement(i, tuple(y), tuple(pose), ((s * s, 0), (0, s * s))))
        post = prior.update(readings, camera, reference_means=prior.mean)
        err = truth.reshape(-1) - post.mean.reshape(-1)
        total += float(err @ np.linalg.solve(post.covariance, err))
    dof = 2 * n_obj * runs
    low, high = stats.chi2.ppf([0.005, 0.995], dof)
    assert low <= total <= high


@given(seed=st.integers(0, 100_000), n_obj=st.integers(1, 3), joint=st.booleans())
def test_riccati_map_equals_online_filter_for_any_measurements(seed: int, n_obj: int, joint: bool) -> None:
    rng = np.random.default_rng(seed)
    camera = Camera(sensing_range=3.5)
    wall = PolygonObstacle("wall", [(2.5, 0.0), (3.0, 0.0), (3.0, 4.0), (2.5, 4.0)])
    sight = SightChecker([wall.geometry])
    prior = random_belief(rng, n_obj, joint)
    waypoints = rng.uniform(0, 6, (5, 2))
    # Offline: the Riccati map along the waypoints.
    offline = prior.covariance
    for w in waypoints:
        offline = riccati_map(w[None], offline, prior.mean, camera, sight)[0]
    # Online: whatever the readings are, fuse those of the objects visible at the mean.
    for trial in range(3):
        online = prior
        local = np.random.default_rng(seed + trial)
        for w in waypoints:
            pose = (float(w[0]), float(w[1]), float(local.uniform(-np.pi, np.pi)))
            visible = camera.visibility(w[None], prior.mean, sight)[0]
            readings = [Measurement(int(i), tuple(local.normal(0, 3, 2)), pose, ((1, 0), (0, 1)))
                        for i in np.flatnonzero(visible)]
            online = online.update(readings, camera, reference_means=prior.mean)
        assert np.allclose(online.covariance, offline, atol=1e-12, rtol=1e-9)


@given(seed=st.integers(0, 100_000), n_obj=st.integers(1, 5))
def test_block_riccati_equals_joint_riccati(seed: int, n_obj: int) -> None:
    rng = np.random.default_rng(seed)
    camera = Camera(sensing_range=3.0)
    prior = random_belief(rng, n_obj, joint=False)
    waypoints = rng.uniform(0, 6, (7, 2))
    joint = riccati_map(waypoints, prior.covariance, prior.mean, camera)
    blocks = riccati_map_blocks(waypoints, prior.blocks(), prior.mean, camera)
    for i in range(n_obj):
        assert np.allclose(joint[:, 2 * i:2 * i + 2, 2 * i:2 * i + 2], blocks[:, i], atol=1e-14, rtol=1e-10)
    assert np.allclose(marginal_dets(joint, 0), np.linalg.det(blocks[:, 0]))


def test_camera_visibility_range_and_occlusion() -> None:
    camera = Camera(sensing_range=2.0)
    wall = PolygonObstacle("wall", [(1.0, -1.0), (1.2, -1.0), (1.2, 1.0), (1.0, 1.0)])
    sight = SightChecker([wall.geometry])
    vis = camera.visibility([[0.0, 0.0]], [[1.5, 0.0], [0.0, 1.9], [0.0, 2.1]], sight)
    assert vis.tolist() == [[False, True, False]]


def test_camera_measurement_statistics() -> None:
    """Readings in the robot frame are unbiased with the stated isotropic covariance."""
    camera = Camera(sensing_range=5.0, sigma0=0.02, kappa=0.05)
    rng = np.random.default_rng(0)
    pose = (1.0, 2.0, 0.7)
    target = np.array([3.0, 3.0])
    ys = np.array([camera.measure(pose, [target], None, rng)[0].value for _ in range(4000)])
    expected = rotation(0.7).T @ (target - np.array(pose[:2]))
    s = 0.02 + 0.05 * np.linalg.norm(target - np.array(pose[:2]))
    assert np.allclose(ys.mean(axis=0), expected, atol=4 * s / np.sqrt(4000))
    assert np.allclose(np.cov(ys.T), s * s * np.eye(2), atol=0.1 * s * s)


def test_released_object_collapses() -> None:
    prior = random_belief(np.random.default_rng(3), 3, joint=True)
    known = prior.with_known_position("m1", [1.0, 2.0], floor=1e-6)
    assert np.allclose(known.mean[1], [1.0, 2.0])
    assert known.marginal_det("m1") == pytest.approx(1e-12)
    assert np.all(known.covariance[2:4, [0, 1, 4, 5]] == 0)


@pytest.mark.parametrize(
    ("cov", "message"),
    [
        ([[1.0, 0.5], [0.0, 1.0]], "symmetric"),
        ([[1.0, 0.0], [0.0, -1.0]], "positive definite"),
        ([[np.nan, 0.0], [0.0, 1.0]], "finite"),
    ],
)
def test_bad_covariances_rejected(cov: list, message: str) -> None:
    with pytest.raises(BeliefError, match=message):
        Belief(("m1",), [[0.0, 0.0]], cov)


def test_bad_inputs_rejected() -> None:
    belief = Belief.from_priors(["m1"], [[0.0, 0.0]], [np.eye(2)])
    with pytest.raises(BeliefError, match="shape"):
        Belief(("m1",), [[0.0, 0.0], [1.0, 1.0]], np.eye(2))
    with pytest.raises(BeliefError, match="unknown object"):
        belief.marginal_det("m9")
    with pytest.raises(BeliefError, match="finite"):
        belief.update([Measurement(0, (np.nan, 0.0), (0, 0, 0), ((1, 0), (0, 1)))], Camera(2.0))
    with pytest.raises(BeliefError, match="sigma0 must be positive"):
        Camera(2.0, sigma0=0.0)
    with pytest.raises(BeliefError, match="index 3"):
        belief.update([Measurement(3, (0.0, 0.0), (0, 0, 0), ((1, 0), (0, 1)))], Camera(2.0))
