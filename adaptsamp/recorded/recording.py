"""Recorded measurements as read from a file, and the errors a bad recording raises."""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray
from pydantic import ValidationError

from adaptsamp.registry import options_model

F = TypeVar("F", bound=Callable[..., Any])


class RecordingError(ValueError):
    """A recording cannot be used; ``str(err)`` names the file and where in it."""


class OptionError(RecordingError):
    """An option of a reader, a survey or a map is bad.

    Args:
        option: The option's name as its signature spells it (``max_dt``).
        message: What is wrong with its value.
    """

    def __init__(self, option: str, message: str) -> None:
        super().__init__(message)
        self.option = option


class UnknownOptionError(OptionError):
    """An option the component does not take."""


class VariantOptionError(OptionError):
    """An option of the variant a replay is given is bad (``option`` names it)."""


def option_error(err: ValidationError) -> OptionError:
    """The first error of an options model's validation, naming its option."""
    first = err.errors()[0]
    # The option's name, and an inner option's for one that names a component (inner.beta);
    # an index into a value (x[1]) belongs to the option.
    option = ".".join(str(part) for part in first["loc"] if not isinstance(part, int)) or "?"
    if first["type"] == "extra_forbidden":
        return UnknownOptionError(option, "not an option here")
    if first["type"] == "missing":
        return OptionError(option, "required")
    from adaptsamp.config.errors import phrase

    return OptionError(option, phrase(dict(first)))


def validated(func: F) -> F:
    """Check a call's options against ``func``'s signature, as the registries do.

    The parameters of ``func`` after its positional-only ones (what the
    options apply to) are its options: the registries' options model
    (:func:`adaptsamp.registry.options_model`: the types of
    :mod:`adaptsamp.options`, unknown keys and NaN/inf refused) is built from
    the signature, the one place each option and its default are declared.

    Raises:
        OptionError: On a call with a bad option, naming it.
    """
    signature = inspect.signature(func)
    subjects = [p.name for p in signature.parameters.values() if p.kind == p.POSITIONAL_ONLY]
    model = options_model("options", func.__name__, func, (), {})

    @functools.wraps(func)
    def call(*args: Any, **kwargs: Any) -> Any:
        unknown = [k for k in kwargs if k not in signature.parameters or k in subjects]
        if unknown:
            raise UnknownOptionError(unknown[0], "not an option here")
        bound = signature.bind(*args, **kwargs)
        given = {k: v for k, v in bound.arguments.items() if k not in subjects}
        try:
            resolved = dict(model.model_validate(given))
        except ValidationError as err:
            raise option_error(err) from None
        return func(*(bound.arguments[name] for name in subjects), **resolved)

    return call  # type: ignore[return-value]


Array = NDArray[np.float64]


@dataclass(frozen=True)
class Recording:
    """Measurements as a reader found them, before any is screened out.

    Args:
        source: The file or bag read (for messages and the summary).
        format: The reader's name (``csv``, ``parquet``, ``ros1``, ``ros2``).
        points: `n x 2` array of positions in metres; may hold NaN or inf.
        values: `n` array of measured values; may hold NaN or inf.
        times: `n` array of times in seconds, or None if the file has none.
        robots: `n` int array of robot indices (0 where the file has none).
        dropped: Records the reader could not make a measurement of, counted
            by reason (a bag's values without a pose near enough in time).
        settings: How the reader was set up (topics, pairing), for the summary.
    """

    source: str
    format: str
    points: Array
    values: Array
    times: Array | None
    robots: NDArray[np.int64]
    dropped: dict[str, int] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = self.values.shape[0]
        if self.points.shape != (n, 2) or self.robots.shape != (n,):
            raise ValueError("points, values and robots must describe the same records")
        if self.times is not None and self.times.shape != (n,):
            raise ValueError("times must have one entry per record")

    @property
    def records(self) -> int:
        """Every record the file held: the measurements plus those dropped."""
        return int(self.values.shape[0]) + sum(self.dropped.values())
