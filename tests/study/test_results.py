"""Results read back from a study directory: what is summarised, and a read-only study."""

import sys

import pytest

from adaptsamp import load_results, run_study
from adaptsamp.study import ConfigError
from tests.conftest import small_study
from tests.study.conftest import in_mount, needs_mount


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("results") / "out"
    cfg = small_study(["HT", "RW"], ["MaxMean", "baseline"], battery=20.0)
    assert run_study(cfg, out, executor="serial", progress=False).ok
    return out


def test_load_results_reads_every_done_run(study_dir):
    results = load_results(study_dir)
    assert results.ok and not results.bad_files and not results.pending
    assert results.steps["run_id"].nunique() == 4 and results.summary["runs"].sum() == 4


def test_load_results_without_a_study(tmp_path):
    with pytest.raises(ConfigError, match="no manifest.json here"):
        load_results(tmp_path)


@pytest.mark.slow
@needs_mount
def test_a_read_only_study_is_read_but_summarize_cannot_write_it(study_dir, tmp_path):
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    read = "from adaptsamp import load_results; import sys; print(load_results(sys.argv[1]).ok)"
    script = f"""cp -a {study_dir} {mnt}/out
rm {mnt}/out/summary.csv
# then
{sys.executable} -c '{read}' {mnt}/out > {tmp_path}/read.out
{sys.executable} -m adaptsamp summarize {mnt}/out > {tmp_path}/out 2> {tmp_path}/err \\
    || echo "$?" > {tmp_path}/rc
ls -A {mnt}/out > {tmp_path}/ls
"""
    res = in_mount(mnt, script, read_only=True)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "read.out").read_text().strip() == "True"
    assert (tmp_path / "rc").read_text().strip() == "2"
    (line,) = (tmp_path / "err").read_text().strip().splitlines()
    assert line == f"adaptsamp: error: {mnt}/out/summary.csv: cannot write (Read-only file system)"
    assert "summary.csv" not in (tmp_path / "ls").read_text().split()
