import pytest
import torch

from adaptsamp.registry import Component
from adaptsamp.scenarios import MOVES, OPENINGS, RandomWalk, Request, Sweep
from adaptsamp.scenarios.openings import sweep_waypoints
from adaptsamp.workspace import Workspace

D = torch.float64


def request(ws, position, generator, in_region=None):
    C = ws.candidates()
    region = in_region or ws.contains
    return Request(torch.as_tensor(position, dtype=D), region, region(C), C, generator)


def test_sweep_has_36_points_in_boustrophedon_order(workspace):
    pts = sweep_waypoints(workspace.bounds, torch.tensor([4.5, 0.0], dtype=D), 6, 6)
    assert pts.shape == (36, 2)
    xs = torch.linspace(0, 9, 6, dtype=D)
    ys = torch.linspace(0, 14, 6, dtype=D)
    # Starts at the row end nearest (4.5, 0): a tie between (0, 0) and (9, 0) -> (0, 0).
    torch.testing.assert_close(pts[0], torch.tensor([0.0, 0.0], dtype=D))
    for r in range(6):
        row = pts[6 * r : 6 * r + 6]
        assert torch.all(row[:, 1] == ys[r])
        torch.testing.assert_close(row[:, 0], xs if r % 2 == 0 else xs.flip(0))
    # Legs within a row are 1.8 m; between rows 2.8 m straight up.
    steps = (pts[1:] - pts[:-1]).norm(dim=-1)
    assert set(torch.round(steps, decimals=6).tolist()) == {1.8, 2.8}


def test_sweep_starts_from_the_nearest_row_end(workspace):
    pts = sweep_waypoints(workspace.bounds, torch.tensor([8.0, 13.0], dtype=D), 6, 6)
    torch.testing.assert_close(pts[0], torch.tensor([9.0, 14.0], dtype=D))
    assert pts[5, 0] == 0.0 and pts[5, 1] == 14.0 and pts[6, 1] == 11.2


def test_sweep_opening_ends_after_its_points(workspace):
    sweep = Sweep(workspace.bounds, torch.tensor([4.5, 0.0], dtype=D))
    g = torch.Generator().manual_seed(0)
    got = [sweep.next_target(request(workspace, [0, 0], g)) for _ in range(37)]
    assert got[-1] is None and all(p is not None for p in got[:-1])


def test_random_walk_moves_3m_axis_aligned_and_stays_inside(workspace):
    walk = RandomWalk(steps=500, step=3.0)
    g = torch.Generator().manual_seed(1)
    pos = torch.tensor([4.5, 0.0], dtype=D)
    seen = set()
    for _ in range(500):
        nxt = walk.next_target(request(workspace, pos, g))
        move = nxt - pos
        assert any(torch.allclose(move, 3.0 * m) for m in MOVES)
        assert bool(workspace.contains(nxt.unsqueeze(0)))
        seen.add(tuple(move.tolist()))
        pos = nxt
    assert len(seen) == 4
    assert walk.next_target(request(workspace, pos, g)) is None


def test_random_walk_chooses_uniformly_among_allowed_moves(workspace):
    # From a corner only two moves stay inside; each should come up about half the time.
    counts = {}
    g = torch.Generator().manual_seed(2)
    for _ in range(2000):
        walk = RandomWalk(steps=1)
        nxt = walk.next_target(request(workspace, [0.0, 0.0], g))
        counts[tuple(nxt.tolist())] = counts.get(tuple(nxt.tolist()), 0) + 1
    assert set(counts) == {(0.0, 3.0), (3.0, 0.0)}
    assert abs(counts[(0.0, 3.0)] - 1000) < 120


def test_random_walk_falls_back_to_the_nearest_region_candidate():
    ws = Workspace()

    def tiny(points):
        return (points - torch.tensor([2.0, 2.0], dtype=D)).norm(dim=-1) <= 1.0

    walk = RandomWalk(steps=3)
    g = torch.Generator().manual_seed(0)
    nxt = walk.next_target(request(ws, [2.4, 2.0], g, tiny))
    torch.testing.assert_close(nxt, torch.tensor([2.0, 2.0], dtype=D))


def test_random_walk_is_reproducible(workspace):
    def path(seed):
        walk, g = RandomWalk(steps=15), torch.Generator().manual_seed(seed)
        pos, out = torch.tensor([4.5, 0.0], dtype=D), []
        for _ in range(15):
            pos = walk.next_target(request(workspace, pos, g))
            out.append(pos)
        return torch.stack(out)

    assert torch.equal(path(5), path(5))
    assert not torch.equal(path(5), path(6))


@pytest.mark.parametrize(
    "rows, cols, said",
    [
        (200, 200, r"more than 10,000 points"),  # each in its range, their product not
        (10**5, 10**5, r"less than or equal to 5000"),
        (10**400, 2, r"less than or equal to 5000"),
        (2, 10**12, r"less than or equal to 5000"),
    ],
    ids=["4e4", "1e10", "1e400", "1e12"],
)
def test_a_sweep_too_large_is_refused_before_its_points_are_made(workspace, rows, cols, said):
    # Found by the config fuzzer: rows x cols of 10^10 filled memory for minutes.
    with pytest.raises(ValueError, match=said):
        OPENINGS.build(
            Component("sweep", {"rows": rows, "cols": cols}),
            bounds=workspace.bounds,
            start=torch.tensor([0.0, 0.0], dtype=D),
            baseline=False,
        )
