"""Errors a user can cause. All are ValueError subclasses so callers may catch either."""


class InputError(ValueError):
    """An input outside its allowed range; the message names the input and the range."""


class YarnStrainOutOfRange(InputError):
    """The inlay yarn was stretched beyond the last point of its force-strain data."""


class ConvergenceError(RuntimeError):
    """The solver did not reach equilibrium; no result is returned."""


def check_positive(name, value, *, upper=None, unit=""):
    """Return ``float(value)`` if finite and > 0 (and <= upper), else raise InputError."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    allowed = f"in (0, {upper:g}]" if upper is not None else "> 0"
    if not (v == v) or v in (float("inf"), float("-inf")) or v <= 0 or (upper is not None and v > upper):
        raise InputError(f"{name} must be finite and {allowed} {unit}".rstrip() + f", got {value!r}")
    return v


def check_range(name, value, low, high, *, unit="", low_open=False, high_open=False):
    """Return ``float(value)`` if finite and within [low, high] (open ends as asked), else raise."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    ok = v == v and (v > low if low_open else v >= low) and (v < high if high_open else v <= high)
    if not ok:
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        raise InputError(f"{name} must lie in {lb}{low:g}, {high:g}{hb} {unit}, got {value!r}".rstrip())
    return v
