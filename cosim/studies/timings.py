"""Named controller timings (the seeds' camera loops) and the text form of a timing.

The presets are :class:`cosim.Timing` keyword arguments for a scenario's controller
(``Scenario.timing``; ``python -m cosim run NAME --timing PRESET[:SPREAD]``, the timing
study's ``--timing``). Rentsch gives averages only (§2.8 "Synchronous versus
Asynchronous Acquisition": an image acquisition averages 180 ms, the centre's
computation takes about 70 ms; synchronous 250 ms, asynchronous 200 ms with a delay of
"approximately 70 ms with regard to the sampling times kT_s"); the spread about them is
a parameter, uniform over whole ticks, our assumption:

- ``rentsch-sync`` (for ``rentsch-sync``, ``rentsch-circle``: the §4.4 controller at
  250 ms, whose command is computed from the previous image and put out at the next
  sample, Fig. 4.30): an acquisition longer than its average makes the command late,
  one shorter cannot make it early (it waits for the sample): latency uniform over
  [0, SPREAD];
- ``rentsch-async`` (for ``rentsch-async``: §4.5 at 200 ms): the command is applied
  70 ms after the image, give or take SPREAD: latency uniform over
  [0.07 - SPREAD, 0.07 + SPREAD]. A timing's latency replaces the delay a controller's
  design puts on its outputs (``output_delay_s``, the 70 ms of rentsch-4.5), so the
  70 ms is not counted twice.

SPREAD defaults to 0.02 s (the 20 ms Rentsch's asynchronous period leaves to the
operating system).
"""

from __future__ import annotations

import math

from cosim.core.errors import ConfigurationError

__all__ = ["PRESETS", "DEFAULT_SPREAD", "preset", "parse_spec", "parse_timing"]

#: the spread (s) of a preset when none is given
DEFAULT_SPREAD = 0.02
#: name -> (what it models, spread -> Timing keyword arguments)
PRESETS = {
    "rentsch-sync": ("Rentsch §4.4 synchronous camera (250 ms): the command up to SPREAD "
                     "late", lambda s: {"latency": ("uniform", 0.0, s)}),
    "rentsch-async": ("Rentsch §4.5 asynchronous camera (200 ms): the command 70 ms after "
                      "the image, +-SPREAD",
                      lambda s: {"latency": ("uniform", round(0.07 - s, 9),
                                             round(0.07 + s, 9))}),
}


def preset(text: str) -> dict:
    """``NAME`` or ``NAME:SPREAD`` -> the preset's :class:`cosim.Timing` keyword
    arguments.

    Examples
    --------
    >>> from cosim.studies.timings import preset
    >>> preset("rentsch-async:0.01")
    {'latency': ('uniform', 0.06, 0.08)}
    """
    name, _, spread = text.partition(":")
    if name not in PRESETS:
        raise ConfigurationError("timing", f"unknown timing preset {name!r}",
                                 variable="timing", expected="one of: " + ", ".join(PRESETS))
    s = _number("timing", f"{name} spread", spread) if spread else DEFAULT_SPREAD
    if not 0.0 <= s <= (0.07 if name == "rentsch-async" else math.inf):
        raise ConfigurationError("timing", f"{name} spread {s:g} s", variable="timing",
                                 expected="a spread in [0, 0.07] s" if name == "rentsch-async"
                                 else "a non-negative spread in s")
    return PRESETS[name][1](s)


def parse_spec(what: str, text: str):
    """A jitter or latency as text -> the form :class:`cosim.Timing` takes: ``0.002``
    (seconds), ``0:0.5,0.001:0.3,0.003:0.2`` (seconds:probability, ...) or
    ``uniform:LO:HI``.

    Examples
    --------
    >>> from cosim.studies.timings import parse_spec
    >>> parse_spec("jitter", "0:0.5,0.001:0.5")
    {0.0: 0.5, 0.001: 0.5}
    >>> parse_spec("latency", "uniform:0:0.003")
    ('uniform', 0.0, 0.003)
    """
    text = str(text).strip()
    if text.startswith("uniform:"):
        parts = text.split(":")
        if len(parts) != 3:
            raise ConfigurationError("timing", f"{what} {text!r}", variable=what,
                                     expected="uniform:LO:HI")
        return ("uniform", _number(what, what, parts[1]), _number(what, what, parts[2]))
    if ":" in text:
        out = {}
        for pair in text.split(","):
            s, sep, p = pair.partition(":")
            if not sep:
                raise ConfigurationError("timing", f"{what} {text!r}", variable=what,
                                         expected="SECONDS:PROBABILITY pairs, comma-separated")
            out[_number(what, what, s)] = _number(what, what, p)
        return out
    return _number(what, what, text)


def parse_timing(jitter="0", latency="0", drop="0", timing: str | None = None) -> dict:
    """The timing study's and ``run``'s options -> :class:`cosim.Timing` keyword
    arguments: a preset (``timing``), over which ``jitter``, ``latency`` and ``drop``
    given as text (:func:`parse_spec`) apply where they are not zero."""
    out = preset(timing) if timing else {}
    if str(jitter).strip() not in ("", "0"):
        out["jitter"] = parse_spec("jitter", jitter)
    if str(latency).strip() not in ("", "0"):
        out["latency"] = parse_spec("latency", latency)
    d = _number("drop", "drop", drop)
    if d:
        out["drop"] = d
    return out


def _number(variable: str, what: str, text) -> float:
    try:
        x = float(text)
    except (TypeError, ValueError):
        raise ConfigurationError("timing", f"{what} {text!r} is not a number",
                                 variable=variable, expected="a number (s)") from None
    if not math.isfinite(x):
        raise ConfigurationError("timing", f"{what} {text!r}", variable=variable,
                                 expected="a finite number")
    return x
