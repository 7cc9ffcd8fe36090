"""The fidelity prototypes do what each choice says, and the sweep runs end to end."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pandas as pd
import pytest
import torch

from adaptsamp.models import ModelSettings
from adaptsamp.workspace import Workspace

HERE = Path(__file__).resolve().parents[2] / "benchmarks" / "fidelity"
sys.path.insert(0, str(HERE))

from choices import (  # noqa: E402
    CHOICES,
    LIBGP_LOG_HYPER,
    MeasurementVarianceMap,
    PrototypeMap,
)
from sweep import main  # noqa: E402


def _fed(map_, points: list[tuple[float, float]], value: float = -40.0):
    for i, (x, y) in enumerate(points):
        map_.add(torch.tensor([x, y], dtype=torch.float64), value + 0.3 * (-1) ** i)
        map_.refit()
    return map_


POINTS = [(4.0, 7.0), (5.0, 7.0), (4.0, 8.0), (3.0, 6.0), (5.0, 8.0), (4.0, 7.0)]


def test_measurement_variance_is_field_variance_plus_noise() -> None:
    ws = Workspace()
    m = _fed(MeasurementVarianceMap(ws.bounds, ws.candidates(), ModelSettings()), POINTS)
    f_var = m.predict().variance
    y_var = m.model().posterior(ws.candidates().unsqueeze(-2)).variance.reshape(-1)
    assert torch.allclose(y_var, f_var + m.hyperparameters().noise, rtol=1e-9)


def test_fixed_hyperparameters_stay_fixed_and_zero_mean_reverts_to_0_dbm() -> None:
    ws = Workspace()
    m = PrototypeMap(
        ws.bounds, ws.candidates(), ModelSettings(), units="raw", hyper="fixed", start="libgp"
    )
    _fed(m, POINTS[:1])
    first = m.hyperparameters()
    _fed(m, POINTS)
    hp = m.hyperparameters()
    log_ell, log_sf, log_sn = LIBGP_LOG_HYPER
    assert first == hp
    assert hp.lengthscale == pytest.approx(math.exp(log_ell))
    assert hp.outputscale == pytest.approx(math.exp(2 * log_sf))
    assert hp.noise == pytest.approx(math.exp(2 * log_sn))
    mean = m.predict().mean
    far = (ws.candidates() - torch.tensor([4.0, 7.0])).norm(dim=-1) > 6
    near = (ws.candidates() == torch.tensor([4.0, 7.0])).all(dim=-1)
    assert mean[far].abs().max() < 1.0  # 0 dBm far from data, not the data mean
    assert mean[near].item() < -35.0


def test_learned_constant_mean_reverts_to_the_data_level() -> None:
    ws = Workspace()
    m = _fed(
        PrototypeMap(
            ws.bounds,
            ws.candidates(),
            ModelSettings(use_priors=False),
            units="raw",
            mean="constant",
            hyper="fixed",
            start="libgp",
        ),
        POINTS,
    )
    far = (ws.candidates() - torch.tensor([4.0, 7.0])).norm(dim=-1) > 6
    assert m.predict().mean[far].mean().item() == pytest.approx(-40.0, abs=1.0)


def test_sweep_runs_and_tabulates_every_choice(tmp_path: Path, capsys) -> None:
    team = "{starts: [[4.5, 0]], speed: 3.6, battery_s: 30, sample_time_s: 2.15}"
    names = ["today", "libgp-fixed-y", "not-here"]
    main(
        [
            "--choices", *names, "--trials", "1", "--out", str(tmp_path),
            "--set", "sweep.sources=[[0, 0]]",
            "--set", "sweep.scenarios=[HT, RW]",
            "--set", "sweep.variants=[MaxMean, MaxVar, baseline]",
            "--set", f"scenarios.HT.team={team}",
            "--set", "scenarios.HT.opening={rows: 3, cols: 3}",
            "--set", f"scenarios.RW.team={team}",
        ]
    )  # fmt: skip
    text = (tmp_path / "fidelity.md").read_text()
    assert text == capsys.readouterr().out.rstrip("\n") + "\n"
    header = next(line for line in text.splitlines() if line.startswith("| finding |"))
    assert header.split(" | ")[1:] == [*names[:-1], names[-1] + " |"]
    assert sum(line.startswith("| ") and line[2].isdigit() for line in text.splitlines()) == 9
    fixed = pd.read_parquet(tmp_path / "libgp-fixed-y" / "steps.parquet")
    assert fixed["lengthscale"].nunique() == 1
    here = pd.read_parquet(tmp_path / "not-here" / "steps.parquet")
    for _, run in here[here["phase"] == "adaptive"].groupby("run_id"):
        legs = run[["x", "y"]].diff().abs().sum(axis=1).iloc[1:]
        assert (legs > 0).all()  # never measures twice in a row where it stands
    assert set(CHOICES) >= set(names)
