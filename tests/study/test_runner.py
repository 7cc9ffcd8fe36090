"""Running a study: the same run files whatever the pool, resuming, the manifest, the API."""

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

import adaptsamp
from adaptsamp.cli import main
from adaptsamp.config.errors import StudyWarning
from adaptsamp.study import ConfigError, StudyConfig, expand, load_results, parse_study
from adaptsamp.study.manifest import ManifestWriter, new_manifest
from adaptsamp.study.runner import _reconcile
from adaptsamp.study.storage import is_complete, record_path, run_path
from tests.study.conftest import (
    assert_same_bytes,
    assert_same_runs,
    reference_config,
    run_files,
    write_yaml,
)

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def subset_config():
    """Eight runs of the reference study (the same run ids: a run's id is its own spec)."""
    cfg = reference_config()
    cfg["sweep"].update(variants=["MaxMean", "baseline"], sources=[[4, 7]])
    return cfg


def test_jobs_1_and_jobs_2_give_identical_run_files(reference, tmp_path):
    one = adaptsamp.run_study(reference_config(), out=tmp_path, jobs=1, progress=False)
    assert one.ok and len(one.manifest.runs) == 24
    assert_same_runs(run_files(tmp_path), run_files(reference.out))
    assert_same_bytes(tmp_path, reference.out)


def test_the_serial_executor_gives_the_pools_run_files(reference, tmp_path):
    results = adaptsamp.run_study(subset_config(), tmp_path, executor="serial", progress=False)
    files = run_files(tmp_path)
    assert len(files) == 8 and results.ok
    assert_same_runs(files, {k: v for k, v in run_files(reference.out).items() if k in files})
    assert_same_bytes(tmp_path, reference.out, only=set(files))


def test_a_rerun_skips_every_complete_run(reference, tmp_path):
    out = tmp_path / "study"
    shutil.copytree(reference.out, out)
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    again = adaptsamp.run_study(reference_config(), out=out, executor="serial", progress=False)
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()} == before
    # The earlier invocation's account of each run is kept.
    assert [r.model_dump() for r in again.manifest.runs] == [
        r.model_dump() for r in reference.manifest.runs
    ]
    assert again.summary.equals(reference.summary)


def test_resume_reruns_exactly_the_missing_runs_ignoring_leftovers(reference, tmp_path):
    out = tmp_path / "study"
    shutil.copytree(reference.out, out)
    ids = [r.run_id for r in reference.manifest.runs]
    lost, cut = ids[:3], ids[3]
    for run_id in lost:
        path = run_path(out, run_id)
        data = path.read_bytes()
        path.unlink()
    # What a kill can leave behind: a half-written file under its temporary name ...
    (out / "runs" / f".{lost[0]}.parquet.k2j4.tmp").write_bytes(data[: len(data) // 2])
    (out / "runs" / ".manifest.json.zz.tmp").write_text("{")
    # ... and, from a careless copy, a truncated file under a final name.
    final = run_path(out, cut)
    final.write_bytes(final.read_bytes()[:100])
    assert not is_complete(final)
    results = adaptsamp.run_study(reference_config(), out=out, jobs=2, progress=False)
    assert results.ok
    assert not list((out / "runs").glob(".*"))
    assert_same_runs(run_files(out), run_files(reference.out))
    for run_id in [*lost, cut]:
        assert results.manifest.runs[ids.index(run_id)].samples is not None  # ran again


def test_another_study_in_the_same_directory_is_refused(reference, tmp_path):
    out = tmp_path / "study"
    shutil.copytree(reference.out, out)
    manifest = (out / "manifest.json").read_text()
    with pytest.raises(ConfigError, match=r"^--out .*: holds another study \('small'; 24 of"):
        adaptsamp.run_study(reference_config(), out=out, overrides=["seed=8"], progress=False)
    assert (out / "manifest.json").read_text() == manifest


def test_a_study_extended_with_more_trials_reuses_its_runs(reference, tmp_path):
    out = tmp_path / "study"
    shutil.copytree(reference.out, out)
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    results = adaptsamp.run_study(
        reference_config(), out=out, jobs=2, overrides=["sweep.trials=2"], progress=False
    )
    assert results.ok and len(results.manifest.runs) == 48
    after = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    assert len(after) == 2 * 48  # a table and its record each
    assert all(after[name] == mtime for name, mtime in before.items())
    assert (results.summary["runs"] == 4).all()  # 2 sources x 2 trials
    # Dropping runs from a study in place is refused: its tables would be lost.
    with pytest.raises(ConfigError, match="32 of its 48 runs are not in this one"):
        adaptsamp.run_study(subset_config(), out=out, overrides=["sweep.trials=2"])


def test_the_manifest_records_config_versions_and_every_run(reference):
    data = json.loads((reference.out / "manifest.json").read_text())
    study = parse_study(reference_config())
    assert StudyConfig.model_validate(data["config"]) == study
    assert data["config"] == study.model_dump(mode="json")
    assert {"python", "adaptsamp", "torch", "botorch", "gpytorch", "pandas"} <= set(
        data["versions"]
    )
    assert data["counts"] == {"total": 24, "done": 24, "failed": 0, "pending": 0}
    assert data["invocation"] == {"executor": "process", "jobs": 2, "scheduler": None}
    specs = expand(study)
    assert [r["run_id"] for r in data["runs"]] == [s.run_id for s in specs]
    files = run_files(reference.out)
    for run, spec in zip(data["runs"], specs, strict=True):
        assert (run["scenario"], run["variant"], run["seed"]) == (
            spec.scenario,
            spec.variant.title,
            spec.seed,
        )
        assert run["status"] == "done" and run["error"] is None
        assert run["samples"] == len(files[run["run_id"]])
        assert run["seconds"] > 0 and run["max_rss_mb"] > 50
    # Two pool workers ran them, not this process.
    assert len({r["worker"] for r in data["runs"]}) == 2


def test_run_study_from_a_yaml_path_and_load_results_agree(reference, tmp_path):
    path = write_yaml(tmp_path / "study.yaml", subset_config())
    results = adaptsamp.run_study(path, out=tmp_path / "out", jobs=2, progress=False)
    loaded = adaptsamp.load_results(tmp_path / "out")
    assert loaded.steps.equals(results.steps) and loaded.summary.equals(results.summary)
    assert loaded.localization.equals(results.localization)
    assert list(results.summary["variant"].unique()) == ["MaxMean", "baseline"]
    assert set(results.localization.columns) >= {"checkpoint", "accuracy_pct"}
    assert results.steps["run_id"].nunique() == 8


def test_load_results_of_a_directory_without_a_study(tmp_path):
    with pytest.raises(ConfigError, match="no manifest.json here"):
        load_results(tmp_path)


def test_runs_done_elsewhere_without_a_visible_file_are_not_taken_as_done(tmp_path):
    # What a Dask worker writing to its own local disk would leave: "done", no file here.
    study = parse_study(subset_config())
    specs = expand(study)
    writer = ManifestWriter(tmp_path / "manifest.json", new_manifest(study, specs, None, {}))
    for entry in writer.manifest.runs:
        entry.status = "done"
    _reconcile(tmp_path, writer)
    assert writer.manifest.counts["pending"] == 8
    assert all("every worker shares?" in r.error for r in writer.manifest.runs)


@pytest.mark.slow
def test_the_quick_preset_end_to_end_through_the_cli(tmp_path):
    from tests.study.conftest import cli

    out = tmp_path / "quick"
    res = cli("run", str(CONFIGS / "quick.yaml"), "--out", str(out), "--jobs", "2", "--quiet")
    assert res.returncode == 0, res.stderr
    results = load_results(out)
    assert results.ok and len(run_files(out)) == 28
    assert len(results.summary) == 28 and len(results.localization) == 28 * 7


def test_a_resumed_study_warns_when_package_versions_changed(reference, tmp_path, capsys):
    from adaptsamp.cli import main

    out = tmp_path / "study"
    shutil.copytree(reference.out, out)
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["versions"]["torch"] = "0.0.1"
    (out / "manifest.json").write_text(json.dumps(manifest))
    path = write_yaml(tmp_path / "study.yaml", reference_config())
    assert main(["run", str(path), "--out", str(out), "--executor", "serial", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "adaptsamp: warning: --out" in err and "torch 0.0.1 -> " in err, err


# The output directory: files checked against their records --------------------------
def damage(path, how, other=None):
    data = path.read_bytes()
    if how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif how == "overwritten in part":  # 400 bytes amid the data pages; the footer intact
        footer = int.from_bytes(data[-8:-4], "little") + 8
        middle = (len(data) - footer) // 2
        path.write_bytes(data[:middle] + bytes(400) + data[middle + 400 :])
        assert data[-footer:] == path.read_bytes()[-footer:]
    elif how == "another run's file":
        path.write_bytes(other.read_bytes())


DAMAGES = ["truncated", "overwritten in part", "another run's file"]
#: What each is found to be.
WHY = {
    "truncated": r"not a whole Parquet file \(truncated\?\)",
    "overwritten in part": r"its checksum differs from its record's \(overwritten in part\?\)",
    "another run's file": r"holds the table of another run \([0-9a-f]{16}\)",
}


@pytest.mark.parametrize("record", ["with its record", "record lost too"])
def test_damaged_run_files_are_named_and_run_again(reference, tmp_path, record):
    out = tmp_path / "study"
    shutil.copytree(reference.out, out)
    ids = [r.run_id for r in reference.manifest.runs]
    for run_id, how in zip(ids, DAMAGES, strict=False):
        damage(run_path(out, run_id), how, other=run_path(out, ids[-1]))
        if record == "record lost too":
            record_path(out, run_id).unlink()
    (out / "manifest.json").unlink()  # the worst case: nothing else to compare with
    with pytest.warns(StudyWarning) as caught:
        results = adaptsamp.run_study(reference_config(), out=out, jobs=2, progress=False)
    said = [str(w.message) for w in caught]
    assert any(m.startswith(f"--out {out}: no manifest.json; rebuilding it from ") for m in said)
    for run_id in ids[:3]:
        assert any(m.startswith(f"{run_path(out, run_id)}: ") for m in said), said
        assert all(m.endswith("; running it again") for m in said if "parquet" in m)
    assert results.ok
    assert_same_runs(run_files(out), run_files(reference.out))
    assert_same_bytes(out, reference.out)


@pytest.mark.parametrize("how", DAMAGES)
def test_load_results_and_summarize_leave_a_damaged_file_out_and_name_it(
    reference, tmp_path, how, capsys
):
    out = tmp_path / "study"
    shutil.copytree(reference.out, out)
    ids = [r.run_id for r in reference.manifest.runs]
    damage(run_path(out, ids[0]), how, other=run_path(out, ids[1]))
    with pytest.warns(StudyWarning, match=f"{ids[0]}.parquet: {WHY[how]}; left out of the tables"):
        results = load_results(out)
    assert list(results.bad_files) == [ids[0]]
    assert [r.run_id for r in results.pending] == [ids[0]] and not results.ok
    assert ids[0] not in set(results.steps["run_id"])
    assert results.summary["runs"].sum() == 23
    assert main(["summarize", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"adaptsamp: warning: {run_path(out, ids[0])}: " in err
    assert "1 of 24 runs have no good run file" in err and "Traceback" not in err
    assert pd.read_csv(out / "summary.csv")["runs"].sum() == 23


def test_a_deleted_manifest_is_rebuilt_from_the_run_files(reference, tmp_path):
    out = tmp_path / "study"
    shutil.copytree(reference.out, out)
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    (out / "manifest.json").unlink()
    (out / ".manifest.json.k3j.tmp").write_text("{")  # a write a kill cut short
    with pytest.warns(StudyWarning, match="no manifest.json; rebuilding it from 24 run files"):
        results = adaptsamp.run_study(reference_config(), out, executor="serial", progress=False)
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()} == before
    rebuilt = json.loads((out / "manifest.json").read_text())
    original = reference.manifest
    assert rebuilt["created"] == original.created and rebuilt["rebuilt"] is not None
    keep = ("run_id", "status", "samples", "seconds", "worker", "max_rss_mb", "sha256")
    assert [{k: r[k] for k in keep} for r in rebuilt["runs"]] == [
        {k: getattr(r, k) for k in keep} for r in original.runs
    ]
    assert results.summary.equals(reference.summary)
    assert not list(out.glob(".*.tmp"))


def test_run_files_of_another_study_without_a_manifest_are_refused(reference, tmp_path):
    out = tmp_path / "study"
    shutil.copytree(reference.out, out)
    (out / "manifest.json").unlink()
    with pytest.raises(ConfigError, match="holds 24 run files of another study"):
        adaptsamp.run_study(reference_config(), out=out, overrides=["seed=8"], progress=False)


def test_runs_of_no_samples_are_kept_in_the_tables(tmp_path):
    cfg = subset_config()
    cfg["sweep"]["scenarios"] = ["HT", "FVP"]
    cfg["scenarios"]["FVP"]["team"]["sample_time_s"] = 1e6  # no measurement ever fits
    results = adaptsamp.run_study(cfg, out=tmp_path, executor="serial", progress=False)
    assert results.ok
    fvp = results.summary[results.summary["scenario"] == "FVP"]
    assert fvp["runs"].tolist() == [1, 1] and (fvp["samples_mean"] == 0).all()
    assert (fvp["distance_mean"] == 0).all() and fvp["rmse_mean"].isna().all()
    loc = results.localization[results.localization["scenario"] == "FVP"]
    assert (loc["runs"] == 1).all() and (loc["accuracy_pct"] == 0).all()
    assert (loc.loc[loc["checkpoint"] == "10", "ended_before"] == 1).all()
    empty = [r for r in results.manifest.runs if r.scenario == "FVP"]
    assert [r.samples for r in empty] == [0, 0]
    for r in empty:  # a file of no rows, with the run's columns
        frame = pd.read_parquet(run_path(tmp_path, r.run_id))
        assert len(frame) == 0 and "rmse" in frame.columns
    assert pd.read_csv(tmp_path / "summary.csv")["scenario"].tolist().count("FVP") == 2


@pytest.mark.parametrize("garbage", [b"\x00garbage{", b'{"version": 1, "runs": [', b""])
def test_a_garbage_manifest_is_set_aside_and_rebuilt_from_the_run_files(
    reference, tmp_path, garbage
):
    out = tmp_path / "study"
    shutil.copytree(reference.out, out)
    (out / "manifest.json").write_bytes(garbage)
    with pytest.warns(StudyWarning, match="unreadable, kept aside as manifest.json.bad-"):
        results = adaptsamp.run_study(reference_config(), out, executor="serial", progress=False)
    (aside,) = out.glob("manifest.json.bad-*")
    assert aside.read_bytes() == garbage
    rebuilt = json.loads((out / "manifest.json").read_text())
    assert rebuilt["created"] == reference.manifest.created
    assert results.summary.equals(reference.summary)


def test_a_symlinked_runs_directory_is_refused_and_its_target_untouched(tmp_path):
    out, elsewhere = tmp_path / "study", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (elsewhere / ".precious.tmp").write_text("mine")
    (elsewhere / ".run.parquet.ab12.tmp").write_text("also mine")
    (out / "runs").symlink_to(elsewhere)
    code = main(["run", str(write_yaml(tmp_path / "s.yaml", subset_config())), "--out", str(out)])
    assert code == 2
    assert sorted(p.name for p in elsewhere.iterdir()) == [".precious.tmp", ".run.parquet.ab12.tmp"]
    assert not (out / "manifest.json").exists()
