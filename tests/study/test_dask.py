"""A real Dask cluster runs a study to the process pool's very run files."""

import pytest

from adaptsamp import load_results
from adaptsamp.cli import main
from tests.optional import needs_module
from tests.study.conftest import (
    assert_same_bytes,
    assert_same_runs,
    reference_config,
    run_files,
    write_yaml,
)


@pytest.fixture(scope="module")
def scheduler():
    """The address of a local cluster: two worker processes of one thread each."""
    distributed = needs_module("distributed", "pip install adaptsamp[dask]")
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        yield cluster.scheduler_address


@pytest.mark.slow
def test_dask_cluster_gives_the_process_pools_run_files(scheduler, reference, tmp_path, capsys):
    path = write_yaml(tmp_path / "study.yaml", reference_config())
    out = tmp_path / "out"
    args = ["run", str(path), "--out", str(out), "--executor", "dask", "--scheduler", scheduler]
    assert main([*args, "--quiet"]) == 0, capsys.readouterr().err
    assert_same_runs(run_files(out), run_files(reference.out))
    assert_same_bytes(out, reference.out)  # bit-identical files, as --jobs 1 and 2 give
    assert (out / "summary.csv").read_text() == (reference.out / "summary.csv").read_text()
    assert (out / "localization.csv").read_text() == (
        reference.out / "localization.csv"
    ).read_text()
    workers = {r.worker for r in load_results(out).manifest.runs}
    assert len(workers) == 2  # both cluster workers ran some


@pytest.mark.slow
def test_a_study_resumed_on_the_cluster_keeps_its_done_runs(scheduler, reference, tmp_path):
    cfg = reference_config()
    out = tmp_path / "out"
    args = ["--out", str(out), "--executor", "dask", "--scheduler", scheduler, "--quiet"]
    cfg["sweep"]["sources"] = [[4, 7]]  # half the study first
    assert main(["run", str(write_yaml(tmp_path / "half.yaml", cfg)), *args]) == 0
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    assert len(before) == 2 * 12  # a table and its record each
    assert main(["run", str(write_yaml(tmp_path / "all.yaml", reference_config())), *args]) == 0
    after = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    assert all(after[name] == mtime for name, mtime in before.items())
    assert_same_runs(run_files(out), run_files(reference.out))
