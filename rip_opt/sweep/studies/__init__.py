"""The benchmark studies, one module per study, each with its trial kinds, plan and report.

=============  ==========================================  =====================================
study          module                                      thin script / command
=============  ==========================================  =====================================
``cbf-qp``     :mod:`rip_opt.sweep.studies.cbf_qp`         benchmarks/bench_cbf_qp.py
``refine``     :mod:`rip_opt.sweep.studies.refine`         benchmarks/bench_refine.py
``planner``    :mod:`rip_opt.sweep.studies.planner`        benchmarks/bench_planner.py
``ltl``        :mod:`rip_opt.sweep.studies.ltl`            benchmarks/bench_ltl.py
``missions``   :mod:`rip_opt.sweep.studies.missions`       benchmarks/bench_missions.py
``soundness``  :mod:`rip_opt.sweep.studies.soundness`      benchmarks/bench_soundness.py
=============  ==========================================  =====================================

Every study runs as ``rip-opt bench <study>`` and as ``python benchmarks/bench_<study>.py`` through
the same path (:func:`rip_opt.sweep.suites.run_suite`), writing ``sweep_<study>[_quick].csv`` and
``.md``.  A new measurement of a study is a new trial kind or config group in that study's module
(its owner's file); a new study is a new module here with a :data:`STUDY`, listed in
:data:`STUDIES` below, plus a thin ``benchmarks/bench_<name>.py``.

Imports point one way: ``suites → engine → studies → studies._base → trial``; a study module never
imports the engine or the runner.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from rip_opt.sweep.errors import SweepError
from rip_opt.sweep.studies import cbf_qp, ltl, missions, planner, refine, soundness
from rip_opt.sweep.studies._base import Study, StudyOption, StudyPlan, StudyReport, StudySettings
from rip_opt.sweep.trial import TrialFunction

STUDIES: Mapping[str, Study] = MappingProxyType(
    {s.name: s for s in (cbf_qp.STUDY, refine.STUDY, planner.STUDY, ltl.STUDY, missions.STUDY, soundness.STUDY)})
"""Read-only registry of the studies by name."""


def _kinds() -> Mapping[str, TrialFunction]:
    kinds: dict[str, TrialFunction] = {}
    for study in STUDIES.values():
        for kind, function in study.kinds.items():
            if kind in kinds:
                raise SweepError(f"trial kind {kind!r} is defined by two studies")
            kinds[kind] = function
    return MappingProxyType(kinds)


TRIAL_KINDS: Mapping[str, TrialFunction] = _kinds()
"""Read-only registry of every study's trial kinds (``kind -> function(params, seed) -> Measured``)."""

__all__ = ["STUDIES", "TRIAL_KINDS", "Study", "StudyOption", "StudyPlan", "StudyReport", "StudySettings"]
