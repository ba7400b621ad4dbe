"""Errors a user can cause, and the checks that raise them. InputError is a ValueError subclass, so
callers may catch either."""

import math
import numbers


class InputError(ValueError):
    """An input outside its allowed range; the message names the input and the range."""


class YarnStrainOutOfRange(InputError):
    """The inlay yarn was stretched beyond the last point of its force-strain data."""


class ConvergenceError(RuntimeError):
    """The solver did not reach equilibrium; no result is returned."""


class WallTimeExceeded(ConvergenceError):
    """The work was stopped at its wall-time limit (max_wall_time_s, --max-wall-time); no result is returned."""


class InvalidTrial(ArithmeticError):
    """An item of the System cannot be evaluated at a trial state (a folded tissue, a fabric node whose ray
    misses the skin): Newton's line search refuses the state."""


def _as_number(name, value):
    """float(value) for a real number (not a bool, not a string), else InputError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"{name} must be a number, got {value!r} ({type(value).__name__})")
    return float(value)


def check_positive(name, value, *, upper=None, unit=""):
    """Return ``float(value)`` if finite and > 0 (and <= upper), else raise InputError."""
    v = _as_number(name, value)
    allowed = f"in (0, {upper:g}]" if upper is not None else "> 0"
    if not math.isfinite(v) or v <= 0 or (upper is not None and v > upper):
        raise InputError(f"{name} must be finite and {allowed} {unit}".rstrip() + f", got {value!r}")
    return v


def check_whole(name, value, low, high=None):
    """Return ``int(value)`` if it is a whole number in [low, high] (high None: no upper bound), else
    raise InputError. A bool is not a number here, nor is a string."""
    allowed = f"a whole number >= {low}" if high is None else f"a whole number in [{low}, {high}]"
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    ok = ok and math.isfinite(value) and int(value) == value
    ok = ok and value >= low and (high is None or value <= high)
    if not ok:
        raise InputError(f"{name} must be {allowed}, got {value!r}")
    return int(value)


def check_range(name, value, low, high, *, unit="", low_open=False, high_open=False):
    """Return ``float(value)`` if finite and within [low, high] (open ends as asked), else raise."""
    v = _as_number(name, value)
    ok = v == v and (v > low if low_open else v >= low) and (v < high if high_open else v <= high)
    if not ok:
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        raise InputError(f"{name} must lie in {lb}{low:g}, {high:g}{hb}" + (f" {unit}" if unit else "") + f", got {value!r}")
    return v
