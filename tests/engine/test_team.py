"""Multi-robot runs: event order, own-cell targets, shared map, determinism (FVP, DVP)."""

import pandas as pd
import pytest
import torch

from adaptsamp.acquisition import STUDY_VARIANTS
from adaptsamp.cli import main
from adaptsamp.partition import nearest_site
from adaptsamp.study import execute, expand, parse_study
from tests.conftest import small_study

D = torch.float64
STARTS = torch.tensor([[3.0, 2.0], [3.0, 10.0], [7.0, 7.0]], dtype=D)


def runs_of(cfg):
    return {(r.scenario, r.variant.title): r for r in expand(parse_study(cfg))}


@pytest.fixture(scope="module")
def team_frames():
    runs = runs_of(small_study(["FVP", "DVP"], STUDY_VARIANTS, battery=80.0))
    return {key: execute(spec) for key, spec in runs.items()}


def request_sites(df: pd.DataFrame) -> list[torch.Tensor]:
    """Robot positions at the request that chose each row's target.

    A robot asks right after its previous measurement (that row records the
    team's positions); its first request is at t = 0 from the starts.
    """
    sites, last = [], {}
    for row in df.itertuples():
        sites.append(last.get(row.robot, STARTS))
        last[row.robot] = torch.tensor([row.team_x, row.team_y], dtype=D).T
    return sites


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["FVP", "DVP"])
def test_every_variant_runs_and_targets_lie_in_the_robots_own_cell(team_frames, scenario):
    for variant in STUDY_VARIANTS:
        df = team_frames[(scenario, variant)]
        assert set(df["robot"]) == {0, 1, 2}, variant
        assert (df["sample"] == range(1, len(df) + 1)).all()
        assert df["time_s"].is_monotonic_increasing and df["distance"].is_monotonic_increasing
        assert df[["rmse", "variance"]].notna().all().all()
        targets = torch.tensor(df[["x", "y"]].to_numpy(), dtype=D)
        for i, (target, row) in enumerate(zip(targets, df.itertuples(), strict=True)):
            sites = STARTS if scenario == "FVP" else request_sites(df)[i]
            owner = int(nearest_site(sites, target.unsqueeze(0))[0])
            # A target on a cell boundary may belong to a neighbour by the tie rule;
            # it must then be equidistant to both sites.
            d = (sites - target).norm(dim=-1)
            assert owner == row.robot or abs(d[row.robot] - d[owner]) < 1e-9, (variant, i)


def test_team_totals_add_up(team_frames):
    df = team_frames[("DVP", "MaxVar")]
    last = df.groupby("robot")["robot_distance"].last()
    assert df["distance"].iloc[-1] == pytest.approx(last.sum())
    for _, rows in df.groupby("robot"):
        assert rows["time_s"].iloc[-1] <= 80.0 + 1e-9
        assert rows["robot_distance"].is_monotonic_increasing


def test_no_two_robots_head_to_one_point(team_frames):
    # Legs under way never share an adaptive target: a point another robot is
    # heading to is excluded.
    for scenario in ["FVP", "DVP"]:
        df = team_frames[(scenario, "MaxMean")]
        adaptive = df[df["phase"] == "adaptive"]
        legs = []  # (robot, start_time, end_time, target)
        ends = {}
        for row in df.itertuples():
            start = ends.get(row.robot, 0.0)
            legs.append((row.robot, start, row.time_s, (row.x, row.y), row.phase))
            ends[row.robot] = row.time_s
        for a in legs:
            for b in legs:
                if a[0] < b[0] and a[4] == b[4] == "adaptive" and a[3] == b[3]:
                    overlap = min(a[2], b[2]) - max(a[1], b[1])
                    # Chosen while the other was heading there would overlap strictly.
                    assert overlap <= 1e-9 or a[1] == b[1] == 0.0, (scenario, a, b)
        assert len(adaptive) > 0


def test_same_seed_same_rows_for_teams():
    cfg = small_study(["DVP"], ["Alpha0.5"], battery=30.0)
    a = execute(runs_of(cfg)[("DVP", "Alpha0.5")])
    b = execute(runs_of(cfg)[("DVP", "Alpha0.5")])
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def two_robot_study(speeds, battery=15.0, variant="baseline"):
    cfg = small_study(["FVP"], [variant], battery=battery)
    cfg["scenarios"]["FVP"] = {
        "team": {
            "starts": [[0.0, 0.0], [9.0, 14.0]],
            "speed": speeds,
            "battery_s": battery,
            "sample_time_s": 1.0,
        },
        "opening": {"samples": 1},
    }
    return runs_of(cfg)[("FVP", variant)]


def test_event_order_hand_worked():
    # Robot 0 walks 3 m at 1 m/s (+1 s sampling): measurements end at 4, 8, 12 s
    # (then 3 s of battery are left, less than a 4 s step). Robot 1 walks 3 m at
    # 0.5 m/s: 7 and 14 s. So the slower robot's first sample (t = 7) lands
    # between robot 0's first two, and robot 0's request at 8 s sees 3 samples.
    df = execute(two_robot_study([1.0, 0.5]))
    assert df["robot"].tolist() == [0, 1, 0, 0, 1]
    assert df["time_s"].tolist() == pytest.approx([4.0, 7.0, 8.0, 12.0, 14.0])
    assert df["sample"].tolist() == [1, 2, 3, 4, 5]
    # Each robot's own distance: 3 m per step.
    assert df["robot_distance"].tolist() == pytest.approx([3, 3, 6, 9, 6])
    assert df["distance"].tolist() == pytest.approx([3, 6, 9, 12, 15])


def test_adaptive_request_uses_the_other_robots_sample():
    # Robot 1 (slow) samples at t = 7; robot 0's adaptive request at t = 8 must
    # be made on a map holding robot 1's sample: its row count says so, and
    # the row's recorded team positions show robot 1 at its sample point.
    df = execute(two_robot_study([1.0, 0.5], battery=15.0, variant="MaxVar"))
    r1_first = df[df["robot"] == 1].iloc[0]
    later = df[(df["robot"] == 0) & (df["time_s"] > r1_first["time_s"])].iloc[0]
    assert later["sample"] > r1_first["sample"]
    assert later["team_x"][1] == pytest.approx(r1_first["x"])
    assert later["team_y"][1] == pytest.approx(r1_first["y"])


def test_equal_event_times_go_to_the_lower_robot_index():
    df = execute(two_robot_study([1.0, 1.0]))
    assert df["time_s"].tolist()[:2] == pytest.approx([4.0, 4.0])
    assert df["robot"].tolist()[:2] == [0, 1]


TEAM_BAD = {
    "same start": ({"starts": [[3, 2], [3, 2]]}, "robots 0 and 1 start at the same point"),
    "no robots": ({"starts": []}, "scenarios.FVP.team.starts"),
    "mismatched list": ({"speed": [0.8, 0.8]}, "team.speed: has 2 values for 3 robots"),
    "outside": ({"starts": [[3, 2], [3, 20], [7, 7]]}, "starts[1]: [3.0, 20.0] is outside"),
}


@pytest.mark.parametrize("case", sorted(TEAM_BAD))
def test_bad_team_exits_2(case, tmp_path, write_config, capsys):
    change, expected = TEAM_BAD[case]
    cfg = small_study(["FVP"], ["MaxMean"])
    cfg["scenarios"]["FVP"]["team"].update(change)
    out = tmp_path / "out"
    assert main(["run", str(write_config(cfg)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert expected in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def transit_sites(df: pd.DataFrame) -> list[torch.Tensor]:
    """The points standing for the robots at the request that chose each row's target, when
    a robot in transit stands at its target (``generator: target``).

    The requesting robot has just measured; another robot is in transit to the target of
    its next row: its first one later in time, or at the same time but after the
    requesting robot (events at one time go to the lower index first).
    """
    from adaptsamp.partition import Generators

    rows = list(df.itertuples())
    sites, previous = [], {}
    for k, row in enumerate(rows):
        if row.robot not in previous:
            sites.append(STARTS)  # the first request, at t = 0: no one travels yet
        else:
            before = rows[previous[row.robot]]
            positions = torch.tensor([before.team_x, before.team_y], dtype=D).T
            targets = []
            for j in range(len(STARTS)):
                later = [
                    r
                    for r in rows[previous[row.robot] + 1 :]
                    if r.robot == j
                    and (r.time_s > before.time_s or (r.time_s == before.time_s and j > row.robot))
                ]
                moving = j != row.robot and later
                targets.append(torch.tensor([later[0].x, later[0].y], dtype=D) if moving else None)
            sites.append(Generators("target").points(positions, targets))
        previous[row.robot] = k
    return sites


def in_own_cell(df: pd.DataFrame, sites: list[torch.Tensor]) -> list[bool]:
    """Per row, whether its target lies in its robot's cell of ``sites`` (boundary: either)."""
    out = []
    for row, at in zip(df.itertuples(), sites, strict=True):
        target = torch.tensor([[row.x, row.y]], dtype=D)
        d = (at - target).norm(dim=-1)
        out.append(bool(d[row.robot] <= d.min() + 1e-9))
    return out


def test_dvp_cells_generated_by_the_targets_of_robots_in_transit():
    cfg = small_study(["DVP"], ["Alpha0.5"], battery=120.0)
    cfg["scenarios"]["DVP"]["partition"] = {"generator": "target"}
    df = execute(runs_of(cfg)[("DVP", "Alpha0.5")])
    assert all(in_own_cell(df, transit_sites(df)))
    # The cells of the positions now are other cells: some targets lie outside them.
    assert not all(in_own_cell(df, request_sites(df)))
    # And the default (positions) is another run.
    plain = execute(runs_of(small_study(["DVP"], ["Alpha0.5"], battery=120.0))[("DVP", "Alpha0.5")])
    assert all(in_own_cell(plain, request_sites(plain)))
    assert not plain[["x", "y"]].equals(df[["x", "y"]])
