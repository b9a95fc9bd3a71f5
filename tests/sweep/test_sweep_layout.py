"""The sweep package's layout: imports point one way, every study is registered once, options are checked."""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

import rip_opt.sweep
from rip_opt.sweep import SweepError, TrialConfig
from rip_opt.sweep.studies import STUDIES, TRIAL_KINDS, StudyPlan, StudySettings
from rip_opt.sweep.suites import SUITES, run_suite

SWEEP = Path(rip_opt.sweep.__file__).resolve().parent


def _module_name(path: Path) -> str:
    parts = path.relative_to(SWEEP.parent.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _sweep_module(target: str) -> str | None:
    """``target`` if it names a module or package of rip_opt.sweep (not a name inside one), else None."""
    if not target.startswith("rip_opt.sweep"):
        return None
    path = SWEEP.parent.parent.joinpath(*target.split("."))
    return target if path.with_suffix(".py").exists() or (path / "__init__.py").exists() else None


def _import_graph() -> nx.DiGraph:
    """Module → imported rip_opt.sweep module, read from the source (imports inside functions too)."""
    graph = nx.DiGraph()
    for path in SWEEP.rglob("*.py"):
        name = _module_name(path)
        graph.add_node(name)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets: list[str] = []
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            for module in filter(None, map(_sweep_module, targets)):
                if module != name:
                    graph.add_edge(name, module)
    return graph


def test_sweep_imports_have_no_cycle_and_studies_never_import_the_engine_or_runner() -> None:
    graph = _import_graph()
    inner = graph.subgraph([n for n in graph if n != "rip_opt.sweep"])  # the package __init__ re-exports
    assert nx.is_directed_acyclic_graph(inner), list(nx.simple_cycles(inner))
    studies = [n for n in graph if n.startswith("rip_opt.sweep.studies.")]
    assert {"rip_opt.sweep.studies.refine", "rip_opt.sweep.studies.cbf_qp", "rip_opt.sweep.studies.planner",
            "rip_opt.sweep.studies.ltl", "rip_opt.sweep.studies.missions"} <= set(studies)
    for study in studies:
        reached = nx.descendants(graph, study)
        assert not reached & {"rip_opt.sweep.engine", "rip_opt.sweep.suites", "rip_opt.sweep"}, (study, reached)
    assert "rip_opt.sweep.studies" in nx.descendants(graph, "rip_opt.sweep.engine")
    assert graph.has_edge("rip_opt.sweep.suites", "rip_opt.sweep.engine")


def test_every_study_is_a_suite_with_distinct_trial_kinds() -> None:
    assert set(SUITES) == set(STUDIES) and {"cbf-qp", "refine", "planner", "ltl", "missions"} <= set(SUITES)
    kinds = [kind for study in STUDIES.values() for kind in study.kinds]
    assert len(kinds) == len(set(kinds)) and set(kinds) == set(TRIAL_KINDS)
    for study in STUDIES.values():
        for kind, function in study.kinds.items():
            assert TRIAL_KINDS[kind] is function and function.__module__.startswith("rip_opt.sweep.studies.")


def test_plans_and_settings() -> None:
    a, b = TrialConfig.of("ltl", "x", formula="F a"), TrialConfig.of("ltl", "y", formula="G a")
    plan = StudyPlan.product([a, b], [3, 4], "first") + StudyPlan.product([a], [7], "second")
    assert plan.trials == ((a, 3), (a, 4), (b, 3), (b, 4), (a, 7)) and plan.note == "first second"
    settings = StudySettings(quick=True, seeds=None, first_seed=5, options={"horizons": "10, 20"})
    assert settings.seed_range(2, 9) == (5, 6) and settings.int_list("horizons", (1,)) == (10, 20)
    assert StudySettings(seeds=3).seed_range(2, 9) == (0, 1, 2)
    with pytest.raises(SweepError, match="comma-separated integers"):
        StudySettings(options={"horizons": "ten"}).int_list("horizons", (1,))


def test_the_runner_rejects_unknown_studies_and_options(tmp_path: Path) -> None:
    with pytest.raises(SweepError, match="unknown benchmark suite 'nope'"):
        run_suite("nope", tmp_path)
    with pytest.raises(SweepError, match=r"has no option\(s\) \['bogus'\]"):
        run_suite("refine", tmp_path, quick=True, options={"bogus": 1})
    with pytest.raises(SweepError, match="--families applies to the missions suite only"):
        run_suite("ltl", tmp_path, quick=True, families=["front"])
    assert not list(tmp_path.iterdir())  # nothing written for a rejected run


def test_the_command_line_offers_every_study() -> None:
    from rip_opt.commands.bench import SUITES as CLI_SUITES

    assert CLI_SUITES == SUITES, "rip_opt/commands/bench.py must list every study of rip_opt.sweep.studies"
