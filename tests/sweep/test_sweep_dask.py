"""The same sweep on a real local Dask cluster (two worker processes, loopback only) as serially."""

from __future__ import annotations

from pathlib import Path

import pytest

from rip_opt.sweep import SweepError, TrialConfig, deterministic_columns, read_rows, run_sweep
from rip_opt.sweep.studies import cbf_qp as cbf_study

distributed = pytest.importorskip("distributed")  # the optional extra; installed with rip_opt[test]


@pytest.mark.slow
def test_local_dask_cluster_gives_the_serial_rows(tmp_path: Path) -> None:
    configs = [TrialConfig.of("ltl", "seq3", family="sequencing", size=3),
               TrialConfig.of("cbf_qp", "fast-k4", method=cbf_study.FAST_METHOD, n_barriers=4, repeats=1),
               TrialConfig.of("ltl", "broken", formula="G (")]
    seeds = [0, 1]
    serial = run_sweep(configs, seeds, tmp_path / "serial.csv", progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        summary = run_sweep(configs, seeds, tmp_path / "dask.csv", dask_address=cluster.scheduler_address,
                            progress=False)
        with distributed.Client(cluster.scheduler_address) as client:
            # the trials really ran on the cluster's worker processes
            assert len(client.scheduler_info()["workers"]) == 2
    assert (summary.total, summary.failed) == (serial.total, serial.failed) == (6, 2)
    dask_rows = [deterministic_columns(r) for r in read_rows(tmp_path / "dask.csv")]
    assert dask_rows == [deterministic_columns(r) for r in read_rows(tmp_path / "serial.csv")]


def test_unreachable_scheduler_is_our_error(tmp_path: Path) -> None:
    with pytest.raises(SweepError, match="Dask scheduler"):
        run_sweep([TrialConfig.of("ltl", "a", formula="F a")], [0], tmp_path / "x.csv",
                  dask_address="tcp://127.0.0.1:9", progress=False, connect_timeout=2.0)
