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
Physical quantities have types of their own (:data:`Speed`, :data:`Duration`,
:data:`Energy`, :data:`Point`, ...), each with a sensible range: a component
states every option's range by its type (or narrows one with
``Annotated[Positive, Interval(le=10.0)]``), and ``adaptsamp list`` and
``adaptsamp schema`` show it.
"""

from __future__ import annotations

from typing import Annotated

from annotated_types import Interval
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

# Physical quantities. Each has a range far past any robot, sensor or site and far
# inside what a run computes without overflow (its maps are float32, at most 3.4e38),
# so a config asking for more is refused at its key when it is read.
#: The largest coordinate, in metres: 10,000 km from the origin (UTM northings included).
MAX_COORDINATE = 1e7
#: The longest distance, in metres.
MAX_DISTANCE = 1e7
#: The highest speed, in m/s (a fast fixed-wing UAV flies at 30).
MAX_SPEED = 100.0
#: The highest acceleration or deceleration, in m/s^2 (10 g).
MAX_ACCELERATION = 100.0
#: The longest duration, in seconds (11.6 days).
MAX_DURATION = 1e6
#: The most energy, in joules (a car's battery holds 2e8).
MAX_ENERGY = 1e10
#: The most power, in watts.
MAX_POWER = 1e6
#: The largest weight, rate or tolerance a component is given (an acquisition's alpha).
MAX_WEIGHT = 1e6
#: The largest magnitude of a field's value, of a variance of one, or of a threshold on
#: them, in the field's own units.
MAX_MAGNITUDE = 1e12

#: A coordinate in metres, within [-MAX_COORDINATE, MAX_COORDINATE].
Coordinate = Annotated[
    float, Strict(), Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE, allow_inf_nan=False)
]
#: A point ``(x, y)`` in metres, each coordinate within [-MAX_COORDINATE, MAX_COORDINATE].
Point = tuple[Coordinate, Coordinate]
#: A distance in metres, in (0, MAX_DISTANCE].
Distance = Annotated[Positive, Field(le=MAX_DISTANCE)]
#: A distance in metres, in [0, MAX_DISTANCE].
NonNegativeDistance = Annotated[NonNegative, Field(le=MAX_DISTANCE)]
#: A speed in m/s, in (0, MAX_SPEED].
Speed = Annotated[Positive, Field(le=MAX_SPEED)]
#: An acceleration in m/s^2, in (0, MAX_ACCELERATION].
Acceleration = Annotated[Positive, Field(le=MAX_ACCELERATION)]
#: A duration in seconds, in (0, MAX_DURATION].
Duration = Annotated[Positive, Field(le=MAX_DURATION)]
#: A duration in seconds, in [0, MAX_DURATION].
NonNegativeDuration = Annotated[NonNegative, Field(le=MAX_DURATION)]
#: An energy in joules, in (0, MAX_ENERGY].
Energy = Annotated[Positive, Field(le=MAX_ENERGY)]
#: An energy in joules (or joules per metre), in [0, MAX_ENERGY].
NonNegativeEnergy = Annotated[NonNegative, Field(le=MAX_ENERGY)]
#: A power in watts, in (0, MAX_POWER].
Power = Annotated[Positive, Field(le=MAX_POWER)]
#: A power in watts, in [0, MAX_POWER].
NonNegativePower = Annotated[NonNegative, Field(le=MAX_POWER)]
#: A weight in [-MAX_WEIGHT, MAX_WEIGHT] (an information function's alpha and beta).
Weight = Annotated[Finite, Field(ge=-MAX_WEIGHT, le=MAX_WEIGHT)]
#: A weight, rate or threshold in (0, MAX_WEIGHT].
PositiveWeight = Annotated[Positive, Field(le=MAX_WEIGHT)]
#: A weight, rate or threshold in [0, MAX_WEIGHT].
NonNegativeWeight = Annotated[NonNegative, Field(le=MAX_WEIGHT)]
#: A field's value (an offset, a level) in [-MAX_MAGNITUDE, MAX_MAGNITUDE].
Magnitude = Annotated[Finite, Field(ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)]
#: A field's value, a variance of one or a threshold on them, in (0, MAX_MAGNITUDE].
PositiveMagnitude = Annotated[Positive, Field(le=MAX_MAGNITUDE)]
#: A field's value or a variance of one, in [0, MAX_MAGNITUDE].
NonNegativeMagnitude = Annotated[NonNegative, Field(le=MAX_MAGNITUDE)]
#: How many of something, or how often, in [0, MAX_COUNT] (0: never).
NonNegativeCount = Annotated[int, Strict(), Field(ge=0, le=MAX_COUNT)]

__all__ = [
    "MAX_ACCELERATION",
    "MAX_COORDINATE",
    "MAX_COUNT",
    "MAX_DISTANCE",
    "MAX_DURATION",
    "MAX_ENERGY",
    "MAX_MAGNITUDE",
    "MAX_POWER",
    "MAX_SPEED",
    "MAX_WEIGHT",
    "Acceleration",
    "Coordinate",
    "Count",
    "Distance",
    "Duration",
    "Energy",
    "Finite",
    "Integer",
    "Interval",
    "Magnitude",
    "NonNegative",
    "NonNegativeCount",
    "NonNegativeDistance",
    "NonNegativeDuration",
    "NonNegativeEnergy",
    "NonNegativeInt",
    "NonNegativeMagnitude",
    "NonNegativePower",
    "NonNegativeWeight",
    "Point",
    "Positive",
    "PositiveInt",
    "PositiveMagnitude",
    "PositiveWeight",
    "Power",
    "Probability",
    "Seed",
    "Speed",
    "Switch",
    "Weight",
]
