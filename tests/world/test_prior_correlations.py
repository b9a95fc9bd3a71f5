"""Correlated priors in scenario files: the joint prior the robot starts from, the errors for bad entries,
and a mission that runs on it (a reading of one object informs the other)."""

from __future__ import annotations

import numpy as np
import pytest

from rip_opt.belief import Belief
from rip_opt.errors import ScenarioError
from rip_opt.world.scenario import loads_scenario

BASE = """
name = "pair"
[workspace]
boundary = [[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]]
[[regions]]
name = "bin"
vertices = [[0.4, 2.8], [1.4, 2.8], [1.4, 3.8], [0.4, 3.8]]
[[objects]]
name = "m1"
radius = 0.15
position = [4.6, 1.1]
prior_mean = [4.4, 1.0]
prior_cov = [[0.2, 0.0], [0.0, 0.2]]
[[objects]]
name = "m2"
radius = 0.15
position = [4.8, 2.9]
prior_mean = [4.6, 2.8]
prior_cov = [[0.2, 0.0], [0.0, 0.2]]
[robot]
start = [1.0, 1.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 2.5
[task]
ltl = "F(grasp(m1) & F release(m1, bin))"
"""

CORRELATION = """
[[prior_correlations]]
objects = {objects}
cov = {cov}
"""


def _scenario(*entries: tuple[str, str]):
    text = BASE + "".join(CORRELATION.format(objects=o, cov=c) for o, c in entries)
    return loads_scenario(text)


def test_the_joint_prior_has_the_cross_covariance_and_its_transpose() -> None:
    scenario = _scenario(('["m1", "m2"]', "[[0.12, 0.03], [-0.02, 0.1]]"))
    belief = Belief.from_scenario(scenario)
    block = np.array([[0.12, 0.03], [-0.02, 0.1]])
    np.testing.assert_array_equal(belief.covariance[0:2, 2:4], block)
    np.testing.assert_array_equal(belief.covariance[2:4, 0:2], block.T)
    np.testing.assert_array_equal(belief.covariance[0:2, 0:2], 0.2 * np.eye(2))
    assert not belief.is_block_diagonal
    # without correlations the prior is the independent one, exactly as before
    plain = Belief.from_scenario(_scenario())
    assert plain.is_block_diagonal
    np.testing.assert_array_equal(plain.covariance, Belief.from_objects(_scenario().objects).covariance)


def test_a_reading_of_one_object_informs_the_other() -> None:
    """With ρ = 0.6 the Kalman update of m2's reading shrinks m1's marginal, by the Schur complement."""
    belief = Belief.from_scenario(_scenario(('["m1", "m2"]', "[[0.12, 0.0], [0.0, 0.12]]")))
    before = belief.marginal_cov("m1")
    cov = belief.covariance
    r = 0.01 * np.eye(2)
    h = np.zeros((2, 4))
    h[:, 2:] = np.eye(2)
    expected = cov - cov @ h.T @ np.linalg.inv(h @ cov @ h.T + r) @ h @ cov
    after = expected[0:2, 0:2]
    assert np.linalg.det(after) < 0.5 * np.linalg.det(before)
    np.testing.assert_allclose(after, before - 0.12**2 / (0.2 + 0.01) * np.eye(2), rtol=1e-12)


@pytest.mark.parametrize(("objects", "cov", "message"), [
    ('["m1", "m9"]', "[[0.1, 0.0], [0.0, 0.1]]", "unknown object 'm9'"),
    ('["m1", "m1"]', "[[0.1, 0.0], [0.0, 0.1]]", "two different objects"),
    ('["m1"]', "[[0.1, 0.0], [0.0, 0.1]]", "two object names"),
    ('["m1", "m2"]', "[[0.1, 0.0]]", "2x2 matrix"),
    ('["m1", "m2"]', "[[0.3, 0.0], [0.0, 0.3]]", "not positive definite"),
    ('["m1", "m2"]', "[[nan, 0.0], [0.0, 0.1]]", "prior_correlations[0].cov"),
])
def test_bad_correlations_are_refused_naming_the_entry(objects: str, cov: str, message: str) -> None:
    with pytest.raises(ScenarioError, match=message.replace("[", r"\[").replace("]", r"\]")):
        _scenario((objects, cov))


def test_a_pair_may_be_correlated_only_once() -> None:
    with pytest.raises(ScenarioError, match="correlated twice"):
        _scenario(('["m1", "m2"]', "[[0.1, 0.0], [0.0, 0.1]]"), ('["m2", "m1"]', "[[0.1, 0.0], [0.0, 0.1]]"))


def test_a_mission_starts_from_the_joint_prior_and_succeeds(tmp_path) -> None:
    from rip_opt.sim import run_mission
    from rip_opt.sim.audit import task_accepts

    path = tmp_path / "pair.toml"
    path.write_text(BASE + CORRELATION.format(objects='["m1", "m2"]', cov="[[0.12, 0.0], [0.0, 0.12]]"),
                    encoding="utf-8")
    result = run_mission(path, seed=0)
    assert result.success, result.reason
    from rip_opt.sim.runner import MissionRunner

    runner = MissionRunner(loads_scenario(path.read_text(encoding="utf-8")), seed=0)
    np.testing.assert_array_equal(runner.agent.belief.covariance[0:2, 2:4], 0.12 * np.eye(2))
    assert task_accepts(result.task, result.letters)
    assert all(value >= 0.0 for value in result.min_clearance.values())


def test_a_correlated_reading_that_does_not_come_is_learnt_not_replanned_forever(tmp_path) -> None:
    """m2 first (an ordering task): its plan counts on reading the correlated m1 at the edge of the range, but
    the true m1 lies beyond it.  The missing reading must shorten the range the planner assumes (a limit on m1),
    so the next plan does not expect it again; before, the same plan was made 20 times at one spot and the
    task was given up.  The run succeeds and the audit accepts it."""
    from rip_opt.sim import run_mission
    from rip_opt.sim.audit import task_accepts

    text = BASE.replace('ltl = "F(grasp(m1) & F release(m1, bin))"',
                        'ltl = "(!grasp(m1) U release(m2, bin)) & F(grasp(m1) & F release(m1, bin))"')
    path = tmp_path / "ordered.toml"
    path.write_text(text + CORRELATION.format(objects='["m1", "m2"]', cov="[[0.15, 0.0], [0.0, 0.15]]"),
                    encoding="utf-8")
    result = run_mission(path, seed=0)
    assert result.success, result.reason
    assert task_accepts(result.task, result.letters)
    assert all(value >= 0.0 for value in result.min_clearance.values())
