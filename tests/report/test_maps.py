"""Map figures: the images are the maps files, the paths the run files, the cells Shapely's."""

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import shapely
import torch
from PIL import Image

from adaptsamp.partition import voronoi_cells
from adaptsamp.report import run_figure, style
from adaptsamp.report.maps import RUN_SIZE_IN, Shown, scenario_size


def maps_file(study_dir, run_id):
    table = pq.read_table(study_dir / "maps" / f"{run_id}.parquet").to_pydict()
    return table["sample"], np.array(table["mean"]), np.array(table["variance"])


def images(ax):
    return [im.get_array() for im in ax.get_images()]


def drawn(ax, gid):
    """The lines of ``ax`` whose gid starts with ``gid`` (see ``maps.draw_run``)."""
    return [line for line in ax.lines if (line.get_gid() or "").startswith(gid)]


def xy(line):
    return np.column_stack([line.get_xdata(), line.get_ydata()])


@pytest.fixture(scope="module")
def dvp_run(study):
    return study.run(study.representative("DVP", "MaxVar"))


def test_run_figure_shows_the_final_maps_of_the_maps_file(study, study_dir, dvp_run):
    fig = run_figure(dvp_run)
    truth_ax, mean_ax, var_ax = fig.axes[:3]
    samples, mean, variance = maps_file(study_dir, dvp_run.run_id)
    run_rows = pd.read_parquet(study_dir / "runs" / f"{dvp_run.run_id}.parquet")
    assert samples[-1] == run_rows["sample"].iloc[-1]
    ny, nx = 15, 10  # the study's candidate grid: y outer, x inner
    np.testing.assert_array_equal(images(mean_ax)[0], mean[-1].reshape(ny, nx))
    np.testing.assert_array_equal(images(var_ax)[0], variance[-1].reshape(ny, nx))
    # The truth is the noise-free Wi-Fi field of the run's source (4, 7) on the candidates.
    gx, gy = np.meshgrid(np.arange(10.0), np.arange(15.0))
    distance = np.maximum(np.hypot(gx - 4, gy - 7), 1.0)
    wavelength = 299_792_458.0 / 2.4e9
    expected = 20 + 20 * np.log10(wavelength / (4 * np.pi)) - 30 * np.log(distance)
    np.testing.assert_allclose(images(truth_ax)[0], expected, rtol=1e-12)
    # Shared colour scale for truth and mean; a logarithmic one for the variance.
    assert truth_ax.get_images()[0].norm.vmin == mean_ax.get_images()[0].norm.vmin
    assert type(var_ax.get_images()[0].norm).__name__ == "LogNorm"
    assert mean_ax.get_aspect() == 1.0 and mean_ax.get_xlim() == (0.0, 9.0)
    labels = [ax.get_ylabel() for ax in fig.axes[3:]]  # the colour bars
    assert any("dBm" in label and "\u00b2" not in label for label in labels)
    assert any("dBm\u00b2" in label for label in labels)


def test_paths_are_the_robots_samples_from_their_starts(study_dir, dvp_run):
    fig = run_figure(dvp_run)
    rows = pd.read_parquet(study_dir / "runs" / f"{dvp_run.run_id}.parquet")
    for robot, start in enumerate([(3, 2), (3, 10), (7, 7)]):
        own = rows.loc[rows["robot"] == robot, ["x", "y"]].to_numpy()
        (path,) = drawn(fig.axes[1], f"path{robot}")
        np.testing.assert_array_equal(xy(path), np.vstack([start, own]))
        (samples,) = drawn(fig.axes[1], f"samples{robot}")
        np.testing.assert_array_equal(xy(samples), own)
        (begin,) = drawn(fig.axes[1], f"start{robot}")
        (end,) = drawn(fig.axes[1], f"end{robot}")
        np.testing.assert_array_equal(xy(begin), [start])
        np.testing.assert_array_equal(xy(end), own[-1:])
    assert len(drawn(fig.axes[1], "source")) == 1


def test_dvp_cells_are_the_voronoi_cells_of_the_team_at_the_last_request(study_dir, dvp_run):
    rows = pd.read_parquet(study_dir / "runs" / f"{dvp_run.run_id}.parquet")
    last = rows.iloc[-1]
    team = torch.tensor(np.column_stack([last["team_x"], last["team_y"]]))
    expected = voronoi_cells(team, torch.tensor([[0.0, 0.0], [9.0, 14.0]]))
    cells = dvp_run.scene.cells(dvp_run.team_at(int(last["sample"])))
    assert len(cells) == 3
    for a, b in zip(cells, expected, strict=True):
        assert a.symmetric_difference(b).area < 1e-9
    fig = run_figure(dvp_run)
    boundaries = drawn(fig.axes[1], "cell")
    assert boundaries  # the boundaries between the cells, not the workspace's edge
    for line in boundaries:
        points = shapely.MultiPoint(xy(line))
        assert any(cell.boundary.distance(points) < 1e-9 for cell in expected)
        inside = (xy(line)[:, 0] > 1e-9) & (xy(line)[:, 0] < 9 - 1e-9)
        assert inside.any()


def test_at_draws_the_run_up_to_that_sample(study_dir, dvp_run):
    at = 8
    shown = Shown.of(dvp_run, at)
    assert shown.sample == at and shown.map_sample == at
    fig = run_figure(dvp_run, at)
    samples, mean, _ = maps_file(study_dir, dvp_run.run_id)
    np.testing.assert_array_equal(images(fig.axes[1])[0], mean[samples.index(at)].reshape(15, 10))
    points = sum(len(line.get_xdata()) for line in drawn(fig.axes[1], "samples"))
    assert points == at  # the three robots' samples up to `at`
    assert f"sample {at}" in fig.get_suptitle()
    beyond = Shown.of(dvp_run, 10_000)
    assert beyond.sample == dvp_run.rows["sample"].iloc[-1]


def test_scenario_figure_shows_one_run_per_variant_on_shared_scales(report, study):
    from adaptsamp.report.maps import scenario_figure

    runs = [study.run(study.representative("FVP", v)) for v in study.variants]
    fig = scenario_figure(study, "FVP", runs)
    panels = [ax for ax in fig.axes if ax.get_images()]
    assert len(panels) == 1 + 2 * len(runs)  # truth, then a mean and a variance per variant
    means = [ax.get_images()[0] for ax in panels[1:] if ax.get_images()[0].cmap.name == "viridis"]
    assert len(means) == len(runs)
    for image, run in zip(means, runs, strict=True):
        np.testing.assert_array_equal(image.get_array(), run.maps.mean[-1].reshape(15, 10))
        assert image.norm.vmin == panels[0].get_images()[0].norm.vmin
    # Every variant's run is of the same cell: first source, first trial.
    assert {(r.entry.source, r.entry.trial) for r in runs} == {((4.0, 7.0), 0)}
    with Image.open(report.out / "maps_FVP.png") as png:
        assert png.size == style.pixel_size(*scenario_size(len(runs), runs[0].scene))


def test_one_run_png_has_the_stated_size(tmp_path, dvp_run):
    path = tmp_path / "run.png"
    style.save(run_figure(dvp_run), path)
    with Image.open(path) as png:
        assert png.format == "PNG" and png.size == style.pixel_size(*RUN_SIZE_IN)
