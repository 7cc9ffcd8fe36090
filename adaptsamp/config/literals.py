"""What text is a number: one rule for the config reader and the command line.

A number is written as YAML 1.2's core schema writes one, in ASCII: an integer
(``12``, ``-3``, ``0x1f``, ``0o17``) or a decimal float (``-52.3``, ``1e-6``,
``.5``). Python's ``float()`` reads more (``1_0``, Arabic-Indic or full-width
digits, ``infinity``), which a config file never holds as numbers, so neither
does an option. NaN and the infinities are numbers that are not finite: named
as such (``-inf``), and refused where a finite number is asked for; so is a
literal too large for a float (``1e400``).
"""

from __future__ import annotations

import re

# YAML 1.2 core schema (https://yaml.org/spec/1.2.2/#1032-tag-resolution).
INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
FLOAT = re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)
#: NaN and the infinities as people type them on a command line (``-inf``, ``NaN``).
NOT_FINITE = re.compile(r"^[-+]?\.?(?:inf|infinity|nan)$", re.IGNORECASE)
#: A command-line argument that is a negative number, not an option (``-5.2e1``, ``-inf``).
NEGATIVE = re.compile(
    r"^-(?:(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|\.?(?:inf|infinity|nan))$",
    re.IGNORECASE,
)


class NotANumberError(ValueError):
    """Text that is not a number, or not a finite one; ``str(err)`` says which."""


def finite_float(text: str) -> float:
    """The finite number ``text`` writes.

    Raises:
        NotANumberError: ``not a number: '1_0'``, ``not a finite number: '-inf'``, or
            ``too large for a number: '1e400'``.
    """
    if NOT_FINITE.match(text):
        raise NotANumberError(f"not a finite number: {text!r}")
    if INT.match(text):
        if text.startswith(("0x", "0o")):
            return float(int(text[2:], 16 if text[1] == "x" else 8))
        if len(text) > 400:  # more digits than any float has
            raise NotANumberError(f"too large for a number: {text[:20]!r}...")
        return float(int(text))
    if not FLOAT.match(text):
        raise NotANumberError(f"not a number: {text!r}")
    value = float(text)
    if value in (float("inf"), float("-inf")):
        raise NotANumberError(f"too large for a number: {text!r} (floats end near 1.8e308)")
    return value
