"""Types of component options: what a factory's signature says a config value must be.

A component (field, variant, motion or cost model, partition, opening, map
backend) declares its options as keyword parameters with these types and
their defaults; the registry turns the signature into a pydantic model, so the
config is checked, and ``adaptsamp schema`` documents it, from that one place::

    class Plume(Field):
        def __init__(self, bounds: Tensor, wind_speed: Positive = 2.0,
                     sources: list[Point] = ..., noise_variance: Positive = 0.1): ...

Numbers are strict: a string, a boolean or a float where a whole number is
expected is an error, not a coercion, and NaN and infinities are refused.
How many of something a component draws or makes (Monte-Carlo samples,
fantasies, an opening's steps) is a :data:`Count`, at most :data:`MAX_COUNT`,
and a component's own seed a :data:`Seed`: a config asking for more is
refused when it is read, not when a run runs out of memory or overflows.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, Strict

#: Any finite number (an int is accepted and made a float).
Finite = Annotated[float, Strict(), Field(allow_inf_nan=False)]
#: A finite number > 0.
Positive = Annotated[float, Strict(), Field(gt=0, allow_inf_nan=False)]
#: A finite number >= 0.
NonNegative = Annotated[float, Strict(), Field(ge=0, allow_inf_nan=False)]
#: A number in [0, 1].
Probability = Annotated[float, Strict(), Field(ge=0, le=1, allow_inf_nan=False)]
#: Any whole number.
Integer = Annotated[int, Strict()]
#: A whole number >= 1.
PositiveInt = Annotated[int, Strict(), Field(gt=0)]
#: A whole number >= 0.
NonNegativeInt = Annotated[int, Strict(), Field(ge=0)]
#: The most a :data:`Count` may be: far past what a run draws, far below what
#: overflows a tensor's size or a machine's memory.
MAX_COUNT = 100_000
#: How many of something a component draws or makes: a whole number in [1, MAX_COUNT].
Count = Annotated[int, Strict(), Field(gt=0, le=MAX_COUNT)]
#: A component's seed: a whole number in [0, 2**64), what ``torch.manual_seed`` takes.
Seed = Annotated[int, Strict(), Field(ge=0, lt=2**64)]
#: A true/false switch (``yes``/``no`` and ``1``/``0`` are not booleans).
Switch = Annotated[bool, Strict()]
#: A point ``(x, y)`` in metres.
Point = tuple[Finite, Finite]

__all__ = [
    "MAX_COUNT",
    "Count",
    "Finite",
    "Integer",
    "NonNegative",
    "NonNegativeInt",
    "Point",
    "Positive",
    "PositiveInt",
    "Probability",
    "Seed",
    "Switch",
]
