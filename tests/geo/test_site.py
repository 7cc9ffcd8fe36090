"""Sites from GeoJSON and boxes: what is refused, the candidates, the config's workspace."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import torch

from adaptsamp import Session
from adaptsamp.config.errors import ConfigError
from adaptsamp.config.loading import parse_study
from adaptsamp.geo import GeoWorkspace, SiteError, bbox_site, read_site, session_geojson
from tests.geo.sites import HOLE, SQUARE, config, polygon, write_site


def test_a_feature_file_is_read_and_its_hole_is_no_go(tmp_path):
    site = read_site(write_site(tmp_path / "site.geojson"))
    assert len(site.polygon.interiors) == 1
    workspace = GeoWorkspace.of(site, 10.0)
    cand = workspace.candidates()
    inside_hole = site.frame.to_local(
        np.array([HOLE[0][1] + 0.0005]), np.array([HOLE[0][0] + 0.0005])
    )
    centre = torch.tensor([[float(inside_hole[0][0]), float(inside_hole[1][0])]])
    assert not bool(workspace.contains(centre)[0])
    assert bool(workspace.contains(cand).all())
    # Every candidate is in the polygon and outside the hole; the grid points left out are not.
    grid = super(GeoWorkspace, workspace).candidates()
    kept = site.covers(grid[:, 0].numpy(), grid[:, 1].numpy())
    assert len(cand) == int(kept.sum()) < len(grid)
    assert 0 < site.polygon.area / ((site.x[1] - site.x[0]) * (site.y[1] - site.y[0])) < 1


def test_a_box_is_a_rectangle_in_metres():
    site = bbox_site([8.54, 47.37, 8.546, 47.374])
    width, height = site.x[1] - site.x[0], site.y[1] - site.y[0]
    assert 440 < width < 460 and 440 < height < 450
    assert site.source == {"bbox": [8.54, 47.37, 8.546, 47.374]}


BAD = [
    ({"type": "Point", "coordinates": [8.5, 47.3]}, "not a polygon: a GeoJSON 'Point'"),
    (
        {"type": "MultiPolygon", "coordinates": [[SQUARE]]},
        "not a polygon: a GeoJSON 'MultiPolygon'",
    ),
    (
        {"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": polygon()}] * 2},
        "a FeatureCollection of 2 features",
    ),
    (
        {
            "type": "Polygon",
            "coordinates": [
                [[8.54, 47.37], [8.546, 47.374], [8.546, 47.37], [8.54, 47.374], [8.54, 47.37]]
            ],
        },
        "the polygon crosses itself near latitude 47.37",
    ),
    (
        {
            "type": "Polygon",
            "coordinates": [
                [[179.99, 0.0], [-179.99, 0.0], [-179.99, 0.01], [179.99, 0.01], [179.99, 0.0]]
            ],
        },
        "across the antimeridian",
    ),
    (
        {"type": "Polygon", "coordinates": [[[8.54, 47.37], [8.54, float("nan")], [8.55, 47.38]]]},
        "nan is not a finite number",
    ),
    (
        {"type": "Polygon", "coordinates": [[[47.37, 98.54], [47.38, 98.54], [47.38, 98.55]]]},
        "GeoJSON puts the longitude first",
    ),
    (
        {"type": "Polygon", "coordinates": [[[8.54, 47.37], [8.55, 47.37], [8.54, 47.37]]]},
        "fewer than 3 distinct positions",
    ),
    (
        {
            "type": "Polygon",
            "coordinates": [
                SQUARE,
                [[8.55, 47.38], [8.551, 47.38], [8.551, 47.381], [8.55, 47.38]],
            ],
        },
        "a hole lies outside the boundary",
    ),
    (
        {"type": "Polygon", "coordinates": [[[0, 0], [2, 0], [2, 2], [0, 2], [0, 0]]]},
        "more than the 100 km a local frame is made for",
    ),
]


@pytest.mark.parametrize("geojson, message", BAD, ids=[m for _, m in BAD])
def test_a_bad_site_is_refused_in_one_line(geojson, message):
    with pytest.raises(SiteError, match=message.replace("(", r"\(")) as err:
        read_site(geojson)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    "bbox, message",
    [
        ([179, 0, -179, 1], "across the antimeridian"),
        ([8.5, 47.4, 8.6, 47.3], "south .* must be less than north"),
        ([8.5, 47.3, float("inf"), 47.4], "inf is not a finite number"),
        ([8.5, 47.3, 8.6], r"must be \[west, south, east, north\]"),
        ([8.5, 95, 8.6, 96], "is not a latitude"),
    ],
)
def test_a_bad_box_is_refused(bbox, message):
    with pytest.raises(SiteError, match=message):
        bbox_site(bbox)


def test_a_file_that_is_not_geojson_names_the_file(tmp_path):
    bad = tmp_path / "bad.geojson"
    bad.write_text('{"type": "Polygon", ')
    with pytest.raises(SiteError, match="bad.geojson: not a GeoJSON file"):
        read_site(bad)
    with pytest.raises(SiteError, match="no such file"):
        read_site(tmp_path / "none.geojson")


def test_the_config_takes_a_site_and_names_its_key_when_refused(tmp_path):
    path = write_site(tmp_path / "site.geojson")
    study = parse_study(config(path))
    grid = study.workspace.grid()
    assert isinstance(grid, GeoWorkspace)
    assert (study.workspace.x, study.workspace.y) == (grid.site.x, grid.site.y)
    # The resolved config holds the geometry, and reads back the same.
    dumped = study.model_dump(mode="json")["workspace"]
    assert dumped["site"]["type"] == "Polygon" and "bbox" not in dumped
    again = parse_study({**config(path), "workspace": dumped})
    assert len(again.workspace.grid().candidates()) == len(grid.candidates())
    cases = [
        ({"site": {"type": "Point", "coordinates": [1, 2]}}, "workspace.site: not a polygon"),
        ({"site": str(path), "bbox": [8.54, 47.37, 8.546, 47.374]}, "workspace.bbox: give"),
        ({"site": str(path), "x": [0, 5]}, "workspace.x: a site's x is its extent"),
        ({"bbox": [179, 0, -179, 1]}, "workspace.bbox: west .* antimeridian"),
    ]
    for workspace, message in cases:
        cfg = config(path)
        cfg["workspace"] = {**workspace, "spacing": 25}
        with pytest.raises(ConfigError, match=message) as err:
            parse_study(cfg)
        assert len(err.value.messages) == 1
    # A start in the hole is outside the workspace.
    cfg = config(path)
    x, y = _hole_centre(grid)
    cfg["scenarios"]["RW"]["team"]["starts"] = [[x, y]]
    with pytest.raises(
        ConfigError, match=r"scenarios.RW.team.starts\[0\]: .* outside the workspace"
    ):
        parse_study(cfg)


def _hole_centre(workspace: GeoWorkspace) -> tuple[float, float]:
    c = workspace.site.polygon.interiors[0].centroid
    return float(c.x), float(c.y)


def test_a_session_on_a_site_asks_inside_it_and_exports_lat_lon(tmp_path):
    session = Session.from_config(config(polygon()))
    hole = session.workspace.site.polygon.interiors[0]
    for i in range(8):
        target = session.ask(0)
        assert bool(session.workspace.contains(target[None])[0])
        session.tell(0, float(target[0]), float(target[1]), -50.0 - i)
    x, y = _hole_centre(session.workspace)
    from adaptsamp.engine import SessionError

    with pytest.raises(SessionError, match="outside the workspace"):
        session.tell(0, x, y, -50.0)
    data = session_geojson(session)
    kinds = [f["properties"]["kind"] for f in data["features"]]
    assert kinds.count("sample") == 8 and kinds.count("path") == 1 and kinds[0] == "site"
    site = data["features"][0]["geometry"]["coordinates"]
    assert np.allclose(site[0][0], SQUARE[0], atol=1e-9) and len(site) == 2
    first = next(f for f in data["features"] if f["properties"]["kind"] == "sample")
    lon, lat = first["geometry"]["coordinates"]
    px, py = session.workspace.site.frame.to_local(lat, lon)
    told = session.points()[0].tolist()
    assert abs(float(px) - told[0]) < 1e-3 and abs(float(py) - told[1]) < 1e-3
    assert hole is not None


def test_a_team_exports_its_cells_clipped_to_the_site():
    cfg = config(polygon(holes=False))
    cfg["sweep"]["scenarios"] = ["DVP"]
    cfg["scenarios"] = {"DVP": {"team": {"starts": [[-150, -150], [150, -150], [0, 150]]}}}
    session = Session.from_config(cfg)
    for robot in range(3):
        t = session.ask(robot)
        session.tell(robot, float(t[0]), float(t[1]), -50.0)
    cells = [f for f in session_geojson(session)["features"] if f["properties"]["kind"] == "cell"]
    assert sorted({c["properties"]["robot"] for c in cells}) == [0, 1, 2]
    for cell in cells:
        for lon, lat in cell["geometry"]["coordinates"][0]:
            assert 8.540 - 1e-9 <= lon <= 8.546 + 1e-9 and 47.370 - 1e-9 <= lat <= 47.374 + 1e-9


@pytest.mark.slow
def test_validate_on_the_command_line_exits_2_naming_the_key(tmp_path):
    import yaml

    cfg = config({"type": "LineString", "coordinates": [[8.54, 47.37], [8.55, 47.38]]})
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(cfg))
    result = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "validate", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        "adaptsamp: error: workspace.site: not a polygon: a GeoJSON 'LineString'; a site is one "
        "Polygon (its holes the no-go areas)"
    ]
    assert "Traceback" not in result.stderr
    json.dumps(cfg)


@pytest.mark.slow
def test_a_simulated_run_on_a_site_and_its_geojson(tmp_path):
    import yaml

    cfg = config(polygon())
    cfg["sweep"]["sources"] = [[-100, 100]]
    cfg["scenarios"]["RW"]["team"]["battery_s"] = 200
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(cfg))
    out = tmp_path / "study"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "adaptsamp",
            "run",
            str(path),
            "--out",
            str(out),
            "--executor",
            "serial",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    (run_file,) = (out / "runs").glob("*.parquet")
    geo = tmp_path / "run.geojson"
    result = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "geojson", str(run_file), "--out", str(geo)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    import pandas as pd

    table = pd.read_parquet(run_file)
    features = json.loads(geo.read_text())["features"]
    samples = [f for f in features if f["properties"]["kind"] == "sample"]
    assert len(samples) == len(table) >= 3
    frame = read_site(polygon()).frame
    for feature, row in zip(samples, table.sort_values("time_s").itertuples(), strict=True):
        lon, lat = feature["geometry"]["coordinates"]
        x, y = frame.to_local(lat, lon)
        assert abs(float(x) - row.x) < 1e-3 and abs(float(y) - row.y) < 1e-3
    # A run file outside a study directory: one line naming it.
    stray = tmp_path / "stray.parquet"
    stray.write_bytes(run_file.read_bytes())
    bad = subprocess.run(
        [sys.executable, "-m", "adaptsamp", "geojson", str(stray), "--out", str(geo)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and "not a run file of a study directory" in bad.stderr
