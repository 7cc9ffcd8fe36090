"""A MAVLink vehicle flying a session: ``adaptsamp fly CONFIG --connect ADDRESS``, and
``adaptsamp geojson STATE`` (a session's positions in lat/lon).

``fly`` builds the session from a study config on a site (``workspace.site`` or
``workspace.bbox``), saves it to ``--state`` after every sample and flies it
through :class:`adaptsamp.vehicle.Bridge` until the budget is spent (then the
vehicle returns home). ``--resume`` continues a saved mission. ``--plan OUT``
writes the planned path as a QGroundControl ``.plan`` instead, without a
vehicle. Bad input exits 2 (one line); a mission stopped by the vehicle (the
link lost, no measurement, a command refused) exits 1 with the session saved;
Ctrl-C exits 130, the session saved.
"""

from __future__ import annotations

import argparse
import copy
import json
import statistics
import sys
from pathlib import Path
from typing import Any

from adaptsamp.cli.command import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    command,
    config_arguments,
    finite_number,
)
from adaptsamp.config.errors import ConfigError

#: The map that keeps a vehicle's step flat: hyperparameters re-learned every 100
#: samples (or on a 4-sigma surprise), rank-one updates between; on more than
#: :data:`EXACT_CANDIDATES` candidates, the sparse map from 500 distinct points.
FLAT_MODEL: dict[str, Any] = {"refit_every": 100, "surprise_residual": 4}
#: The most candidates the exact map keeps flat on (its distinct points are at most these).
EXACT_CANDIDATES = 1500


def _arguments(p: argparse.ArgumentParser) -> None:
    config_arguments(p)
    p.add_argument(
        "--connect",
        metavar="ADDRESS",
        help="the vehicle: udp:HOST:PORT (listen), udpout:HOST:PORT or tcp:HOST:PORT",
    )
    p.add_argument("--state", type=Path, help="the session's state file (saved after each sample)")
    p.add_argument("--resume", action="store_true", help="continue the mission saved in --state")
    p.add_argument("--scenario", help="the scenario (default: the sweep's only one)")
    p.add_argument("--variant", help="the variant (default: the sweep's only one)")
    p.add_argument("--seed", type=int, help="seed of the robots' random streams")
    p.add_argument("--robot", type=int, default=0, help="the session's robot the vehicle is (0)")
    p.add_argument(
        "--measure",
        default="WIFI",
        metavar="NAME",
        help="the NAMED_VALUE_FLOAT name of the measurement (WIFI)",
    )
    p.add_argument(
        "--altitude",
        type=finite_number,
        default=20.0,
        metavar="M",
        help="flight altitude above home, m (20)",
    )
    p.add_argument(
        "--arrival-radius",
        type=finite_number,
        default=1.0,
        metavar="M",
        help="how near the target counts as there, m (1)",
    )
    p.add_argument(
        "--heartbeat-timeout",
        type=finite_number,
        default=10.0,
        metavar="S",
        help="wait this long for the vehicle's first HEARTBEAT, s (10)",
    )
    p.add_argument(
        "--link-timeout",
        type=finite_number,
        default=5.0,
        metavar="S",
        help="silence that means the link is lost, s (5)",
    )
    p.add_argument(
        "--measurement-timeout",
        type=finite_number,
        default=10.0,
        metavar="S",
        help="wait this long after arriving for the measurement, s (10)",
    )
    p.add_argument(
        "--samples",
        type=int,
        metavar="N",
        help="stop after N samples (the vehicle "
        "holds its position); default: until the budget is spent",
    )
    p.add_argument(
        "--map",
        choices=("flat", "config"),
        default="flat",
        help="flat (default): the config's model: block with a refit schedule and "
        "a sparse map filled in where it says none; config: the config's as it is",
    )
    p.add_argument(
        "--geojson",
        type=Path,
        metavar="OUT",
        help="also write the mission's positions in lat/lon (GeoJSON) at its end",
    )
    p.add_argument(
        "--plan",
        type=Path,
        metavar="OUT",
        help="write the planned path as a QGroundControl .plan and exit (no vehicle)",
    )


def _geo_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "path",
        type=Path,
        help="a session's state file, or a run file (DIR/runs/RUN.parquet) of a study on a site",
    )
    p.add_argument("--out", type=Path, required=True, help="the GeoJSON file to write")


def site_config(config: Path | dict[str, Any], overrides: list[str], flat: bool) -> dict[str, Any]:
    """The config as the session takes it: overrides applied, a site file's polygon written
    into it (so the state file holds its geometry), and with ``flat`` the map of
    :data:`FLAT_MODEL` where the config's ``model:`` says none.

    Raises:
        ConfigError: As reading the config, or a site that cannot be read.
    """
    from adaptsamp.config.loading import apply_overrides, parse_study, read_yaml
    from adaptsamp.geo.site import SiteError, read_site

    data = read_yaml(config) if isinstance(config, Path) else copy.deepcopy(config)
    data = apply_overrides(data, overrides)
    workspace = data.get("workspace")
    if isinstance(workspace, dict) and isinstance(workspace.get("site"), str):
        try:
            workspace["site"] = read_site(workspace["site"]).source
        except SiteError as err:
            raise ConfigError(f"workspace.site: {err}") from None
    if flat:
        model = data.get("model")
        model = dict(model) if isinstance(model, dict) else {}
        for key, value in FLAT_MODEL.items():
            model.setdefault(key, value)
        if "backend" not in model:
            candidates = len(parse_study({**data, "model": model}).workspace.grid().candidates())
            if candidates > EXACT_CANDIDATES:
                inducing = 900 if candidates >= 4000 else 400
                model["backend"] = {
                    "name": "auto",
                    "threshold": 500,
                    "inducing": inducing,
                    "learn": "bound",
                }
        data["model"] = model
    return data


@command("fly", "fly a session's targets on a MAVLink vehicle (or write its .plan)", _arguments)
def fly_command(args: argparse.Namespace) -> int:
    """Fly, or write the plan."""
    from adaptsamp.engine import SessionError

    try:
        return _fly(args)
    except SessionError as err:
        raise ConfigError(str(err)) from None


def _fly(args: argparse.Namespace) -> int:
    from adaptsamp.session.session import Session
    from adaptsamp.vehicle import (
        Bridge,
        CommandError,
        GeofenceError,
        LinkAddressError,
        LinkLostError,
        NoHeartbeatError,
        NoMeasurementError,
        check_address,
    )

    if args.plan is None:
        if args.connect is None:
            raise ConfigError("--connect: required to fly (or --plan OUT to write the plan)")
        if args.state is None:
            raise ConfigError("--state: required to fly: the mission is saved there")
        try:
            check_address(args.connect)
        except LinkAddressError as err:
            raise ConfigError(f"--connect: {err}") from None
    for flag in (
        "altitude",
        "arrival_radius",
        "heartbeat_timeout",
        "link_timeout",
        "measurement_timeout",
    ):
        value = getattr(args, flag)
        if not value > 0:
            raise ConfigError(f"--{flag.replace('_', '-')}: must be > 0, got {value:g}")
    if not 0 < len(args.measure) <= 10:
        raise ConfigError(
            f"--measure: a NAMED_VALUE_FLOAT name has 1 to 10 characters, got {args.measure!r}"
        )
    if args.samples is not None and args.samples < 1:
        raise ConfigError(f"--samples: must be at least 1, got {args.samples}")
    if args.resume:
        if args.state is None or not args.state.exists():
            raise ConfigError(f"--resume: no state file {args.state} to resume")
        session = Session.load(args.state)
    else:
        if args.state is not None and args.state.exists() and args.plan is None:
            raise ConfigError(
                f"--state {args.state}: exists; --resume continues its mission (or give "
                "another --state)"
            )
        data = site_config(args.config, args.overrides, args.map == "flat")
        session = Session.from_config(data, args.scenario, args.variant, args.seed)
    from adaptsamp.geo.export import site_of

    try:
        site_of(session)
    except ValueError as err:
        raise ConfigError(f"workspace: {err}") from None
    if args.plan is not None:
        from adaptsamp.vehicle.plan import session_plan, write_plan

        plan = session_plan(session, args.robot, args.altitude)
        write_plan(plan, args.plan)
        print(json.dumps({"plan": str(args.plan), "waypoints": len(plan["mission"]["items"]) - 1}))
        return EXIT_OK
    if not 0 <= args.robot < len(session.robots):
        raise ConfigError(
            f"--robot: the team has robots 0 to {len(session.robots) - 1}, got {args.robot}"
        )
    if not args.resume:
        session.save(args.state)
    bridge = Bridge(
        session,
        args.connect,
        measure=args.measure,
        robot=args.robot,
        state=args.state,
        altitude=args.altitude,
        arrival_radius=args.arrival_radius,
        heartbeat_timeout_s=args.heartbeat_timeout,
        link_timeout_s=args.link_timeout,
        measurement_timeout_s=args.measurement_timeout,
        log=lambda line: print(f"adaptsamp: {line}", file=sys.stderr, flush=True),
    )
    code = EXIT_OK
    try:
        with bridge:
            bridge.fly(args.samples)
    except NoHeartbeatError as err:
        raise ConfigError(f"--connect: {err}") from None
    except LinkAddressError as err:
        raise ConfigError(f"--connect: {err}") from None
    except (LinkLostError, NoMeasurementError, CommandError, GeofenceError) as err:
        print(f"adaptsamp: error: {err}", file=sys.stderr)
        code = EXIT_FAILED
    except KeyboardInterrupt:
        print(
            f"adaptsamp: interrupted; the session is saved in {args.state} (the vehicle holds "
            "its last target); fly again with --resume to continue",
            file=sys.stderr,
        )
        code = EXIT_INTERRUPTED
    if args.geojson is not None:
        from adaptsamp.geo.export import write_session_geojson

        write_session_geojson(session, args.geojson)
    steps = [s.step_ms for s in bridge.samples if s.step_ms is not None]
    print(
        json.dumps(
            {
                "state": str(args.state),
                "samples": len(bridge.samples),
                "session_samples": session.num_samples,
                "step_ms_median": statistics.median(steps) if steps else None,
            }
        )
    )
    return code


@command(
    "geojson",
    "write a session's or a run's samples, paths, targets and cells in lat/lon",
    _geo_arguments,
)
def geojson_command(args: argparse.Namespace) -> int:
    """Write the GeoJSON of a session state, or of a study's run, on a site."""
    from adaptsamp.geo.export import write_session_geojson

    if args.path.suffix == ".parquet":
        return _run_geojson(args.path, args.out)
    from adaptsamp.session.session import Session

    session = Session.load(args.path)
    try:
        write_session_geojson(session, args.out)
    except ValueError as err:
        raise ConfigError(f"{args.path}: {err}") from None
    print(json.dumps({"geojson": str(args.out), "samples": session.num_samples}))
    return EXIT_OK


def _run_geojson(path: Path, out: Path) -> int:
    """The GeoJSON of run file ``path`` of a study directory (its manifest's config)."""
    import pandas as pd

    from adaptsamp.config.loading import parse_study
    from adaptsamp.geo.export import table_geojson
    from adaptsamp.geo.geojson import write_geojson
    from adaptsamp.geo.workspace import GeoWorkspace

    manifest = path.parent.parent / "manifest.json"
    try:
        config = json.loads(manifest.read_text())["config"]
        table = pd.read_parquet(path)
    except FileNotFoundError as err:
        raise ConfigError(
            f"{path}: not a run file of a study directory ({err.filename}: no such file)"
        ) from None
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise ConfigError(f"{path}: cannot read the run or its study's manifest ({err})") from None
    workspace = parse_study(config).workspace.grid()
    if not isinstance(workspace, GeoWorkspace):
        raise ConfigError(
            f"{path}: its study's workspace is not a site on the map (workspace.site or "
            "workspace.bbox)"
        )
    write_geojson(table_geojson(workspace, table), out)
    print(json.dumps({"geojson": str(out), "samples": len(table)}))
    return EXIT_OK
