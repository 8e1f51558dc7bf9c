"""Argument checks shared by the core modules; each raises ValueError whose message starts with
the argument's name, e.g. "tension must be in [-1, 1], got nan"."""

from __future__ import annotations

import math
from numbers import Real


def real(value: object, name: str) -> float:
    """``value`` as a float (ints too large for a float become ±inf); bools are not numbers here."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def finite(value: object, name: str) -> float:
    """A finite real number."""
    number = real(value, name)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {number!r}")
    return number


def positive(value: object, name: str) -> float:
    """A finite real number > 0."""
    number = real(value, name)
    # NaN fails the comparison, so it is reported here too.
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"{name} must be > 0 and finite, got {number!r}")
    return number


def in_range(
    value: object,
    name: str,
    low: float = -math.inf,
    high: float = math.inf,
    open_low: bool = False,
    open_high: bool = False,
) -> float:
    """A finite real number in [low, high] (open at either end on request)."""
    number = real(value, name)
    above = number > low if open_low else number >= low
    below = number < high if open_high else number <= high
    # NaN fails both comparisons, so it is reported with the range it is not in.
    if not (math.isfinite(number) and above and below):
        if math.isinf(low) and math.isinf(high):
            raise ValueError(f"{name} must be finite, got {number!r}")
        interval = f"{'(' if open_low else '['}{low:g}, {high:g}{')' if open_high else ']'}"
        raise ValueError(f"{name} must be in {interval}, got {number!r}")
    return number


def choice(value: object, name: str, choices: tuple[str, ...]) -> str:
    """One of ``choices``."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return str(value)
