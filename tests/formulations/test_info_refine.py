"""Tests of the informative-refinement NLP (formulations/info_refine.py,
docs/concepts/informative-planning.md#refinement).

References: central finite differences of the numpy model (gradient), a covariance-form Kalman
filter with a rotated measurement matrix (the Riccati map of the paper), an analytic optimum
(straight run toward the object at full step), and constraint checks on the raw half-planes.
"""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np
import pytest

from rip_opt.formulations import info_refine as ir

BOX = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


def big_square(half: float = 50.0) -> tuple[np.ndarray, np.ndarray]:
    return BOX.copy(), np.full(4, half)


def make_problem(**overrides: object) -> ir.InfoRefineProblem:
    f = 3
    base: dict[str, Any] = {
        "x0": np.zeros(2),
        "waypoints_init": np.array([[0.4, 0.1], [0.8, -0.1], [1.2, 0.1]]),
        "prior_cov": np.array([[1.0, 0.3], [0.3, 0.5]]),
        "mean": np.array([3.0, 0.5]),
        "cells": [big_square() for _ in range(f)],
        "vis": np.ones(f + 1),
        "sensing_range": 4.0,
        "sigma0": 0.01,
        "kappa": 0.05,
        "tau": 0.05,
        "step_max": 0.5,
        "epsilon": 1.0,
    }
    base.update(overrides)
    return ir.InfoRefineProblem(**base)


def corridor_instance(
    rng: np.random.Generator, horizon: int, r_obj: float = 0.5
) -> tuple[ir.InfoRefineProblem, list[tuple[np.ndarray, np.ndarray]]]:
    """A tree-like path toward the object, convex cells around each segment that exclude the object.

    Returns the problem and the raw (un-normalised) cells it was given."""
    bearing = rng.uniform(-math.pi, math.pi)
    mean = rng.uniform(1.5, 3.0) * np.array([math.cos(bearing), math.sin(bearing)])
    step = rng.uniform(0.3, 0.7)
    path = [np.zeros(2)]
    for _ in range(horizon):
        nxt = path[-1]
        for _ in range(100):
            heading = math.atan2(*(mean - path[-1])[::-1]) + rng.normal(0.0, 1.0)
            cand = path[-1] + 0.9 * step * np.array([math.cos(heading), math.sin(heading)])
            if np.linalg.norm(cand - mean) > r_obj + 0.1:
                nxt = cand
                break
        path.append(nxt)
    w = np.array(path)
    cells = []
    for k in range(horizon):
        margin = rng.uniform(0.2, 0.6)
        lo, hi = np.minimum(w[k], w[k + 1]) - margin, np.maximum(w[k], w[k + 1]) + margin
        rows = [*BOX]
        rhs = [hi[0], -lo[0], hi[1], -lo[1]]
        mid = 0.5 * (w[k] + w[k + 1])
        normal = (mid - mean) / np.linalg.norm(mid - mean)
        rows.append(-normal)  # stay out of the object's disk: normal·w >= normal·mean + r_obj
        rhs.append(-(normal @ mean + r_obj))
        # an extra oblique face through a point beyond both ends, scaled (non-unit normal on purpose)
        direction = rng.normal(size=2) * rng.uniform(0.5, 3.0)
        rows.append(direction)
        rhs.append(max(direction @ w[k], direction @ w[k + 1]) + rng.uniform(0.05, 0.3))
        cells.append((np.array(rows), np.array(rhs)))
    vis = (rng.uniform(size=horizon + 1) < 0.85).astype(float)
    problem = ir.InfoRefineProblem(
        x0=w[0],
        waypoints_init=w[1:],
        prior_cov=np.array([[1.0, 0.2], [0.2, 0.6]]) * rng.uniform(0.5, 2.0),
        mean=mean,
        cells=cells,
        vis=vis,
        sensing_range=rng.uniform(1.5, 3.5),
        sigma0=0.01,
        kappa=0.05,
        tau=0.05,
        step_max=step,
        epsilon=1.0,
    )
    # a terminal bound the tree path meets with a little slack (so the instance is feasible)
    tree_terminal = ir.evaluate_objective(problem, problem.waypoints_init).log_det_terminal
    return _with(problem, epsilon=math.exp(tree_terminal) * 1.05), cells


def _with(problem: ir.InfoRefineProblem, **changes: object) -> ir.InfoRefineProblem:
    values: dict[str, Any] = {name: getattr(problem, name) for name in problem.__dataclass_fields__}
    values.update(changes)
    return ir.InfoRefineProblem(**values)


# --------------------------------------------------------------------------------------------------
# the model
# --------------------------------------------------------------------------------------------------


def kalman_log_dets(problem: ir.InfoRefineProblem, waypoints: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Covariance-form Kalman (Joseph) updates with ``H = Rot(ψ)ᵀ`` at random headings (exact model)."""
    sigma = problem.prior_cov.copy()
    out = []
    for k, w in enumerate(np.vstack([problem.x0, waypoints])):
        d = float(np.linalg.norm(w - problem.mean))
        if problem.vis[k] == 1.0 and d <= problem.sensing_range:
            psi = rng.uniform(-math.pi, math.pi)
            rot = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
            h = rot.T
            r = (problem.sigma0 + problem.kappa * d) ** 2 * np.eye(2)
            gain = sigma @ h.T @ np.linalg.inv(h @ sigma @ h.T + r)
            ikh = np.eye(2) - gain @ h
            sigma = ikh @ sigma @ ikh.T + gain @ r @ gain.T
        out.append(math.log(np.linalg.det(sigma)))
    return np.array(out)


def test_exact_objective_matches_kalman_filter_with_rotated_measurements() -> None:
    rng = np.random.default_rng(3)
    problem = make_problem(vis=np.array([1.0, 0.0, 1.0, 1.0]), sensing_range=2.6)
    for _ in range(5):
        w = problem.mean + rng.uniform(-3.0, 3.0, size=(3, 2))
        expected = kalman_log_dets(problem, w, rng)
        got = ir.evaluate_objective(problem, w, smooth=False)
        np.testing.assert_allclose(got.log_det, expected, rtol=1e-9, atol=1e-9)
        assert got.objective == pytest.approx(expected.sum(), rel=1e-9)
        assert got.log_det_terminal == pytest.approx(expected[-1], rel=1e-9)


def test_smoothed_objective_approaches_exact_model_away_from_range_edge() -> None:
    problem = make_problem(tau=1e-4, distance_smoothing=1e-9)
    w = np.array([[0.5, 0.0], [1.0, 0.3], [1.5, 0.0]])  # all well inside the 4 m range
    smooth = ir.evaluate_objective(problem, w).log_det
    exact = ir.evaluate_objective(problem, w, smooth=False).log_det
    np.testing.assert_allclose(smooth, exact, rtol=1e-7)


def test_gradient_matches_central_differences_of_numpy_model() -> None:
    rng = np.random.default_rng(11)
    for trial in range(6):
        problem, _ = corridor_instance(rng, horizon=int(rng.integers(2, 8)))
        # points near the range edge and near the mean exercise the sigmoid and the smoothed distance
        w = problem.waypoints_init + rng.normal(0.0, 0.2, size=problem.waypoints_init.shape)
        if trial % 2:
            w[-1] = problem.mean + np.array([problem.sensing_range - 0.02, 0.0])
        value, grad = ir.objective_and_gradient(problem, w)
        assert value == pytest.approx(ir.evaluate_objective(problem, w).objective, rel=1e-12, abs=1e-10)
        h = 1e-6
        fd = np.zeros_like(w)
        for idx in np.ndindex(*w.shape):
            plus, minus = w.copy(), w.copy()
            plus[idx] += h
            minus[idx] -= h
            fd[idx] = (
                ir.evaluate_objective(problem, plus).objective - ir.evaluate_objective(problem, minus).objective
            ) / (2 * h)
        np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-5 * max(1.0, float(np.max(np.abs(fd)))))


# --------------------------------------------------------------------------------------------------
# analytic optimum
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("horizon", "distance"),
    [
        (3, 4.0),  # never reaches the object: w(k) = x0 + k δ u
        (8, 2.2),  # reaches it after 5 steps (4.4 δ) and stays on the mean
    ],
)
def test_optimum_runs_straight_at_full_step_toward_the_object(horizon: int, distance: float) -> None:
    """Every cost term decreases in every gain, each gain decreases in ‖w(k) − μ‖ ≥ max(D − kδ, 0),
    and the straight run at full step attains every bound at once: it is the unique minimiser."""
    step = 0.5
    direction = np.array([0.6, 0.8])
    x0 = np.array([1.0, -2.0])
    mean = x0 + distance * direction
    zigzag = x0 + np.array([[0.3 * (k + 1), 0.25 * (-1) ** k] for k in range(horizon)])
    problem = ir.InfoRefineProblem(
        x0=x0,
        waypoints_init=zigzag,
        prior_cov=np.array([[2.0, 0.5], [0.5, 1.0]]),
        mean=mean,
        cells=[big_square(20.0) for _ in range(horizon)],
        vis=np.ones(horizon + 1),
        sensing_range=10.0,
        sigma0=0.01,
        kappa=0.05,
        tau=0.05,
        step_max=step,
        epsilon=1.0,
    )
    result = ir.solve_info_refine(problem, ir.InfoRefineOptions(tol=1e-9), ir.InfoRefineSolverCache())
    assert result.success, result.status
    k = np.arange(1, horizon + 1)[:, None]
    expected = x0 + np.minimum(k * step, distance) * direction
    np.testing.assert_allclose(result.waypoints, expected, atol=1e-3)
    assert result.objective <= ir.evaluate_objective(problem, expected).objective + 1e-6


# --------------------------------------------------------------------------------------------------
# cache
# --------------------------------------------------------------------------------------------------


def test_cached_solver_is_reused_per_shape_and_options() -> None:
    cache = ir.InfoRefineSolverCache()
    first = ir.solve_info_refine(make_problem(), cache=cache)
    other = make_problem(mean=np.array([-2.0, 1.0]), prior_cov=np.eye(2) * 0.7)  # same shape, new numbers
    second = ir.solve_info_refine(other, cache=cache)
    assert (first.solver_reused, second.solver_reused) == (False, True)
    assert len(cache) == 1
    assert second.build_time == 0.0 and first.build_time > 0.0
    # the reused solver solves the new numbers, not the old ones
    fresh = ir.solve_info_refine(other, cache=ir.InfoRefineSolverCache())
    np.testing.assert_allclose(second.waypoints, fresh.waypoints, atol=1e-9)

    longer = make_problem(
        waypoints_init=np.array([[0.4, 0.1], [0.8, -0.1], [1.2, 0.1], [1.6, 0.0]]),
        cells=[big_square() for _ in range(4)],
        vis=np.ones(5),
    )
    third = ir.solve_info_refine(longer, cache=cache)
    assert not third.solver_reused and len(cache) == 2

    ir.solve_info_refine(make_problem(), ir.InfoRefineOptions(tol=1e-8), cache=cache)
    assert len(cache) == 3  # solver options are part of the key
    assert [key[:2] for key in cache] == [(3, 4), (4, 4), (3, 4)]


def test_cell_rows_option_shares_one_solver_across_cell_sizes() -> None:
    cache = ir.InfoRefineSolverCache()
    options = ir.InfoRefineOptions(cell_rows=6)
    four = make_problem()
    a, b = big_square()
    five = make_problem(cells=[(np.vstack([a, [[1.0, 1.0]]]), np.append(b, 60.0)) for _ in range(3)])
    assert not ir.solve_info_refine(four, options, cache).solver_reused
    assert ir.solve_info_refine(five, options, cache).solver_reused
    assert len(cache) == 1


def test_cache_drops_least_recently_used() -> None:
    cache = ir.InfoRefineSolverCache(max_entries=1)
    ir.solve_info_refine(make_problem(), cache=cache)
    ir.solve_info_refine(make_problem(), ir.InfoRefineOptions(max_iter=50), cache=cache)
    assert len(cache) == 1 and cache.keys()[0][2] == 50


# --------------------------------------------------------------------------------------------------
# constraints at the solution
# --------------------------------------------------------------------------------------------------


def test_cells_steps_and_terminal_bound_hold_on_random_instances() -> None:
    rng = np.random.default_rng(2024)
    cache = ir.InfoRefineSolverCache()
    solved = active = improved = 0
    for _ in range(8):
        problem, raw_cells = corridor_instance(rng, horizon=int(rng.integers(3, 13)))
        result = ir.solve_info_refine(problem, cache=cache)
        assert result.success, (result.status, result.message)
        solved += 1
        w = np.vstack([problem.x0, result.waypoints])
        steps = np.linalg.norm(np.diff(w, axis=0), axis=1)
        assert np.all(steps <= problem.step_max + 1e-6)
        for k, (a, b) in enumerate(raw_cells):
            norms = np.linalg.norm(a, axis=1)
            for point in (w[k], w[k + 1]):
                assert np.all(a @ point - b <= 1e-6 * norms)
            active += int(np.any(a @ w[k + 1] - b >= -1e-4 * norms))
        improved += result.objective < ir.evaluate_objective(problem, problem.waypoints_init).objective
        # terminal bound, recomputed with numpy's inverse and determinant
        gains = np.cumsum(ir.information_gains(problem, result.waypoints))
        omega_final = np.linalg.inv(problem.prior_cov) + gains[-1] * np.eye(2)
        assert -math.log(np.linalg.det(omega_final)) <= math.log(problem.epsilon) + 1e-6
        assert result.max_violation <= 1e-6
    assert solved == 8
    assert active >= 8  # the cells do bind somewhere: the check is not vacuous
    assert improved >= 6  # and refinement lowers the cost of the tree path on most instances


# --------------------------------------------------------------------------------------------------
# failures are results, bad input is an error
# --------------------------------------------------------------------------------------------------


def test_iteration_limit_returns_failure_with_ipopt_status() -> None:
    problem = make_problem()
    result = ir.solve_info_refine(problem, ir.InfoRefineOptions(max_iter=1))
    assert not result.success
    assert result.status == "Maximum_Iterations_Exceeded"
    assert result.iterations == 1
    assert result.waypoints.shape == (3, 2)


def test_infeasible_terminal_bound_returns_failure_not_exception() -> None:
    problem = make_problem(epsilon=1e-30)  # three measurements cannot shrink det Σ that far
    best_possible = ir.evaluate_objective(problem, np.repeat(problem.mean[None], 3, axis=0)).log_det_terminal
    assert best_possible > math.log(1e-30)
    result = ir.solve_info_refine(problem)
    assert not result.success
    assert result.status not in ir.SUCCESS_STATUSES
    assert result.status  # IPOPT's own status string, e.g. Infeasible_Problem_Detected


def test_warm_start_off_starts_from_x0_and_still_solves() -> None:
    result = ir.solve_info_refine(make_problem(), ir.InfoRefineOptions(warm_start=False))
    assert result.success and result.max_violation <= 1e-6


@pytest.mark.parametrize(
    ("overrides", "needle"),
    [
        ({"x0": np.zeros(3)}, "x0 must have shape (2,)"),
        ({"waypoints_init": np.zeros((0, 2))}, "at least one waypoint"),
        ({"waypoints_init": np.array([[0.0, np.nan]] * 3)}, "waypoints_init must be finite"),
        ({"prior_cov": np.array([[1.0, 2.0], [2.0, 1.0]])}, "positive definite"),
        ({"prior_cov": np.array([[1.0, 0.1], [0.0, 1.0]])}, "symmetric"),
        ({"mean": "here"}, "mean must be a numeric array"),
        ({"cells": [big_square()] * 2}, "expected 3"),
        ({"cells": np.zeros((3, 4, 2))}, "sequence of 3 pairs"),
        ({"cells": [(BOX, np.ones(3))] * 3}, "matching A's rows"),
        ({"cells": [(np.zeros((1, 2)), np.array([-1.0]))] * 3}, "the cell is empty"),
        ({"cells": [(BOX, np.array([-1.0, 2.0, 1.0, 1.0]))] * 3}, "outside cells[0]"),
        ({"vis": np.ones(3)}, "(4,) = (F+1,)"),
        ({"vis": np.array([1.0, 2.0, 0.0, 1.0])}, "only 0 or 1"),
        ({"sigma0": 0.0}, "sigma0 must be a finite positive number"),
        ({"kappa": -0.1}, "kappa must be a finite non-negative number"),
        ({"tau": math.inf}, "tau must be a finite positive number"),
        ({"step_max": True}, "step_max must be a real number"),
        ({"epsilon": -1e-3}, "epsilon must be a finite positive number"),
    ],
)
def test_bad_problems_raise_clear_errors(overrides: dict[str, object], needle: str) -> None:
    with pytest.raises(ir.InfoRefineProblemError) as info:
        make_problem(**overrides)
    assert needle in str(info.value)


def test_bad_waypoints_for_evaluation_raise() -> None:
    with pytest.raises(ir.InfoRefineProblemError, match=r"\(3, 2\) = \(F, 2\)"):
        ir.evaluate_objective(make_problem(), np.zeros((2, 2)))
    with pytest.raises(ir.InfoRefineProblemError, match="must be an InfoRefineProblem"):
        ir.solve_info_refine(cast(Any, "problem"))


def test_unknown_and_invalid_options_raise() -> None:
    with pytest.raises(ir.InfoRefineOptionsError, match=r"unknown info_refine option\(s\) \['max_iters'\]"):
        ir.InfoRefineOptions.from_mapping({"max_iters": 10})
    assert ir.InfoRefineOptions.from_mapping({"max_iter": 10, "tol": 1e-7}).max_iter == 10
    for bad, needle in [
        ({"max_iter": 0}, "max_iter must be >= 1"),
        ({"max_iter": 2.5}, "max_iter must be an integer"),
        ({"max_cpu_time": -1.0}, "max_cpu_time must be a finite positive"),
        ({"linear_solver": "umfpack"}, "linear_solver must be one of"),
        ({"warm_start": "yes"}, "warm_start must be true or false"),
        ({"print_level": 13}, "print_level must be in 0..12"),
    ]:
        with pytest.raises(ir.InfoRefineOptionsError, match=needle):
            ir.InfoRefineOptions.from_mapping(bad)
    with pytest.raises(ir.InfoRefineOptionsError, match="cell_rows = 2 is smaller"):
        ir.solve_info_refine(make_problem(), ir.InfoRefineOptions(cell_rows=2))


def test_problem_arrays_are_read_only_and_rows_normalised() -> None:
    problem = make_problem(cells=[(2.0 * BOX, np.full(4, 100.0))] * 3)
    with pytest.raises(ValueError):
        problem.x0[0] = 1.0
    a, b = problem.cells[0]
    np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1.0)
    np.testing.assert_allclose(b, 50.0)


def test_shared_validation_helpers_raise_the_callers_error_type() -> None:
    from rip_opt.formulations import _validation as v

    class Mine(ValueError):
        pass

    assert v.finite_array([[1, 2]], "a", (None, 2), Mine).dtype == np.float64
    for bad, needle in [(lambda: v.finite_array([1.0, np.inf], "a", (2,), Mine), "a must be finite"),
                        (lambda: v.finite_array(np.zeros(3), "a", (2,), Mine), "a must have shape (2,)"),
                        (lambda: v.finite_array("x", "a", (2,), Mine), "a must be a numeric array"),
                        (lambda: v.positive(True, "t", Mine), "t must be a real number"),
                        (lambda: v.positive(0.0, "t", Mine), "t must be a finite positive number"),
                        (lambda: v.positive(-1.0, "t", Mine, allow_zero=True), "finite non-negative"),
                        (lambda: v.integer(2.0, "n", Mine, 1), "n must be an integer"),
                        (lambda: v.integer(13, "n", Mine, 0, 12), "n must be in 0..12")]:
        with pytest.raises(Mine) as info:
            bad()
        assert needle in str(info.value)
    frozen = v.frozen_copy([1.0, 2.0])
    assert not frozen.flags.writeable and v.positive(0.0, "t", Mine, allow_zero=True) == 0.0


def test_nlp_parameters_are_named_entries_that_hold_the_problem() -> None:
    """The packed parameter vector, read back by name, holds the problem's numbers (cells padded)."""
    problem = make_problem()
    layout = ir._ParameterLayout(problem.horizon, problem.cell_rows + 2)
    symbols = layout.symbols()
    values = symbols(ir._pack_parameters(problem, symbols))
    np.testing.assert_array_equal(np.asarray(values["mean"]).ravel(), problem.mean)
    np.testing.assert_array_equal(np.asarray(values["x0"]).ravel(), problem.x0)
    np.testing.assert_array_equal(np.asarray(values["vis"]).ravel(), problem.vis)
    assert float(values["log_epsilon"]) == math.log(problem.epsilon)
    assert float(values["eta"]) == problem.distance_smoothing
    info = np.linalg.inv(problem.prior_cov)
    np.testing.assert_allclose([float(values["info_a"]), float(values["info_b"]), float(values["info_c"])],
                               [info[0, 0], info[0, 1], info[1, 1]], rtol=1e-12)
    for k, (a, b) in enumerate(problem.cells):
        cell_a, cell_b = np.asarray(values["cell_a", k]), np.asarray(values["cell_b", k]).ravel()
        np.testing.assert_array_equal(cell_a[: a.shape[0]], a)
        np.testing.assert_array_equal(cell_b[: b.shape[0]], b)
        assert np.all(cell_a[a.shape[0]:] == 0.0) and np.all(cell_b[b.shape[0]:] == 1.0)  # inactive 0·w <= 1
