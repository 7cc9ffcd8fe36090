"""``adaptsamp report | plot | animate`` end to end, and their bad input (exit 2, one line)."""

import subprocess
import sys

import pytest
from PIL import Image

from adaptsamp.cli import main
from adaptsamp.report import style
from adaptsamp.report.maps import RUN_SIZE_IN


def run_ids(study_dir):
    return sorted(p.stem for p in (study_dir / "runs").glob("*.parquet"))


@pytest.mark.slow
def test_report_prints_the_path_of_report_html(study_dir, tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["report", str(study_dir), "--out", str(out), "--quiet", "--at", "6"]) == 0
    printed = capsys.readouterr()
    assert printed.out.strip() == str(out / "report.html")
    assert printed.err == ""  # a complete study: nothing to warn about
    assert (out / "maps_DVP.png").is_file()


@pytest.mark.slow
def test_report_shows_a_progress_bar_unless_quiet(study_dir, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "report", str(study_dir), "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "report: 100%" in proc.stderr and "12/12" in proc.stderr


@pytest.mark.slow
def test_plot_a_run_by_id_prefix_and_by_file(study_dir, tmp_path, capsys, monkeypatch):
    run_id = run_ids(study_dir)[0]
    out = tmp_path / "one.png"
    assert main(["plot", run_id[:8], "--study", str(study_dir), "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    with Image.open(out) as png:
        assert png.size == style.pixel_size(*RUN_SIZE_IN)
    monkeypatch.chdir(tmp_path)
    assert main(["plot", str(study_dir / "runs" / f"{run_id}.parquet"), "--at", "3"]) == 0
    assert (tmp_path / f"{run_id}.png").is_file()
    svg = tmp_path / "one.svg"
    assert main(["plot", run_id, "--study", str(study_dir), "--out", str(svg)]) == 0
    assert "</svg>" in svg.read_text()


def test_animate_writes_a_gif_and_says_how_many_frames(study_dir, tmp_path, capsys):
    run_id = run_ids(study_dir)[1]
    out = tmp_path / "run.gif"
    assert (
        main(["animate", run_id, "--study", str(study_dir), "--out", str(out), "--every", "5"]) == 0
    )
    printed = capsys.readouterr().out.strip()
    with Image.open(out) as gif:
        assert printed == f"{out} ({gif.n_frames} frames)"


def bad_cases(study_dir, n2_dir, tmp_path):
    run_id = run_ids(study_dir)[0]
    afile = tmp_path / "afile.txt"
    afile.write_text("x")
    empty = tmp_path / "empty"
    empty.mkdir()
    s = str(study_dir)
    return {
        "report of no study": (["report", str(empty)], "no manifest.json here"),
        "report of a missing dir": (["report", str(tmp_path / "nope")], "no such directory"),
        "report into a file": (["report", s, "--out", str(afile)], "is a file"),
        "labels count": (["report", s, str(n2_dir), "--labels", "a"], "--labels: 1 labels for 2"),
        "at zero": (["report", s, "--at", "0"], "--at: must be >= 1"),
        "at not a number": (["report", s, "--at", "x"], "--at: expected a whole number"),
        "source nan": (["report", s, "--source", "nan", "1"], "--source: must be a finite number"),
        "source unknown": (["report", s, "--source", "1", "1"], "--source: small has no run"),
        "trial negative": (["report", s, "--trial", "-1"], "--trial: must be >= 0"),
        "trial unknown": (["report", s, "--trial", "9"], "--trial: small has no trial 9"),
        "unknown run id": (
            ["plot", "ffffffffffff", "--study", s],
            "run 'ffffffffffff': no such run",
        ),
        # A prefix too short is refused with the runs it matches listed, a line each
        # (tests/cli/test_basics.py).
        "no such run file": (["plot", str(tmp_path / "x.parquet")], "no such run file"),
        "plot into a text file": (
            ["plot", run_id, "--study", s, "--out", str(tmp_path / "x.txt")],
            "must end with .png or .svg",
        ),
        "animate without gif": (
            ["animate", run_id, "--study", s, "--out", str(tmp_path / "x.png")],
            "must end with .gif",
        ),
        "every zero": (
            ["animate", run_id, "--study", s, "--out", str(tmp_path / "x.gif"), "--every", "0"],
            "--every: must be >= 1",
        ),
        "fps inf": (
            ["animate", run_id, "--study", s, "--out", str(tmp_path / "x.gif"), "--fps", "inf"],
            "--fps: must be a finite number",
        ),
        "animate without out": (["animate", run_id, "--study", s], "--out"),
    }


def test_bad_input_exits_2_with_one_line_and_writes_nothing(study_dir, n2_dir, tmp_path, capsys):
    for name, (args, message) in bad_cases(study_dir, n2_dir, tmp_path).items():
        assert main([*args, "--quiet"] if args[0] == "report" else args) == 2, name
        printed = capsys.readouterr()
        lines = printed.err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("adaptsamp: error: "), (name, lines)
        assert message in lines[0], (name, lines[0])
        assert printed.out == "", name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile.txt", "empty"]
    assert not list(study_dir.glob(".report*"))


@pytest.mark.slow
def test_bad_input_in_a_fresh_process_has_no_traceback(study_dir, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "plot", "0123456789abcdef", "--study", str(study_dir)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("adaptsamp: error: run '0123456789abcdef': no such run")
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("value", ["0", "-1", "1.5", "nan", "true", "'2'"])
def test_record_maps_every_must_be_a_positive_whole_number(tmp_path, value, capsys):
    import yaml

    from tests.conftest import report_study_config

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(report_study_config(["RW"])))
    assert main(["validate", str(path), "--set", f"record.maps_every={value}"]) == 2
    assert capsys.readouterr().err.startswith("adaptsamp: error: record.maps_every:")
