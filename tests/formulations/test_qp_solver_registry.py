"""One registry owns the safety filter's QP backend names (rip_opt.formulations.qp_solvers).

The parameter table, the reactive controller's filter factory and the registry must agree: every name
the parameters accept builds a filter, and the same name means the same backend wherever it is used.
"""

from __future__ import annotations

import pytest

from rip_opt.errors import ParameterError
from rip_opt.formulations import qp_solvers
from rip_opt.formulations.cbf_qp import CbfQpClarabel, CbfQpFastPath, CbfQpFilter, CbfQpSpec
from rip_opt.params.controller import ControllerParams
from rip_opt.reactive.controller import _default_factory

SPEC = CbfQpSpec(n_slots=3, v_max=0.5, omega_max=1.0, lookahead=0.1, alpha=1.0, slack_penalty=1e3)
CLASSES = {"CbfQpFastPath": CbfQpFastPath, "CbfQpClarabel": CbfQpClarabel, "CbfQpFilter": CbfQpFilter}


def _spellings() -> list[str]:
    names = qp_solvers.available_solvers()
    bare = [n[len(qp_solvers.CVXPY_PREFIX):] for n in names if n.startswith(qp_solvers.CVXPY_PREFIX)]
    return sorted({*names, *(n.lower() for n in names), *bare, *(b.lower() for b in bare),
                   *(b.capitalize() for b in bare)})


@pytest.mark.parametrize("name", _spellings())
def test_every_name_the_parameters_accept_builds_the_same_backend(name: str) -> None:
    ControllerParams(qp_solver=name)  # accepted
    backend = qp_solvers.check_solver_name(name)
    from_registry = qp_solvers.make_filter(SPEC, name)
    from_controller = _default_factory(name)(SPEC)
    assert type(from_registry) is type(from_controller) is CLASSES[backend.filter_class]
    expected_cvxpy = qp_solvers.cvxpy_solver_of(name)
    if expected_cvxpy is None:
        assert name.upper() in qp_solvers.BUILTIN_BACKENDS
    else:
        assert from_registry.solver == from_controller.solver == expected_cvxpy  # type: ignore[union-attr]


def test_the_case_rule_and_the_meaning_of_clarabel() -> None:
    assert qp_solvers.canonical_solver_name(" daqp ") == "DAQP"
    assert qp_solvers.canonical_solver_name("clarabel") == "CLARABEL"
    assert qp_solvers.canonical_solver_name("cvxpy:clarabel") == "CVXPY:CLARABEL"
    assert qp_solvers.canonical_solver_name("osqp") == "CVXPY:OSQP"
    assert isinstance(qp_solvers.make_filter(SPEC, "CLARABEL"), CbfQpClarabel)  # Clarabel called directly
    through_cvxpy = qp_solvers.make_filter(SPEC, "cvxpy:Clarabel")
    assert isinstance(through_cvxpy, CbfQpFilter) and through_cvxpy.solver == "CLARABEL"
    assert isinstance(qp_solvers.make_filter(SPEC, "daqp"), CbfQpFastPath)


@pytest.mark.parametrize("name", ["NO_SUCH_SOLVER", "cvxpy:", "", "  ", 3, "SCIPY"])
def test_names_refused_by_the_registry_are_refused_by_parameters_and_factory(name: object) -> None:
    if name == "SCIPY" and "SCIPY" not in __import__("cvxpy").installed_solvers():
        pytest.skip("cvxpy's SCIPY interface (installed but QP-incapable) is not installed")
    with pytest.raises(qp_solvers.QpSolverNameError):
        qp_solvers.check_solver_name(name)
    with pytest.raises(ParameterError, match="qp_solver"):
        ControllerParams(qp_solver=name)  # type: ignore[arg-type]
    with pytest.raises(qp_solvers.QpSolverNameError):
        qp_solvers.make_filter(SPEC, name)  # type: ignore[arg-type]


def test_lowercase_cvxpy_names_are_accepted() -> None:
    """``qp_solver = "osqp"`` used to be refused while ``"OSQP"`` passed."""
    if "CVXPY:OSQP" not in qp_solvers.available_solvers():
        pytest.skip("OSQP is not installed")
    assert ControllerParams(qp_solver="osqp").qp_solver == "osqp"
