"""Typed settings: one parser for the numbers and flags every component accepts.

Settings arrive typed from Python (``{"mass": 0.1, "damped": False}``) or as
strings from a file or the command line (``"0.1"``, ``"false"``); both go through these
functions, so a component never parses a value itself.
"""

from __future__ import annotations

import math

from cosim.core.errors import ConfigurationError

__all__ = ["parse_bool", "parse_float", "parse_int", "check_keys"]

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


def parse_bool(key: str, value, component: str = "plant") -> bool:
    """``value`` (bool, 0/1 or one of true/false/yes/no/on/off) as a bool.

    Raises
    ------
    ConfigurationError
        naming ``component`` and ``key`` when the value is none of these.
    """
    if isinstance(value, bool):
        return value
    if isinstance(value, (int, float)) and value in (0, 1):
        return bool(value)
    t = str(value).strip().lower()
    if t in _TRUE:
        return True
    if t in _FALSE:
        return False
    raise ConfigurationError(component, f"{key}={value!r}", variable=key,
                             expected="true or false")


def parse_float(key: str, value, component: str = "plant", *, finite: bool = False) -> float:
    """``value`` (a number or its text) as a float in SI units.

    Raises
    ------
    ConfigurationError
        naming ``component`` and ``key`` for text that is not a number, a bool, or
        (``finite=True``) an infinite or NaN value.
    """
    if isinstance(value, bool):
        raise ConfigurationError(component, f"{key}={value!r} is not a number", variable=key,
                                 expected="a number in SI units")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigurationError(component, f"{key}={value!r} is not a number", variable=key,
                                 expected="a number in SI units") from None
    if math.isnan(x) or (finite and not math.isfinite(x)):
        raise ConfigurationError(component, f"{key}={value!r}", variable=key,
                                 expected="a finite number in SI units")
    return x


def parse_int(key: str, value, component: str = "plant", *, minimum: int = 1) -> int:
    """``value`` as an integer >= ``minimum`` (``2``, ``2.0`` and ``"2"`` are accepted)."""
    try:
        x = float(value)
        ok = x == int(x) and int(x) >= minimum and not isinstance(value, bool)
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ConfigurationError(component, f"{key}={value!r}", variable=key,
                                 expected="a positive integer" if minimum == 1
                                 else f"an integer >= {minimum}")
    return int(x)


def check_keys(settings: dict, allowed, component: str) -> None:
    """Refuse the first key of ``settings`` (sorted) that is not in ``allowed``."""
    unknown = sorted(set(settings) - set(allowed))
    if unknown:
        raise ConfigurationError(component, f"unknown setting '{unknown[0]}'",
                                 variable=unknown[0],
                                 expected="one of: " + ", ".join(allowed))
