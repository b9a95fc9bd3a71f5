"""Random scenario generator: seeded, valid by independent geometric checks, prior errors ~ the prior."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from shapely.geometry import Point

from rip_opt.sweep import SweepError
from rip_opt.sweep.random_scenarios import random_scenario
from rip_opt.world import load_scenario


def _shapes(scenario):
    return [(o.name, o.geometry.wkt) for o in scenario.unknown_obstacles]


def test_same_seed_same_scenario_other_seed_other_scenario() -> None:
    a, b, c = random_scenario("front", 7), random_scenario("front", 7), random_scenario("front", 8)
    assert _shapes(a) == _shapes(b) and a.objects == b.objects
    assert _shapes(a) != _shapes(c)


@given(st.integers(0, 10_000), st.sampled_from(["front", "replan_occluded", "rearrangement"]))
def test_generated_obstacles_keep_clearance_from_everything_that_matters(seed: int, base: str) -> None:
    clearance = 0.6
    scenario = random_scenario(base, seed, clearance=clearance)
    reference = load_scenario(base)
    assert 2 <= len(scenario.unknown_obstacles) <= 4
    # everything but the unknown obstacles and prior means is the base scenario's
    assert scenario.workspace.obstacles == reference.workspace.obstacles
    assert [o.true_position for o in scenario.objects] == [o.true_position for o in reference.objects]
    x, y, _ = scenario.robot.start_pose
    robot = Point(x, y).buffer(scenario.robot.radius)
    fixed = [robot, *(o.geometry for o in scenario.objects), *(r.geometry for r in scenario.workspace.regions),
             *(o.geometry for o in scenario.workspace.obstacles)]
    unknown = [o.geometry for o in scenario.unknown_obstacles]
    for k, shape in enumerate(unknown):
        assert scenario.workspace.boundary_geometry.contains(shape)
        for other in fixed + unknown[:k]:
            assert shape.distance(other) >= clearance - 1e-3  # polygonised circles/ellipses: 1 mm slack


@pytest.mark.slow
def test_prior_errors_follow_the_prior_covariance() -> None:
    """Mahalanobis² of the prior error is χ²(2): mean 2, P(≤ 9) = 1 − e^{−4.5} ≈ 0.989."""
    prior = load_scenario("front").objects[0]
    cov_inv = np.linalg.inv(np.asarray(prior.prior_cov))
    d2 = []
    for seed in range(400):
        obj = random_scenario("front", seed, n_min=0, n_max=0).objects[0]
        e = np.asarray(obj.prior_mean) - np.asarray(obj.true_position)
        d2.append(float(e @ cov_inv @ e))
    assert abs(np.mean(d2) - 2.0) < 0.45  # sd of the mean of 400 χ²(2) draws is 0.1
    assert 0.96 <= np.mean(np.array(d2) <= 9.0) <= 1.0
    half = random_scenario("front", 3, n_min=0, n_max=0, prior_error_scale=0.5).objects[0]
    full = random_scenario("front", 3, n_min=0, n_max=0, prior_error_scale=1.0).objects[0]
    np.testing.assert_allclose(np.subtract(half.prior_mean, half.true_position),
                               0.5 * np.subtract(full.prior_mean, full.true_position), atol=1e-12)


@pytest.mark.parametrize("settings", [{"n_min": 3, "n_max": 1}, {"size_min": 0.0}, {"clearance": -1.0},
                                      {"bogus": 1}, {"n_min": 40, "n_max": 40, "size_min": 2.0, "size_max": 2.0,
                                                     "max_attempts": 20}])
def test_bad_settings_raise_our_error(settings) -> None:
    with pytest.raises(SweepError):
        random_scenario("front", 0, **settings)
