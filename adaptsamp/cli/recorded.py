"""Commands on recorded measurements: ``adaptsamp map | replay``.

Everything is read, checked and computed before the first file is written;
each file is written atomically, so bad input leaves ``--out`` as it was.
"""

from __future__ import annotations

import argparse
import inspect
import json
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from adaptsamp.cli.command import EXIT_OK, command
from adaptsamp.cli.command import finite_number as _number
from adaptsamp.config.errors import ConfigError

# The recorded-data tools (torch, pandas, matplotlib) load in these commands alone.
if TYPE_CHECKING:
    from adaptsamp.config.schema import ModelConfig
    from adaptsamp.recorded import Survey


def _default(func: Callable[..., Any], name: str) -> Any:
    """The default of option ``name``, read from the signature that declares it."""
    return inspect.signature(func).parameters[name].default


def _flag(option: str) -> str:
    return "--" + option.replace("_", "-")


def _data_arguments(p: argparse.ArgumentParser) -> None:
    from adaptsamp.recorded import survey
    from adaptsamp.recorded.ros_bags import RosBagReader

    p.add_argument(
        "file",
        type=Path,
        help="a CSV or Parquet file (columns x, y, value[, time, robot]), a ROS 1 .bag, "
        "or a ROS 2 bag (its directory, .db3 or .mcap file)",
    )
    bag = p.add_argument_group("bags")
    bag.add_argument("--pose-topic", help="topic of the robot's pose (required for a bag)")
    bag.add_argument("--value-topic", help="topic of the values (required for a bag)")
    bag.add_argument(
        "--max-dt",
        type=_number,
        metavar="S",
        help="pair a value with the pose nearest in time if within S seconds (default "
        f"{_default(RosBagReader, 'max_dt')})",
    )
    bag.add_argument(
        "--stamps",
        help="'header': header stamps where messages have them, else receive times; "
        f"'receive': receive times only (default {_default(RosBagReader, 'stamps')})",
    )
    area = p.add_argument_group("workspace")
    area.add_argument(
        "--x",
        type=_number,
        nargs=2,
        metavar=("LOW", "HIGH"),
        help="x range in metres "
        "(default: the data's); measurements outside are counted and left out",
    )
    area.add_argument("--y", type=_number, nargs=2, metavar=("LOW", "HIGH"), help="y range")
    area.add_argument(
        "--spacing",
        type=_number,
        metavar="M",
        help=f"candidate grid spacing in metres (default {_default(survey, 'spacing')})",
    )


def _model_arguments(p: argparse.ArgumentParser, default: str) -> None:
    model = p.add_argument_group("map")
    model.add_argument(
        "--config",
        type=Path,
        metavar="STUDY.yaml",
        help=f"map with this study config's model: section (default: {default})",
    )
    model.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change a key of the config, e.g. --set model.backend.name=sparse (repeatable; "
        "without --config only model.* keys)",
    )


def _model(args: argparse.Namespace) -> ModelConfig | None:
    """The ``model:`` section ``--config`` and ``--set`` give, or None for the default."""
    from adaptsamp.config.loading import apply_overrides, parse_study, read_yaml
    from adaptsamp.recorded.survey_map import model_config

    if args.config is None and not args.overrides:
        return None
    if args.config is not None:
        return parse_study(apply_overrides(read_yaml(args.config), args.overrides)).model
    data = apply_overrides({}, args.overrides)
    others = sorted(set(data) - {"model"})
    if others:
        raise ConfigError(
            f"--set {others[0]}: without --config only the model's keys can be set (model.*)"
        )
    return model_config(data["model"])


def _out_dir(out: Path | None) -> None:
    if out is not None and out.exists() and not out.is_dir():
        raise ConfigError(f"--out: {out} exists and is not a directory")


@contextmanager
def _bad_input() -> Iterator[None]:
    """A recording's errors as the CLI's bad input: one line naming the option or file."""
    from adaptsamp.recorded import OptionError, RecordingError, VariantOptionError

    try:
        yield
    except VariantOptionError as err:
        raise ConfigError(f"--option {err.option}: {err}") from None
    except OptionError as err:
        raise ConfigError(f"{_flag(err.option)}: {err}") from None
    except RecordingError as err:
        raise ConfigError(str(err)) from None


def _survey(args: argparse.Namespace) -> Survey:
    from adaptsamp.recorded import read_recording, survey

    recording = read_recording(
        args.file,
        pose_topic=args.pose_topic,
        value_topic=args.value_topic,
        max_dt=args.max_dt,
        stamps=args.stamps,
    )
    options = {"spacing": args.spacing, "x": args.x, "y": args.y}
    given: dict[str, Any] = {
        k: tuple(v) if isinstance(v, list) else v for k, v in options.items() if v is not None
    }
    return survey(recording, **given)


def _has_area(data: Survey) -> None:
    """Refuse to draw the map of measurements on a line (the figure needs an area)."""
    ws = data.workspace
    for name, (lo, hi) in (("x", ws.x), ("y", ws.y)):
        if lo == hi:
            raise ConfigError(
                f"{data.recording.source}: every usable measurement has {name} = {lo:g} (they "
                f"lie on a line); a map's figure needs an area: give --{name} LOW HIGH"
            )


def _json(data: dict[str, Any]) -> str:
    return json.dumps(data, indent=2) + "\n"


def _map_arguments(p: argparse.ArgumentParser) -> None:
    from adaptsamp.report import map_figure

    _data_arguments(p)
    _model_arguments(p, "exact up to 1,000 distinct positions, then sparse")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument(
        "--unit",
        help=f"unit of the values, for the figure (default {_default(map_figure, 'unit')})",
    )


@command("map", "map recorded measurements (CSV, Parquet, ROS 1/2 bag)", _map_arguments)
def map_command(args: argparse.Namespace) -> int:
    """Write the GP map of a recording: map.parquet, map.json, map.png."""
    from adaptsamp.recorded import map_survey
    from adaptsamp.report import map_figure, style
    from adaptsamp.study.storage import write_atomic, write_bytes_atomic, write_text_atomic

    _out_dir(args.out)
    model = _model(args)
    with _bad_input():
        data = _survey(args)
        _has_area(data)
        result = map_survey(data, model)
    figure = map_figure(
        data.workspace,
        result.mean,
        result.variance,
        data.points,
        **({} if args.unit is None else {"unit": args.unit}),
        title=f"{args.file.name}: {data.used} measurements",
    )
    png = style.render(figure, "png")
    summary = _json(result.summary())
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(result.frame(), out / "map.parquet")
    write_text_atomic(summary, out / "map.json")
    write_bytes_atomic(png, out / "map.png")
    hp = result.hyperparameters
    print(f"{args.file}: {data.describe()}")
    print(f"{result.distinct} distinct positions, mapped by the {result.backend} backend")
    fit = "" if result.fit_ok else " (the fit failed: initial values kept)"
    print(
        f"lengthscale {hp.lengthscale:.3g} m, outputscale {hp.outputscale:.3g}, "
        f"noise {hp.noise:.3g}{fit}"
    )
    print(f"wrote {out / 'map.parquet'}, {out / 'map.json'} and {out / 'map.png'}")
    return EXIT_OK


def _replay_arguments(p: argparse.ArgumentParser) -> None:
    from adaptsamp.recorded import replay

    _data_arguments(p)
    _model_arguments(p, "the study's default map")
    p.add_argument("--variant", required=True, help="the variant to replay (e.g. MaxVar)")
    p.add_argument("--out", type=Path, help="write replay.parquet and replay.json here")
    p.add_argument(
        "--option",
        dest="options",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an option of the variant, e.g. --option threshold=3 for MaxVarMaxMean "
        "(repeatable; YAML values)",
    )
    p.add_argument(
        "--start",
        type=int,
        metavar="K",
        help="first step after which the variant is asked (earlier ones only feed the map; "
        f"default {_default(replay, 'start')})",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _variant(args: argparse.Namespace) -> dict[str, Any]:
    """The variant as a config names it: its name and the ``--option`` values."""
    import yaml

    spec: dict[str, Any] = {"name": args.variant}
    for item in args.options:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--option {item!r}: expected KEY=VALUE")
        try:
            spec[key.strip()] = yaml.safe_load(text)
        except yaml.YAMLError:
            raise ConfigError(f"--option {item!r}: the value is not YAML") from None
    return spec


@command(
    "replay", "what-if: the targets a variant would have chosen on recorded data", _replay_arguments
)
def replay_command(args: argparse.Namespace) -> int:
    """Replay a recording with a variant; print the summary, write the table with --out."""
    from adaptsamp.recorded import replay
    from adaptsamp.study.storage import write_atomic, write_text_atomic

    _out_dir(args.out)
    variant = _variant(args)
    model = _model(args)
    with _bad_input():
        data = _survey(args)
        given = {} if args.start is None else {"start": args.start}
        result = replay(data, variant=variant, model=model, progress=not args.quiet, **given)
    print(result.describe())
    if args.out is not None:
        summary = _json(result.summary())
        out: Path = args.out
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(result.table, out / "replay.parquet")
        write_text_atomic(summary, out / "replay.json")
        print(f"wrote {out / 'replay.parquet'} and {out / 'replay.json'}")
    return EXIT_OK
