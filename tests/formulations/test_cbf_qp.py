"""Tests of the CBF-QP safety filter (formulations/cbf_qp.py).

References used here are independent of the code under test: an active-set enumeration of the
3-variable QP (exact up to linear algebra), the analytic unicycle flow with analytic circle distances,
and the semantics of the options.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import logging
import math
import warnings

import cvxpy as cp
import hypothesis
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rip_opt.formulations import cbf_qp
from rip_opt.formulations.cbf_qp import (
    CbfQpFastPath,
    CbfQpFilter,
    CbfQpInputError,
    CbfQpResult,
    CbfQpSolverNameError,
    CbfQpSpec,
    CbfQpSpecError,
    assemble_rows,
    solve_single_barrier_closed_form,
)

# Interior-point accuracy: ~1e-8 on u at strictly complementary optima, but ~sqrt(tolerance) ≈ 1e-6 when a
# constraint binds with a zero multiplier (e.g. h = 0 with u_nom on the boundary), which hypothesis finds.
DEGENERATE_ATOL = 5e-6
# The DAQP fast path is an active-set method: exact up to rounding.
EXACT_ATOL = 1e-9

SPEC = CbfQpSpec(n_slots=4, v_max=1.0, omega_max=2.0, lookahead=0.1, alpha=2.0, slack_penalty=1e4)


@functools.cache
def _filter(solver: str = "CLARABEL") -> CbfQpFilter:
    return CbfQpFilter(SPEC, solver=solver)


# --------------------------------------------------------------------------- independent reference


def active_set_reference(spec: CbfQpSpec, A: np.ndarray, b: np.ndarray, u_nom: np.ndarray) -> np.ndarray:
    """Exact optimum ``(v, ω, s)`` by enumerating active sets of the QP in ``x = (v, ω, s)``.

    ``min (u − u_nom)ᵀW(u − u_nom) + ρ s`` s.t. ``A u ≥ b − s``, ``s ≥ 0``, ``|u| ≤ bounds``.  For each set
    of at most three constraints held with equality, solve the KKT system; keep the points that are
    primal feasible with non-negative multipliers and return the one of least objective.
    """
    w = spec.weights
    P = np.diag([2 * w[0], 2 * w[1], 0.0])
    q = np.array([-2 * w[0] * u_nom[0], -2 * w[1] * u_nom[1], spec.slack_penalty])
    G = [[-A[j, 0], -A[j, 1], -1.0] for j in range(A.shape[0])] + [[0.0, 0.0, -1.0]]
    g = [*(-b), 0.0]
    for i, bound in ((0, spec.v_max), (1, spec.omega_max)):
        for sign in (1.0, -1.0):
            row = [0.0, 0.0, 0.0]
            row[i] = sign
            G.append(row)
            g.append(bound)
    G_arr, g_arr = np.array(G), np.array(g)
    scale = 1.0 + np.max(np.abs(g_arr))
    best: tuple[float, np.ndarray] | None = None
    for size in range(4):
        for subset in itertools.combinations(range(len(g_arr)), size):
            rows = list(subset)
            K = np.zeros((3 + size, 3 + size))
            K[:3, :3] = P
            K[:3, 3:] = G_arr[rows].T
            K[3:, :3] = G_arr[rows]
            if np.linalg.matrix_rank(K) < 3 + size:
                continue
            sol = np.linalg.solve(K, np.concatenate([-q, g_arr[rows]]))
            x, lam = sol[:3], sol[3:]
            # the solve's rounding error in x grows with cond(K) and the size of the whole solution (large
            # multipliers included): accept primal residuals of that order, but never more than 1e-10 (a nearly
            # singular K would otherwise let a clearly infeasible point through)
            rounding = min(1e-10, 32 * np.finfo(float).eps * np.linalg.cond(K) * (1.0 + np.max(np.abs(sol))))
            if np.all(G_arr @ x <= g_arr + 1e-12 * scale + rounding) and np.all(lam >= -1e-9):
                # score the candidate at its least feasible slack s = max(0, max_j (b_j − A_j u)): a slack a hair
                # below it (allowed by the tolerance) would otherwise win by ρ times that hair
                x = x.copy()
                x[2] = max(0.0, float(np.max(b - A @ x[:2]))) if A.shape[0] else 0.0
                objective = 0.5 * x @ P @ x + q @ x
                if best is None or objective < best[0]:
                    best = (objective, x)
    assert best is not None, "the QP is always feasible, so some active set must be optimal"
    return best[1]


def _reference_for(spec: CbfQpSpec, u_nom, psi, h, grad_h) -> np.ndarray:
    """Reference built from the raw inputs (its own J(ψ)), not from the code's slot assembly."""
    d = spec.lookahead
    J = np.array([[math.cos(psi), -d * math.sin(psi)], [math.sin(psi), d * math.cos(psi)]])
    order = np.argsort(h, kind="stable")[: spec.n_slots]
    A = np.asarray(grad_h, float)[order] @ J
    b = -spec.alpha * np.asarray(h, float)[order]
    return active_set_reference(spec, A.reshape(-1, 2), b, np.asarray(u_nom, float))


def assert_matches_reference(u, slack, reference, spec: CbfQpSpec, u_nom, psi, h, grad_h) -> None:
    """``(u, slack)`` is the reference optimum: equal within ``EXACT_ATOL``, or — where the instance is so
    degenerate that double precision does not pin ``u`` down to 1e-9 (barriers within 1e-10 of zero leave the
    objective flat to rounding there) — feasible to rounding and no worse than the reference's objective
    beyond rounding.  A wrong optimum fails both."""
    u = np.asarray(u, float)
    if np.allclose(u, reference[:2], rtol=0.0, atol=EXACT_ATOL) and abs(slack - reference[2]) <= EXACT_ATOL:
        return
    d = spec.lookahead
    J = np.array([[math.cos(psi), -d * math.sin(psi)], [math.sin(psi), d * math.cos(psi)]])
    order = np.argsort(h, kind="stable")[: spec.n_slots]
    A = (np.asarray(grad_h, float)[order] @ J).reshape(-1, 2)
    b = -spec.alpha * np.asarray(h, float)[order]
    w = np.asarray(spec.weights, float)
    u_nom = np.asarray(u_nom, float)
    assert slack >= -1e-12 and np.all(np.abs(u) <= np.asarray(spec.input_bounds) * (1 + 1e-12)), (u, slack)
    assert np.all(A @ u + slack >= b - 1e-12 * (1 + np.max(np.abs(b), initial=0.0))), (u, slack)
    mine = float(w @ (u - u_nom) ** 2 + spec.slack_penalty * slack)
    best = float(w @ (reference[:2] - u_nom) ** 2 + spec.slack_penalty * reference[2])
    assert mine <= best + 1e-13 * (1 + abs(best)), (u, slack, reference, mine, best)


@st.composite
def filter_instances(draw, max_barriers: int = 4):
    k = draw(st.integers(0, max_barriers))
    angle = st.floats(-math.pi, math.pi)
    psi = draw(angle)
    u_nom = np.array([draw(st.floats(-1.3, 1.3)), draw(st.floats(-2.5, 2.5))])
    h = np.array([draw(st.floats(-0.5, 1.5)) for _ in range(k)])
    directions = [draw(angle) for _ in range(k)]
    scales = [draw(st.floats(0.2, 3.0)) for _ in range(k)]
    grad = np.array([[s * math.cos(t), s * math.sin(t)] for s, t in zip(scales, directions, strict=True)])
    return u_nom, psi, h, grad.reshape(k, 2)


# --------------------------------------------------------------------------- structure


def test_problem_is_dpp_and_resolves_without_warnings():
    filt = _filter()
    assert filt.problem.is_dpp()
    assert set(filt.parameters) == {"A", "b", "u_nom"}
    assert filt.parameters["A"].shape == (SPEC.n_slots, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # cvxpy warns when a parametrised problem is not DPP
        for psi in (0.0, 1.0):
            result = filt.solve([0.5, 0.1], psi, [0.2], [[-1.0, 0.0]])
            assert result.status == "optimal"


def test_unused_slots_are_inactive_rows():
    rows = assemble_rows(SPEC, [0.3, 0.0], 0.4, [0.5], [[0.0, 1.0]])
    assert rows.n_used == 1
    np.testing.assert_array_equal(rows.A[1:], 0.0)
    np.testing.assert_array_equal(rows.b[1:], -1.0)
    J = np.array([[math.cos(0.4), -0.1 * math.sin(0.4)], [math.sin(0.4), 0.1 * math.cos(0.4)]])
    np.testing.assert_allclose(rows.A[0], np.array([0.0, 1.0]) @ J)
    assert rows.b[0] == pytest.approx(-SPEC.alpha * 0.5)


# --------------------------------------------------------------------------- optimality


def _judge_against_reference(result, reference) -> None:
    """Any status of a cvxpy-path result is judged against the exact reference: an optimum must be
    it (within interior-point accuracy), anything else must be a recorded brake."""
    if result.status == "optimal":
        np.testing.assert_allclose(result.u, reference[:2], atol=DEGENERATE_ATOL)
        assert result.slack == pytest.approx(reference[2], abs=DEGENERATE_ATOL)
        assert np.all(np.abs(result.u) <= SPEC.input_bounds + 1e-9)
        assert np.all(result.cbf_margins >= -result.slack - 1e-7)
    elif result.status == "optimal_inaccurate":  # stopped short on a degenerate instance
        np.testing.assert_allclose(result.u, reference[:2], atol=1e-3)
    else:  # any other solver outcome (e.g. cvxpy's "user_limit") must be a recorded brake
        assert result.braked and result.reason
        np.testing.assert_array_equal(result.u, [0.0, 0.0])


@settings(max_examples=60, deadline=None)
@given(filter_instances())
def test_cvxpy_and_fast_path_match_active_set_reference(instance):
    u_nom, psi, h, grad = instance
    reference = _reference_for(SPEC, u_nom, psi, h, grad)
    fast = _filter().solve_fast(u_nom, psi, h, grad)
    assert fast.status == "optimal", fast.reason
    assert_matches_reference(fast.u, fast.slack, reference, SPEC, u_nom, psi, h, grad)
    assert np.all(np.abs(fast.u) <= SPEC.input_bounds + 1e-12)
    assert np.all(fast.cbf_margins >= -fast.slack - 1e-9)
    _judge_against_reference(_filter().solve(u_nom, psi, h, grad), reference)


def _plain_cvxpy_clarabel(filt: CbfQpFilter, u_nom, psi, h, grad) -> tuple[np.ndarray, float]:
    rows = assemble_rows(SPEC, u_nom, psi, h, grad)
    filt.parameters["A"].value = rows.A
    filt.parameters["b"].value = rows.b
    filt.parameters["u_nom"].value = rows.u_nom
    filt.problem.solve(solver=cp.CLARABEL, **cbf_qp.CLARABEL_SETTINGS)
    assert filt.problem.status == cp.OPTIMAL
    return np.asarray(filt.variables["u"].value), float(filt.variables["slack"].value)


def test_fast_path_agrees_with_plain_cvxpy_clarabel_on_random_instances():
    rng = np.random.default_rng(2024)
    filt = _filter()
    worst = 0.0
    for _ in range(200):
        k = int(rng.integers(0, SPEC.n_slots + 3))
        angles = rng.uniform(-math.pi, math.pi, size=k)
        grad = rng.uniform(0.2, 3.0, size=(k, 1)) * np.column_stack([np.cos(angles), np.sin(angles)])
        args = (rng.uniform(-1.3, 1.3, 2) * [1.0, 2.0], rng.uniform(-math.pi, math.pi),
                rng.uniform(-0.5, 1.5, size=k), grad)
        fast = filt.solve_fast(*args)
        u_plain, slack_plain = _plain_cvxpy_clarabel(filt, *args)
        assert fast.status == "optimal"
        worst = max(worst, float(np.max(np.abs(fast.u - u_plain))))
        assert fast.slack == pytest.approx(slack_plain, abs=1e-6)
    assert worst <= 1e-6


@settings(max_examples=60, deadline=None)
@given(filter_instances(max_barriers=SPEC.n_slots + 2))
def test_fast_path_agrees_with_plain_cvxpy_clarabel(instance):
    """Both paths judged against the exact reference, whatever status cvxpy's solve ends with."""
    u_nom, psi, h, grad = instance
    reference = _reference_for(SPEC, u_nom, psi, h, grad)
    fast = _filter().solve_fast(u_nom, psi, h, grad)
    assert fast.status == "optimal", fast.reason
    assert_matches_reference(fast.u, fast.slack, reference, SPEC, u_nom, psi, h, grad)
    _judge_against_reference(_filter().solve(u_nom, psi, h, grad), reference)


# --------------------------------------------------------------------------- DAQP fast path, exact

SPEC12 = CbfQpSpec(n_slots=12, v_max=0.5, omega_max=2.0, lookahead=0.05, alpha=2.0, slack_penalty=1e4)


@functools.cache
def _fast12() -> CbfQpFastPath:
    return CbfQpFastPath(SPEC12)


@functools.cache
def _filter12() -> CbfQpFilter:
    return CbfQpFilter(SPEC12)


def _jacobian(psi: float, d: float) -> np.ndarray:
    return np.array([[math.cos(psi), -d * math.sin(psi)], [math.sin(psi), d * math.cos(psi)]])


@st.composite
def infeasible_instances(draw):
    """Barrier ``j`` asks for ``a_j·u ≥ b_j`` with ``b_j`` above ``max_{|u| ≤ bounds} a_j·u`` by ``δ``:
    no input in the box satisfies it, so the optimal slack is at least ``δ``."""
    k = draw(st.integers(1, SPEC12.n_slots))
    psi = draw(st.floats(-math.pi, math.pi))
    u_nom = np.array([draw(st.floats(-0.6, 0.6)), draw(st.floats(-2.5, 2.5))])
    angles = np.array([draw(st.floats(-math.pi, math.pi)) for _ in range(k)])
    scales = np.array([draw(st.floats(0.2, 3.0)) for _ in range(k)])
    grad = scales[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
    h = np.array([draw(st.floats(-0.5, 1.5)) for _ in range(k)])
    a = grad @ _jacobian(psi, SPEC12.lookahead)
    reach = np.abs(a[:, 0]) * SPEC12.v_max + np.abs(a[:, 1]) * SPEC12.omega_max
    j = draw(st.integers(0, k - 1))
    delta = draw(st.floats(1e-3, 1.0))
    h[j] = -(reach[j] + delta) / SPEC12.alpha
    return u_nom, psi, h, grad, delta


@settings(max_examples=60, deadline=None)
@given(filter_instances(max_barriers=SPEC12.n_slots))
def test_daqp_fast_path_is_exact_on_random_instances(instance):
    u_nom, psi, h, grad = instance
    reference = _reference_for(SPEC12, u_nom * [0.5, 1.0], psi, h, grad)
    result = _fast12().solve(u_nom * [0.5, 1.0], psi, h, grad)
    assert result.status == "optimal" and result.solver == "DAQP", result.reason
    assert_matches_reference(result.u, result.slack, reference, SPEC12, u_nom * [0.5, 1.0], psi, h, grad)


@settings(max_examples=60, deadline=None)
@given(infeasible_instances())
def test_daqp_fast_path_is_exact_when_the_barriers_are_infeasible(instance):
    u_nom, psi, h, grad, delta = instance
    reference = _reference_for(SPEC12, u_nom, psi, h, grad)
    assert reference[2] >= delta - 1e-9  # the slack must be positive
    result = _fast12().solve(u_nom, psi, h, grad)
    assert result.status == "optimal" and result.solver == "DAQP", result.reason
    assert_matches_reference(result.u, result.slack, reference, SPEC12, u_nom, psi, h, grad)
    assert result.slack > 0


@settings(max_examples=60, deadline=None)
@given(filter_instances(max_barriers=4), st.floats(1.05, 3.0), st.floats(1.05, 3.0), st.booleans())
def test_daqp_fast_path_is_exact_when_input_bounds_bind(instance, over_v, over_w, flip):
    u_nom, psi, h, grad = instance
    u_nom = np.array([SPEC12.v_max * over_v, SPEC12.omega_max * over_w]) * np.sign(u_nom + 1e-3)
    u_nom = u_nom * ([1.0, 0.3] if flip else [0.3, 1.0])  # one or both coordinates beyond the box
    reference = _reference_for(SPEC12, u_nom, psi, h, grad)
    hypothesis.assume(np.any(np.abs(np.abs(reference[:2]) - SPEC12.input_bounds) < 1e-12))
    result = _fast12().solve(u_nom, psi, h, grad)
    assert result.status == "optimal" and result.solver == "DAQP", result.reason
    assert_matches_reference(result.u, result.slack, reference, SPEC12, u_nom, psi, h, grad)


def test_daqp_fast_path_matches_the_cvxpy_reference_formulation():
    rng = np.random.default_rng(7)
    reference_filter = _filter12()
    for _ in range(40):
        k = int(rng.integers(0, SPEC12.n_slots + 1))
        angles = rng.uniform(-math.pi, math.pi, size=k)
        args = ([rng.uniform(0.1, 0.5), rng.uniform(-1.0, 1.0)], float(rng.uniform(-math.pi, math.pi)),
                rng.uniform(-0.05, 0.4, size=k), np.column_stack([np.cos(angles), np.sin(angles)]))
        fast, plain = _fast12().solve(*args), reference_filter.solve(*args)
        assert fast.ok and plain.ok
        np.testing.assert_allclose(fast.u, plain.u, atol=1e-6)


@settings(max_examples=80, deadline=None)
@given(filter_instances(max_barriers=1))
def test_closed_form_matches_reference_when_applicable(instance):
    u_nom, psi, h, grad = instance
    closed = solve_single_barrier_closed_form(SPEC, u_nom, psi, h, grad)
    reference = _reference_for(SPEC, u_nom, psi, h, grad)
    ref_inside = bool(np.all(np.abs(reference[:2]) < SPEC.input_bounds - 1e-9))
    if closed.status == "optimal":
        np.testing.assert_allclose(closed.u, reference[:2], atol=1e-9)
        assert closed.slack == pytest.approx(reference[2], abs=1e-9)
    else:
        assert closed.status == "not_applicable"
        np.testing.assert_array_equal(closed.u, 0.0)
        # not applicable means a bound binds: the true optimum lies on the box boundary
        assert not ref_inside


def test_closed_form_refuses_two_barriers():
    result = solve_single_barrier_closed_form(SPEC, [0.5, 0.0], 0.0, [0.1, 0.2], [[-1, 0], [0, -1]])
    assert result.status == "not_applicable"
    assert "at most one" in result.reason


def test_every_capable_installed_solver_is_optimal_or_brakes():
    """What the filter promises whatever a solver answers: the applied command is the exact optimum (the
    active-set reference) within tolerance, or the robot brakes (``u = 0``) and the result records why.

    Any installed solver may return any status: first-order solvers (OSQP's ADMM, SCS) may stall on this QP
    because the slack's multiplier is of the order of the large penalty, or claim success with an answer on
    the bound that the command check rejects.  Neither may ever reach the robot as a wrong input.  The
    required backend (Clarabel, a dependency of the library) must find every optimum.
    """
    rng = np.random.default_rng(11)
    instances = []
    for _ in range(12):
        k = int(rng.integers(1, 5))
        angles = rng.uniform(-math.pi, math.pi, size=k)
        instances.append((rng.uniform(-1.2, 1.2, 2) * [1.0, 2.0], float(rng.uniform(-math.pi, math.pi)),
                          rng.uniform(-0.3, 1.0, size=k), np.column_stack([np.cos(angles), np.sin(angles)])))
    references = [_reference_for(SPEC, *instance) for instance in instances]
    capable = cbf_qp.qp_capable_solvers(SPEC)
    assert "CLARABEL" in capable
    for name in cp.installed_solvers():
        if name not in capable:
            with pytest.raises(CbfQpSolverNameError, match="cannot solve"):
                CbfQpFilter(SPEC, solver=name)
            continue
        for instance, reference in zip(instances, references, strict=True):
            result = _filter(name).solve(*instance)
            assert result.solver == name
            if result.ok:
                assert result.status in cbf_qp.SUCCESS_STATUSES
                np.testing.assert_allclose(result.u, reference[:2], atol=2e-3, err_msg=name)
            else:
                assert name != "CLARABEL", f"the required backend failed: {result.status}"
                assert result.status in cbf_qp.BRAKE_STATUSES, (name, result.status)
                np.testing.assert_array_equal(result.u, [0.0, 0.0])


# --------------------------------------------------------------------------- semantics


def test_feasible_nominal_input_passes_unchanged_and_inactive():
    result = _filter().solve([0.4, -0.3], 0.0, [1.0], [[-1.0, 0.0]])  # obstacle far ahead
    assert not result.active
    np.testing.assert_allclose(result.u, [0.4, -0.3], atol=1e-9)
    assert result.slack == pytest.approx(0.0, abs=1e-9)


def test_head_on_barrier_limits_speed_exactly():
    # ∇h = −heading, so ∇hᵀ J u = −v and the constraint reads v ≤ α h.
    for psi in (0.0, 2.0):
        heading = np.array([math.cos(psi), math.sin(psi)])
        result = _filter().solve_fast([0.9, 0.0], psi, [0.1], [-heading])
        assert result.active
        np.testing.assert_allclose(result.u, [SPEC.alpha * 0.1, 0.0], atol=1e-8)


def test_conflicting_barriers_use_the_slack_and_stay_bounded():
    # Two barriers both violated (h < 0) demanding motion ahead and behind: infeasible without slack.
    h = np.array([-0.2, -0.2])
    grad = np.array([[1.0, 0.0], [-1.0, 0.0]])
    result = _filter().solve([0.5, 0.0], 0.0, h, grad)
    reference = _reference_for(SPEC, [0.5, 0.0], 0.0, h, grad)
    assert result.status == "optimal"
    assert result.slack == pytest.approx(0.4, abs=1e-6) == reference[2]
    np.testing.assert_allclose(result.u, reference[:2], atol=1e-6)


def test_input_outside_bounds_is_clipped_and_marked_active():
    result = _filter().solve_fast([3.0, -5.0], 0.0, [], np.zeros((0, 2)))
    np.testing.assert_allclose(result.u, [SPEC.v_max, -SPEC.omega_max], atol=1e-7)
    assert result.active


def test_more_barriers_than_slots_keeps_the_most_critical(caplog):
    rng = np.random.default_rng(3)
    h = rng.uniform(-0.2, 1.0, size=7)
    angles = rng.uniform(-math.pi, math.pi, size=7)
    grad = np.column_stack([np.cos(angles), np.sin(angles)])
    with caplog.at_level(logging.WARNING, logger=cbf_qp.__name__):
        result = _filter().solve_fast([0.8, 0.5], 0.2, h, grad)
    assert "keeping the 4 most critical" in caplog.text
    assert result.n_dropped == 3
    np.testing.assert_allclose(np.sort(result.barrier_values), np.sort(h)[:4])
    reference = _reference_for(SPEC, [0.8, 0.5], 0.2, h, grad)
    np.testing.assert_allclose(result.u, reference[:2], atol=1e-6)


# --------------------------------------------------------------------------- failure handling


def test_solver_exception_brakes_and_records(monkeypatch):
    filt = CbfQpFilter(SPEC)

    def broken_solve(*args, **kwargs):
        raise cp.SolverError("factorisation failed")

    monkeypatch.setattr(filt.problem, "solve", broken_solve)
    result = filt.solve([0.7, 0.3], 0.0, [0.1], [[-1.0, 0.0]])
    assert result.status == "solver_failed"
    assert "factorisation failed" in result.reason
    np.testing.assert_array_equal(result.u, [0.0, 0.0])
    assert np.all(np.isfinite(result.cbf_margins)) and math.isfinite(result.slack)


def _lying_daqp(command):
    """A stand-in for ``daqp.solve`` that claims an optimum (exit flag 1) for ``command``."""

    def solve(H, f, A, bupper, blower, sense, **settings):
        x = np.zeros(H.shape[0])
        x[:2] = command
        return x, 0.0, 1, {"iterations": 1, "nodes": 1, "lam": np.zeros(len(bupper))}

    return solve


class _LyingClarabel:
    """A stand-in for ``clarabel.DefaultSolver`` that reports ``Solved`` with a fixed ``x``."""

    command = (5.0, 0.0)

    def __init__(self, *args, **kwargs):
        pass

    def solve(self):
        import clarabel

        class Solution:
            status = clarabel.SolverStatus.Solved
            x = (*self.command, 0.0)
            iterations = 1

        return Solution()


def test_daqp_exception_falls_back_to_clarabel(monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("factorisation failed")

    monkeypatch.setattr(cbf_qp.daqp, "solve", broken)
    args = ([0.7, 0.3], 0.0, [0.1], [[-1.0, 0.0]])
    result = CbfQpFastPath(SPEC).solve(*args)
    assert result.ok and result.solver == "CLARABEL-direct"
    assert "factorisation failed" in result.reason
    np.testing.assert_allclose(result.u, _reference_for(SPEC, *args)[:2], atol=1e-6)


def test_fast_path_exception_in_both_solvers_brakes(monkeypatch):
    import clarabel

    class Exploding:
        def __init__(self, *args, **kwargs):
            raise RuntimeError("KKT solve failed")

    monkeypatch.setattr(cbf_qp.daqp, "solve", _lying_daqp([math.nan, 0.0]))
    monkeypatch.setattr(clarabel, "DefaultSolver", Exploding)
    result = CbfQpFastPath(SPEC).solve([0.7, 0.3], 0.0, [0.1], [[-1.0, 0.0]])
    assert result.status == "solver_failed" and "KKT solve failed" in result.reason
    assert "non-finite" in result.reason  # the DAQP answer's fault is recorded too
    np.testing.assert_array_equal(result.u, [0.0, 0.0])


def test_solved_answer_out_of_bounds_is_rejected_and_falls_back(monkeypatch):
    """A solver that says "solved" with 10× v_max is not applied: the fast path asks Clarabel."""
    monkeypatch.setattr(cbf_qp.daqp, "solve", _lying_daqp([10 * SPEC.v_max, 0.0]))
    args = ([0.7, 0.3], 0.0, [0.1], [[-1.0, 0.0]])  # v <= alpha h = 0.2 binds: DAQP is asked
    result = CbfQpFastPath(SPEC).solve(*args)
    assert result.ok and result.solver == "CLARABEL-direct"
    assert "rejected" in result.reason and "input bounds" in result.reason
    np.testing.assert_allclose(result.u, _reference_for(SPEC, *args)[:2], atol=1e-6)


@pytest.mark.parametrize(("command", "what"), [((10.0, 0.0), "input bounds"), ((0.9, 0.0), "barrier row"),
                                               ((-0.9, 1.9), "worse than braking")])
def test_lying_solvers_brake_with_status_rejected(monkeypatch, command, what, caplog):
    """Both solvers claim success with a bad command: brake, status ``rejected``, reason recorded.

    The instance: obstacle straight ahead at h = 0.1, so ``v ≤ α h = 0.2`` binds for ``v_nom = 0.3`` (0.9
    breaks the barrier); a full reverse turn is admissible but costs more than braking.
    """
    import clarabel

    monkeypatch.setattr(cbf_qp.daqp, "solve", _lying_daqp(command))
    monkeypatch.setattr(_LyingClarabel, "command", command)
    monkeypatch.setattr(clarabel, "DefaultSolver", _LyingClarabel)
    with caplog.at_level(logging.WARNING, logger=cbf_qp.__name__):
        result = CbfQpFastPath(SPEC).solve([0.3, 0.0], 0.0, [0.1], [[-1.0, 0.0]])
    assert result.status == cbf_qp.FilterStatus.REJECTED == "rejected"
    assert result.braked and not result.ok
    assert what in result.reason
    np.testing.assert_array_equal(result.u, [0.0, 0.0])
    assert "rejected" in caplog.text


@pytest.mark.parametrize("path", ["cvxpy", "clarabel", "fast"])
def test_iteration_limit_is_a_recorded_failure(path, caplog):
    args = ([0.9, 0.3], 0.0, [0.1], [[-1.0, 0.0]])
    with caplog.at_level(logging.WARNING, logger=cbf_qp.__name__):
        if path == "cvxpy":
            result = CbfQpFilter(SPEC, solver_options={"max_iter": 1}).solve(*args)
        elif path == "clarabel":
            result = cbf_qp.CbfQpClarabel(SPEC, settings={"max_iter": 1}).solve(*args)
        else:
            result = CbfQpFastPath(SPEC, settings={"iter_limit": 1}, clarabel_settings={"max_iter": 1}).solve(*args)
    assert result.status == "solver_failed"
    assert result.reason
    np.testing.assert_array_equal(result.u, [0.0, 0.0])
    assert "solver_failed" in caplog.text


# --------------------------------------------------------------------------- bad options and inputs


@pytest.mark.parametrize(
    ("field", "value"),
    [("n_slots", 0), ("n_slots", 2.5), ("n_slots", True), ("v_max", 0.0), ("omega_max", -1.0),
     ("lookahead", 0.0), ("alpha", math.nan), ("slack_penalty", math.inf), ("weight_v", 0.0),
     ("weight_omega", -0.1), ("active_tolerance", 0.0), ("v_max", "fast")],
)
def test_bad_spec_raises(field, value):
    base = dict(n_slots=4, v_max=1.0, omega_max=2.0, lookahead=0.1, alpha=2.0, slack_penalty=1e4)
    base[field] = value
    with pytest.raises(CbfQpSpecError, match=field):
        CbfQpSpec(**base)


def test_unknown_solver_lists_installed_ones():
    with pytest.raises(CbfQpSolverNameError, match="CLARABEL") as info:
        CbfQpFilter(SPEC, solver="NO_SUCH_SOLVER")
    assert "not installed" in str(info.value)
    assert isinstance(info.value, ValueError)


def test_unknown_clarabel_setting_raises():
    with pytest.raises(CbfQpSpecError, match="no_such_setting"):
        cbf_qp.CbfQpClarabel(SPEC, settings={"no_such_setting": 1})


@pytest.mark.parametrize(
    ("u_nom", "psi", "h", "grad", "what"),
    [([0.1, 0.2, 0.3], 0.0, [0.1], [[1.0, 0.0]], "u_nom"),
     ([0.1, math.nan], 0.0, [0.1], [[1.0, 0.0]], "u_nom"),
     ([0.1, 0.2], [0.0, 1.0], [0.1], [[1.0, 0.0]], "psi"),
     ([0.1, 0.2], math.inf, [0.1], [[1.0, 0.0]], "psi"),
     ([0.1, 0.2], 0.0, [0.1, 0.2], [[1.0, 0.0]], "grad_h"),
     ([0.1, 0.2], 0.0, [[0.1]], [[1.0, 0.0]], "h"),
     ([0.1, 0.2], 0.0, [0.1], [[1.0, math.nan]], "grad_h"),
     ([0.1, 0.2], 0.0, ["a"], [[1.0, 0.0]], "h"),
     # J(0) = diag(1, d): an inf meets a zero entry of J, the finiteness test must still see it
     ([0.1, 0.2], 0.0, [0.1], [[0.0, -math.inf]], "grad_h"),
     ([0.0, 0.0], 0.0, [0.1], [[math.inf, 0.0]], "grad_h"),
     ([0.1, 0.2], 0.0, [math.inf], [[1.0, 0.0]], "h"),
     # more barriers than the 4 slots: a bad row that would be dropped is still an error
     ([0.1, 0.2], 0.0, [0.1, 0.1, 0.1, 0.1, 0.9], [[1.0, 0.0]] * 4 + [[math.nan, 0.0]], "grad_h")],
)
def test_bad_inputs_raise(u_nom, psi, h, grad, what):
    for solve in (_filter().solve, _filter().solve_fast,
                  lambda *a: solve_single_barrier_closed_form(SPEC, *a)):
        with pytest.raises(CbfQpInputError, match=what):
            solve(u_nom, psi, h, grad)


# The fast path tries the box projection first only while its previous call was idle; after a call
# whose rows bound it calls DAQP first and tests finiteness on the answer's margins.  Both orders must
# give the exact optimum and the same input errors.
_BINDING = ([0.4, 0.3], 0.0, [0.01], [[-1.0, 0.0]])  # an obstacle just ahead: v <= alpha h binds
_IDLE = ([0.2, 0.1], 0.3, [0.5, 0.8], [[1.0, 0.0], [0.0, 1.0]])  # obstacles behind: nothing binds


@settings(max_examples=40, deadline=None)
@given(st.lists(filter_instances(max_barriers=SPEC12.n_slots), min_size=2, max_size=6), st.booleans())
def test_daqp_fast_path_is_exact_whatever_its_previous_call(instances, binding_first):
    fast = _fast12()
    fast.solve(*(_BINDING if binding_first else _IDLE))
    for u_nom, psi, h, grad in instances:
        u_nom = u_nom * [0.5, 1.0]
        reference = _reference_for(SPEC12, u_nom, psi, h, grad)
        result = fast.solve(u_nom, psi, h, grad)
        assert result.ok and result.command_checked, result.reason
        assert_matches_reference(result.u, result.slack, reference, SPEC12, u_nom, psi, h, grad)


def test_idle_problem_after_a_binding_one_returns_the_nominal_input():
    fast = _fast12()
    assert fast.solve(*_BINDING).active
    result = fast.solve(*_IDLE)  # DAQP is asked first now; its answer is the box projection
    assert result.ok and not result.active and result.slack == 0.0
    np.testing.assert_allclose(result.u, _IDLE[0], atol=1e-12)
    np.testing.assert_allclose(result.cbf_margins, np.asarray(_IDLE[3]) @ _jacobian(_IDLE[1], SPEC12.lookahead)
                               @ _IDLE[0] + SPEC12.alpha * np.asarray(_IDLE[2]), atol=1e-12)


@pytest.mark.parametrize(
    ("h", "grad", "what"),
    [([0.1], [[1.0, math.nan]], "grad_h"), ([0.1], [[0.0, -math.inf]], "grad_h"),
     ([0.1], [[math.inf, 0.0]], "grad_h"), ([math.inf], [[1.0, 0.0]], "h"), ([math.nan], [[1.0, 0.0]], "h"),
     ([-math.inf, 0.1], [[1.0, 0.0], [0.0, 1.0]], "h")],
)
def test_bad_inputs_raise_after_a_binding_call(h, grad, what):
    fast = _fast12()
    assert fast.solve(*_BINDING).active  # the next call goes to DAQP before any finiteness test
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # inf · 0 in the rows: the input is what is bad
        with pytest.raises(CbfQpInputError, match=what):
            fast.solve([0.1, 0.2], 0.0, h, grad)


def test_own_solvers_mark_their_checked_answers_and_brakes_are_not_marked():
    args = ([0.4, 0.3], 0.2, [0.01, -0.02], [[-1.0, 0.0], [-0.6, -0.8]])
    for result in (CbfQpFastPath(SPEC).solve(*args), cbf_qp.CbfQpClarabel(SPEC).solve(*args), _filter().solve(*args),
                   solve_single_barrier_closed_form(SPEC, [0.4, 0.3], 0.2, [0.3], [[-1.0, 0.0]])):
        assert result.ok and result.command_checked, result.solver
    braked = cbf_qp.CbfQpClarabel(SPEC, settings={"max_iter": 0}).solve(*args)
    assert braked.braked and not braked.command_checked
    # rows beyond the slots were not checked: not marked
    dropped = CbfQpFastPath(SPEC).solve([0.4, 0.3], 0.0, [0.5] * 5, [[-1.0, 0.0]] * 5)
    assert dropped.ok and dropped.n_dropped == 1 and not dropped.command_checked
    assert not CbfQpResult(status="optimal", u=np.zeros(2), slack=0.0, active=False, solve_time=0.0, solver="x",
                           barrier_values=np.zeros(0), cbf_margins=np.zeros(0)).command_checked


def test_fast_path_results_are_frozen_and_not_overwritten_by_later_solves():
    fast = CbfQpFastPath(SPEC)
    rng = np.random.default_rng(3)
    first = fast.solve([0.4, 0.3], 0.2, [0.01, -0.02], [[-1.0, 0.0], [-0.6, -0.8]])
    kept = (first.u.copy(), first.cbf_margins.copy(), first.barrier_values.copy(), first.slack)
    for _ in range(20):  # same row count: the same preallocated workspace is reused
        angles = rng.uniform(-math.pi, math.pi, size=2)
        fast.solve(rng.uniform(-1, 1, size=2), float(rng.uniform(-3, 3)), rng.uniform(-0.1, 0.3, size=2),
                   np.column_stack([np.cos(angles), np.sin(angles)]))
    np.testing.assert_array_equal(first.u, kept[0])
    np.testing.assert_array_equal(first.cbf_margins, kept[1])
    np.testing.assert_array_equal(first.barrier_values, kept[2])
    assert first.slack == kept[3]
    assert not (first.u.flags.writeable or first.cbf_margins.flags.writeable or first.barrier_values.flags.writeable)
    assert set(vars(first)) == {f.name for f in dataclasses.fields(cbf_qp.CbfQpResult)}
    with pytest.raises(dataclasses.FrozenInstanceError):
        first.slack = 1.0  # type: ignore[misc]
    # the caller's arrays are neither kept nor changed
    h, grad = np.array([0.01, -0.02]), np.array([[-1.0, 0.0], [-0.6, -0.8]])
    result = fast.solve(np.array([0.4, 0.3]), 0.2, h, grad)
    assert not np.shares_memory(result.barrier_values, h)
    np.testing.assert_array_equal(h, [0.01, -0.02])


def test_fast_path_result_equals_one_built_by_the_dataclass():
    """The result filled from a field template is the frozen dataclass with its fields in declaration order."""
    for args in ((np.array([0.4, 0.3]), 0.2, np.array([0.01, -0.02]), np.array([[-1.0, 0.0], [-0.6, -0.8]])),
                 _IDLE, _BINDING, ([0.4, 0.3], 0.0, [0.5] * 5, [[-1.0, 0.0]] * 5)):  # idle, binding, rows dropped
        result = CbfQpFastPath(SPEC).solve(*args)
        assert type(result) is CbfQpResult and dataclasses.replace(result) == result
        assert list(vars(result)) == [f.name for f in dataclasses.fields(CbfQpResult)]
        assert result.command_checked == (result.n_dropped == 0)


_SHAPE_INSTANCE = (np.array([0.4, 0.3]), 0.2, np.array([0.01, -0.02]), np.array([[-1.0, 0.0], [-0.6, -0.8]]))


@pytest.mark.parametrize("binding_first", [False, True])
def test_fast_path_gives_the_same_answer_for_any_input_types(binding_first):
    """float64 arrays and a float heading are used as they are, anything else is converted: same answer."""
    u_nom, psi, h, grad = _SHAPE_INSTANCE
    variants = [(u_nom, psi, h, grad), (u_nom.tolist(), psi, h.tolist(), grad.tolist()),
                (tuple(np.float64(x) for x in u_nom), np.float64(psi), h, grad),
                (u_nom, np.array(psi), h, grad), (u_nom, psi, h.reshape(2, 1)[:, 0], np.asfortranarray(grad))]
    results = []
    for args in variants:
        fast = CbfQpFastPath(SPEC)
        fast.solve(*(_BINDING if binding_first else _IDLE))
        results.append(fast.solve(*args))
    for result in results[1:]:
        assert result.solver == results[0].solver == "DAQP" and result.command_checked
        np.testing.assert_array_equal(result.u, results[0].u)
        np.testing.assert_array_equal(result.cbf_margins, results[0].cbf_margins)
        np.testing.assert_array_equal(result.barrier_values, results[0].barrier_values)


@pytest.mark.parametrize(
    ("index", "value", "what"),
    [(0, np.zeros(3), "u_nom"), (0, np.zeros((2, 1)), "u_nom"), (0, np.zeros((1, 2)), "u_nom"),
     (2, np.zeros((2, 1)), "h"), (2, np.zeros(()), "h"), (3, np.zeros((2, 3)), "grad_h"),
     (3, np.zeros((3, 2)), "grad_h"), (3, np.zeros(4), "grad_h"), (3, np.zeros(()), "grad_h"),
     (0, np.array([0.1, math.inf]), "u_nom"), (1, math.nan, "psi"), (2, np.array([0.1, math.nan]), "h"),
     (3, np.array([[-1.0, 0.0], [math.inf, 0.0]]), "grad_h")],
)
def test_float64_array_inputs_of_a_wrong_shape_or_not_finite_raise(index, value, what):
    """The float64-array inputs skip np.asarray, not the shape and finiteness checks."""
    args = list(_SHAPE_INSTANCE)
    args[index] = value
    for first in (_IDLE, _BINDING):
        fast = CbfQpFastPath(SPEC)
        fast.solve(*first)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # inf · 0 in the rows: the input is what is bad
            with pytest.raises(CbfQpInputError, match=what):
                fast.solve(*args)


def _lying_daqp_answers(commands):
    """A stand-in for ``daqp.solve`` that claims an optimum (exit flag 1, zero multipliers) for each command
    in turn."""
    answers = iter(commands)

    def solve(H, f, A, bupper, blower, sense, **settings):
        return np.array(next(answers), dtype=float), 0.0, 1, {"iterations": 1, "nodes": 1, "lam": np.zeros(len(bupper))}

    return solve


def _command_on_an_edge(kind: str, e: float, t: float, extra_row: bool):
    """``(u_nom, psi, h, grad, command)``: a command ``e`` (in units of τ = residual_tolerance) past one edge of
    the command check (``kind``: an input bound, a barrier row, braking's objective) and well inside the others;
    ``t`` in [-1, 1] moves it along the edge; ``extra_row`` adds a row with ``b > 0`` that the command meets
    (braking's objective then includes ρ s₀, which the zero-slack form of the check does not see)."""
    tau = SPEC.residual_tolerance
    psi, h, grad = 0.0, [1.0], [[1.0, 0.0]]  # J(0) = diag(1, d): the row v >= -alpha h = -2, slack here
    if extra_row:
        h, grad = [1.0, -0.02], [[1.0, 0.0], [1.0, 0.0]]  # v >= 0.04: b > 0, met by every command below
    if kind == "v_bound":
        u_nom, command = [3.0, 0.5 * t], [SPEC.v_max + e * tau, 0.5 * t]
    elif kind == "omega_bound":
        u_nom, command = [0.5, 4.0 * math.copysign(1.0, t)], [0.5, math.copysign(SPEC.omega_max + e * tau, t)]
    elif kind == "row":  # v >= 0.3 (alpha h = -0.3)
        h, grad = [*h, -0.15], [*grad, [1.0, 0.0]]
        u_nom, command = [0.9, t], [0.3 - e * tau, t]
    else:  # braking's objective: J(u) = (u - u_nom)^T W (u - u_nom) on the ellipse J = J(0)(1 + e tau (1 + 1/J(0)))
        u_nom = [0.6, 0.5]
        w = SPEC.weights
        brake = float(np.dot(w, np.square(u_nom)))
        scale = math.sqrt(1.0 + e * tau * (1.0 + 1.0 / brake))
        theta = math.pi * (1.0 + 0.25 * t)  # towards the origin: v stays within the bounds and above 0.04
        command = (np.array(u_nom) + math.sqrt(brake) * scale * np.array([math.cos(theta), math.sin(theta)])
                   / np.sqrt(w)).tolist()
    return np.array(u_nom), psi, np.array(h), np.array(grad), command


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(["v_bound", "omega_bound", "row", "brake"]), st.floats(-3.0, 3.0), st.floats(-1.0, 1.0),
       st.booleans())
def test_fast_path_applies_a_daqp_answer_exactly_when_the_command_check_passes_it(kind, e, t, extra_row):
    """Whatever DAQP claims, its answer is applied (solver DAQP, ``command_checked``) if and only if
    :func:`command_violation` passes it on the same rows; else the fast path falls back to Clarabel.

    The commands lie within a few τ of one edge of the check, where the fast path's zero-slack form of the
    check and the full check must agree."""
    u_nom, psi, h, grad, command = _command_on_an_edge(kind, e, t, extra_row)
    rows = assemble_rows(SPEC, u_nom, psi, h, grad)
    n = rows.n_used
    violation = cbf_qp.command_violation(SPEC, rows.A[:n], rows.b[:n], u_nom, np.array(command), 0.0)
    hypothesis.event(f"{kind}: {'rejected' if violation else 'applied'}")
    fast = CbfQpFastPath(SPEC)
    fast.solve(*_BINDING)  # DAQP answers first now
    original = cbf_qp.daqp.solve
    cbf_qp.daqp.solve = _lying_daqp_answers([command])
    try:
        result = fast.solve(u_nom, psi, h, grad)
    finally:
        cbf_qp.daqp.solve = original
    if violation:
        assert result.solver != "DAQP" and "rejected" in result.reason, (violation, result.reason)
    else:
        assert result.solver == "DAQP" and result.command_checked and result.ok, result.reason
        np.testing.assert_array_equal(result.u, command)


@pytest.mark.parametrize("command", [[math.nan, 0.0], [0.1, math.inf], [-math.inf, 0.0], [1e308, 1e308]])
def test_fast_path_never_applies_a_non_finite_or_huge_daqp_answer(command):
    fast = CbfQpFastPath(SPEC)
    fast.solve(*_BINDING)
    original = cbf_qp.daqp.solve
    cbf_qp.daqp.solve = _lying_daqp_answers([command])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # overflow in the lying answer's margins
            result = fast.solve(*_BINDING)
    finally:
        cbf_qp.daqp.solve = original
    assert result.solver != "DAQP" and "rejected" in result.reason


# --------------------------------------------------------------------------- closed-loop safety


def _unicycle_flow(state: np.ndarray, u: np.ndarray, t: float) -> np.ndarray:
    """Exact unicycle motion for time t under constant (v, ω)."""
    x, y, psi = state
    v, w = u
    if abs(w) < 1e-12:
        return np.array([x + v * t * math.cos(psi), y + v * t * math.sin(psi), psi])
    return np.array([x + v / w * (math.sin(psi + w * t) - math.sin(psi)),
                     y - v / w * (math.cos(psi + w * t) - math.cos(psi)), psi + w * t])


def _simulate(spec, centres, radii, robot_radius, margin, start, nominal, solve, steps, dt=0.02):
    """Filter a nominal policy each step (``solve=None``: apply it unfiltered).

    Returns (min robot-disk clearance over the continuous motion, min h(p) over the steps, last state).
    """
    state = np.array(start, float)
    min_clearance, min_h = math.inf, math.inf
    d = spec.lookahead
    for k in range(steps):
        p = state[:2] + d * np.array([math.cos(state[2]), math.sin(state[2])])
        offsets = p - centres
        dist = np.linalg.norm(offsets, axis=1)
        h = dist - radii - (robot_radius + margin)  # analytic signed distance to each circle
        min_h = min(min_h, float(h.min()))
        u_nom = nominal(state, k)
        if solve is None:
            u = np.asarray(u_nom, float)
        else:
            result = solve(u_nom, state[2], h, offsets / dist[:, None])
            assert result.ok and np.all(np.isfinite(result.u))
            u = result.u
        for fraction in np.linspace(0.2, 1.0, 5):  # check the continuous arc, not just samples
            mid = _unicycle_flow(state, u, fraction * dt)
            clearance = np.linalg.norm(mid[:2] - centres, axis=1) - radii - robot_radius
            min_clearance = min(min_clearance, float(clearance.min()))
        state = _unicycle_flow(state, u, dt)
    return min_clearance, min_h, state


@pytest.mark.parametrize(("offset", "path"), [(0.0, "fast"), (0.0, "cvxpy"), (0.05, "fast"), (-0.2, "fast")])
def test_robot_driven_at_an_obstacle_never_touches_it(offset, path):
    spec = CbfQpSpec(n_slots=2, v_max=0.5, omega_max=2.0, lookahead=0.1, alpha=2.0, slack_penalty=1e4)
    robot_radius, margin = 0.2, 0.1 + 0.02  # margin covers the look-ahead offset d = 0.1
    centres, radii = np.array([[2.0, offset]]), np.array([0.3])
    goal = np.array([4.0, 0.0])

    def go_to_goal(state, _k):
        error = goal - state[:2]
        turn = math.atan2(error[1], error[0]) - state[2]
        turn = math.atan2(math.sin(turn), math.cos(turn))
        return np.clip([np.linalg.norm(error), 2.0 * turn], [-0.5, -2.0], [0.5, 2.0])

    filt = CbfQpFilter(spec)
    unfiltered = _simulate(spec, centres, radii, robot_radius, margin, (0, 0, 0), go_to_goal, None, 400)
    assert unfiltered[0] < -0.2  # the nominal policy alone would drive through the obstacle
    solve = filt.solve_fast if path == "fast" else filt.solve
    clearance, min_h, _ = _simulate(spec, centres, radii, robot_radius, margin, (0, 0, 0), go_to_goal,
                                    solve, 400)
    assert clearance >= 0.0
    assert min_h >= -1e-3  # forward invariance of {h ≥ 0} up to the time discretisation
    assert min_h <= 0.02  # the filter let the robot come right up to the barrier


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_obstacle_field_with_wandering_nominal_stays_clear(seed):
    rng = np.random.default_rng(seed)
    spec = CbfQpSpec(n_slots=6, v_max=0.6, omega_max=1.5, lookahead=0.08, alpha=3.0, slack_penalty=1e4)
    robot_radius, margin = 0.15, 0.08 + 0.02
    centres = rng.uniform(-2.0, 2.0, size=(6, 2))
    radii = rng.uniform(0.15, 0.4, size=6)
    start = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
    start_p = start[:2] + spec.lookahead * np.array([math.cos(start[2]), math.sin(start[2])])
    keep = np.linalg.norm(centres - start_p, axis=1) - radii - robot_radius - margin > 0.1
    centres, radii = centres[keep], radii[keep]
    turn_rates = rng.uniform(-1.0, 1.0, size=600)

    def wander(_state, k):
        return np.array([0.6, turn_rates[k]])

    clearance, min_h, _ = _simulate(spec, centres, radii, robot_radius, margin, start, wander,
                                    CbfQpFastPath(spec).solve, 600)
    assert clearance >= 0.0
    assert min_h >= -1e-3


@settings(max_examples=40, deadline=None)
@given(filter_instances(max_barriers=SPEC12.n_slots), st.lists(st.floats(0.01, 1.0), min_size=12, max_size=12))
def test_rows_at_several_lookahead_points_are_exact(instance, offsets):
    """Each row at its own look-ahead point ``x + d_j e`` (a carried object's barriers beside the
    robot's): the fast path against the reference built with each row's own ``J(ψ, d_j)``."""
    u_nom, psi, h, grad = instance
    u_nom = u_nom * [0.5, 1.0]
    d = np.asarray(offsets[: len(h)])
    A = np.array([g @ _jacobian(psi, dj) for g, dj in zip(grad, d, strict=True)]).reshape(-1, 2)
    reference = active_set_reference(SPEC12, A, -SPEC12.alpha * h, u_nom)
    result = _fast12().solve(u_nom, psi, h, grad, offsets=d)
    assert result.status == "optimal", result.reason
    np.testing.assert_allclose(result.u, reference[:2], atol=EXACT_ATOL)
    assert result.slack == pytest.approx(reference[2], abs=EXACT_ATOL)
    plain = _filter12().solve(u_nom, psi, h, grad, offsets=d) if len(h) else None
    if plain is not None and plain.status == "optimal":
        np.testing.assert_allclose(plain.u, reference[:2], atol=DEGENERATE_ATOL)
