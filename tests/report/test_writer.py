"""The report directory: its files, written whole; incomplete studies; comparisons; bad input."""

import json
import os

import pytest

from adaptsamp import run_study
from adaptsamp.fields import FIELDS, WiFiPathLoss
from adaptsamp.report import MapSelection, write_report
from adaptsamp.report.writer import HTML
from adaptsamp.study import ConfigError
from tests.conftest import small_study
from tests.report.test_pages import parse


class FailingWiFi(WiFiPathLoss):
    """Wi-Fi whose sensor raises at measurement ``fail_at`` of a run."""

    def __init__(self, bounds, source, fail_at: int = 4):
        super().__init__(bounds, source)
        self.fail_at, self.measured = fail_at, 0

    def forward(self, X, generator=None):
        self.measured += 1
        if self.measured >= self.fail_at:
            raise RuntimeError(f"sensor failure at measurement {self.measured}")
        return super().forward(X, generator)


@pytest.fixture(scope="module")
def failing_field():
    """``report_failing_wifi`` registered for this module's tests only."""
    FIELDS.add("report_failing_wifi", FailingWiFi)
    yield "report_failing_wifi"
    FIELDS.remove("report_failing_wifi")


FILES = {
    *(f"metrics_{s}.{ext}" for s in ("HT", "RW", "FVP", "DVP") for ext in ("png", "svg")),
    *(f"maps_{s}.png" for s in ("HT", "RW", "FVP", "DVP")),
    "localization.png",
    "sources.png",
    "report.html",
    "report.md",
}


def test_report_directory_holds_every_file(report, study_dir):
    assert report.out == study_dir / "report"
    assert {p.name for p in report.out.iterdir()} == FILES
    assert sorted(report.files) == sorted(report.out / name for name in FILES)


@pytest.mark.slow
def test_a_new_report_replaces_the_old_one_whole(study_dir, tmp_path):
    out = tmp_path / "rep"
    write_report([study_dir], out=out, progress=False)
    (out / "stale.txt").write_text("from before")
    first = (out / HTML).stat().st_mtime_ns
    again = write_report([study_dir], out=out, selection=MapSelection(trial=1), progress=False)
    assert {p.name for p in again.out.iterdir()} == FILES  # the old directory is gone whole
    assert (out / HTML).stat().st_mtime_ns >= first
    assert [p.name for p in tmp_path.iterdir()] == ["rep"]  # no temporary directory left


@pytest.fixture(scope="module")
def failing_dir(tmp_path_factory, failing_field):
    """HT runs complete, RW runs fail (their sensor raises), in this process."""
    cfg = small_study(["HT", "RW"], ["MaxVar", "baseline"], battery=30.0)
    cfg["scenarios"]["RW"]["field"] = {"name": failing_field}
    out = tmp_path_factory.mktemp("failing")
    results = run_study(cfg, out=out, executor="serial", progress=False)
    assert len(results.failed) == 2
    return out


def test_failed_and_missing_runs_are_listed_and_the_rest_reported(failing_dir, capsys):
    from adaptsamp.cli import main

    manifest = json.loads((failing_dir / "manifest.json").read_text())
    lost, kept = [r for r in manifest["runs"] if r["status"] == "done"]
    os.remove(failing_dir / "maps" / f"{lost['run_id']}.parquet")  # no longer complete
    assert main(["report", str(failing_dir), "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert out.strip() == str(failing_dir / "report" / HTML)
    assert "covers 1 of 4 runs; 3 have no complete files" in err
    assert err.count("failed: RuntimeError: sensor failure at measurement 4") == 2
    assert "files missing" in err
    page = parse(failing_dir / "report" / HTML)
    missing = page.tables["missing-small"]["rows"]
    assert sorted(r[5] for r in missing) == ["failed", "failed", "files missing"]
    assert [r[0] for r in missing if r[5] == "files missing"] == [lost["run_id"]]
    summary = page.tables["summary"]["rows"]
    assert [tuple(r[:3]) for r in summary] == [("HT", kept["variant"], "1")]
    assert not (failing_dir / "report" / "maps_RW.png").exists()


@pytest.mark.slow
def test_comparison_shows_both_studies_on_their_shared_scenarios(comparison, study, n2_dir):
    names = {p.name for p in comparison.out.iterdir()}
    assert names == {
        *(f"metrics_{s}.{ext}" for s in ("HT", "RW") for ext in ("png", "svg")),
        *(f"maps_{s}_{label}.png" for s in ("HT", "RW") for label in ("n3", "n2")),
        "localization.png",
        "sources.png",
        "report.html",
        "report.md",
    }
    page = parse(comparison.html)
    rows = page.tables["differences"]["rows"]
    header = page.tables["differences"]["header"]
    pairs = [(s, v) for s, v in study.results.summary[["scenario", "variant"]].to_numpy()]
    assert [tuple(r[:2]) for r in rows] == [p for p in pairs if p[0] in ("HT", "RW")]
    a, b, d = (header.index(f"RMSE (dBm) {k}") for k in ("[n3]", "[n2]", "\u0394"))
    for row in rows:
        assert float(row[d]) == pytest.approx(float(row[b]) - float(row[a]), abs=0.011)
    assert {"summary-n3", "summary-n2", "localization-n3", "sources-n2"} <= set(page.tables)


def test_bad_input_is_refused_before_anything_is_written(study_dir, n2_dir, tmp_path):
    out = tmp_path / "never"
    empty = tmp_path / "empty"
    empty.mkdir()
    bad = {
        "not a study": ([empty], {}, "no manifest.json here"),
        "no such dir": ([tmp_path / "nope"], {}, "no such directory"),
        "three studies": ([study_dir] * 3, {}, "give one study directory, or two"),
        "labels count": ([study_dir, n2_dir], {"labels": ["a"]}, "--labels: 1 labels for 2"),
        "same labels": ([study_dir, n2_dir], {"labels": ["a", "a"]}, "both studies are labelled"),
        "unknown source": ([study_dir], {"selection": MapSelection(source=(1.0, 1.0))}, "--source"),
        "unknown trial": (
            [study_dir],
            {"selection": MapSelection(trial=7)},
            "--trial: small has no",
        ),
        "at zero": ([study_dir], {"selection": MapSelection(at=0)}, "--at: must be a sample >= 1"),
        "nan source": (
            [study_dir],
            {"selection": MapSelection(source=(float("nan"), 1.0))},
            "--source: must be two finite numbers",
        ),
    }
    for name, (dirs, kwargs, message) in bad.items():
        with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
            write_report(dirs, out=out, progress=False, **kwargs)
        assert not out.exists(), name
    afile = tmp_path / "afile"
    afile.write_text("x")
    with pytest.raises(ConfigError, match="is a file"):
        write_report([study_dir], out=afile, progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "empty"]


def test_two_studies_without_a_shared_scenario_cannot_be_compared(n2_dir, tmp_path):
    cfg = small_study(["FVP"], ["MaxVar"], battery=20.0)
    other = tmp_path / "fvp"
    run_study(cfg, out=other, jobs=1, progress=False)
    with pytest.raises(ConfigError, match="no scenario in common .HT, RW vs FVP."):
        write_report([n2_dir, other], progress=False)
    assert not (n2_dir / "compare_small-n2_small").exists()


def test_a_study_without_complete_runs_has_nothing_to_report(tmp_path, failing_field):
    cfg = small_study(["RW"], ["MaxVar"], battery=20.0)
    cfg["scenarios"]["RW"]["field"] = {"name": failing_field}
    run_study(cfg, out=tmp_path / "s", executor="serial", progress=False)
    with pytest.raises(ConfigError, match="none of its 1 runs is complete"):
        write_report([tmp_path / "s"], progress=False)
    assert not (tmp_path / "s" / "report").exists()


def test_runs_written_under_other_ids_are_drawn_from_their_cell(study_dir, tmp_path):
    # An older adaptsamp hashed run ids differently: the run is found by its cell.
    import shutil

    from adaptsamp.report import open_study

    copy = tmp_path / "old"
    shutil.copytree(study_dir, copy, ignore=shutil.ignore_patterns("report", "compare_*"))
    manifest = json.loads((copy / "manifest.json").read_text())
    entry = next(r for r in manifest["runs"] if r["scenario"] == "DVP")
    old, new = entry["run_id"], "0123456789abcdef"
    entry["run_id"] = new
    for folder in ("runs", "maps"):
        os.rename(copy / folder / f"{old}.parquet", copy / folder / f"{new}.parquet")
    (copy / "manifest.json").write_text(json.dumps(manifest))
    study = open_study(copy)
    assert new not in study.specs
    run = study.run(new)
    assert run.spec.run_id == old and run.entry.run_id == new
    assert len(run.scene.cells(run.team_at(1))) == 3
