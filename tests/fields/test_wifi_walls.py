"""Wi-Fi behind walls: the path loss less each wall crossed, and its refusals."""

import pytest
import torch

from adaptsamp.cli import main
from adaptsamp.fields import FIELDS, WiFiPathLoss, WiFiWalls

BOUNDS = torch.tensor([[0.0, 0.0], [9.0, 14.0]], dtype=torch.float64)
WALLS = [
    {"from": [6.0, 0.0], "to": [6.0, 14.0], "loss_db": 5.0},
    {"from": [8.0, 0.0], "to": [8.0, 14.0], "loss_db": 7.0},
    {"from": [0.0, 10.0], "to": [9.0, 10.0], "loss_db": 3.0},
]
QUICK = "configs/quick.yaml"


def test_walls_attenuate_exactly_by_the_walls_crossed():
    walls = WiFiWalls(BOUNDS, source=(4.0, 7.0), walls=WALLS)
    free = WiFiPathLoss(BOUNDS, source=(4.0, 7.0))
    X = torch.tensor(
        [[5.0, 7.0], [7.0, 7.0], [8.5, 7.0], [4.0, 12.0], [8.5, 13.0], [4.0, 7.0]],
        dtype=torch.float64,
    )
    # Crossed: none; the first; both vertical; the horizontal; all three; none.
    expected_count = torch.tensor([0, 1, 2, 1, 3, 0])
    expected_loss = torch.tensor([0.0, 5.0, 12.0, 3.0, 15.0, 0.0], dtype=torch.float64)
    assert torch.equal(walls.walls_crossed(X), expected_count)
    assert torch.equal(walls.wall_loss(X), expected_loss)
    assert torch.equal(walls.evaluate_true(X), free.evaluate_true(X) - expected_loss)


def test_equal_walls_take_their_loss_times_the_count():
    same = [{**w, "loss_db": 4.0} for w in WALLS]
    field = WiFiWalls(BOUNDS, source=(4.0, 7.0), walls=same)
    free = WiFiPathLoss(BOUNDS, source=(4.0, 7.0))
    g = torch.Generator().manual_seed(0)
    X = torch.rand(400, 2, generator=g, dtype=torch.float64) * (BOUNDS[1] - BOUNDS[0])
    crossed = field.walls_crossed(X).to(torch.float64)
    assert set(crossed.tolist()) == {0.0, 1.0, 2.0, 3.0}
    assert torch.equal(field.evaluate_true(X), free.evaluate_true(X) - 4.0 * crossed)


def test_no_walls_is_the_wifi_field_and_shapes_are_kept():
    field = FIELDS.build({"name": "wifi_walls", "source": [1.0, 2.0]}, bounds=BOUNDS)
    free = FIELDS.build({"name": "wifi", "source": [1.0, 2.0]}, bounds=BOUNDS)
    X = torch.rand(3, 5, 2, dtype=torch.float64) * 9
    assert field.evaluate_true(X).shape == (3, 5)
    assert torch.equal(field.evaluate_true(X), free.evaluate_true(X))
    walled = WiFiWalls(BOUNDS, source=(4.0, 7.0), walls=WALLS)
    assert walled.evaluate_true(X).shape == (3, 5)
    assert walled.evaluate_true(X[0, 0]).shape == ()
    torch.testing.assert_close(walled.sources, torch.tensor([[4.0, 7.0]], dtype=torch.float64))


@pytest.mark.parametrize(
    "walls,expected",
    [
        (
            "[{from: [1, .nan], to: [2, 2], loss_db: 5}]",
            "field.walls[0].from[1]: must be a finite number, got .nan",
        ),
        (
            "[{from: [1, 1], to: [2, 1], loss_db: .nan}]",
            "field.walls[0].loss_db: must be a finite number, got .nan",
        ),
        ("[{from: [1, 1], to: [2, 1], loss_db: -1}]", "field.walls[0].loss_db: must be >= 0"),
        ("[{from: [1, 1], to: [2, 1]}]", "field.walls[0].loss_db: required, but missing"),
        ("[{from: [1, 1], to: [2, 1], loss_db: 3, z: 2}]", "field.walls[0].z: unknown key"),
        (
            "[{from: [1, 1], to: [2, 1], loss_db: 3}, {from: [1, 1], to: [20, 2], loss_db: 5}]",
            "field (wifi_walls): walls[1].to: [20.0, 2.0] is outside the workspace",
        ),
        (
            "[{from: [1, 1], to: [1, 1], loss_db: 5}]",
            "field (wifi_walls): walls[0]: from and to are the same point (a wall of zero length)",
        ),
        (
            "[{from: [4, 1], to: [4, 9], loss_db: 3}]",
            "field (wifi_walls): walls[0]: passes through the source [4.0, 7.0]",
        ),
    ],
)
def test_a_bad_wall_exits_2_naming_its_key(walls, expected, tmp_path, capsys):
    out = tmp_path / "out"
    override = f"field={{name: wifi_walls, walls: {walls}}}"
    assert main(["run", QUICK, "--set", override, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()
