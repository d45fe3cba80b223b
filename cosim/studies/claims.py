"""Rentsch's claims of §4.1, checked with numbers from compare-models' runs.

Each check returns {"claim", "holds", "numbers"}; "holds" is the simulation's verdict,
reported as it comes out (a claim the simulation disagrees with says so), None where
the ball left the plate before the moment the claim is about.
"""

from __future__ import annotations

import numpy as np


#: the two-pulse wave of the §4.1 experiments ends at 2 sdur = 2 s; "after the wave" is
#: read 50 ms later (the runs may leave the plate before their stop time)
AFTER_WAVE_S = 2.05


def _after_wave(run) -> float | None:
    """u_dot just after the wave, None when the ball left the plate before."""
    t = np.asarray(run["time"])
    if t[-1] < AFTER_WAVE_S - 1e-9:
        return None
    return float(run["u_dot"][int(np.searchsorted(t, AFTER_WAVE_S - 1e-9))])


def _dev(a, b, n=None):
    """max |u_a - u_b| over the first ``n`` ticks (default: while both are on the plate)."""
    n = min(len(a["u"]), len(b["u"]), n or len(a["u"]))
    return float(np.abs(np.asarray(a["u"][:n]) - np.asarray(b["u"][:n])).max())


def _common(*runs) -> int:
    """The ticks every run covers: claims that compare two gaps compare them over the
    same time, even where a ball left the plate early."""
    return min(len(r["u"]) for r in runs)


def rentsch_41(runs: dict, where: str, nonlinear: str, linear: str) -> list[dict]:
    """``runs[scenario][model]`` -> recorded columns (dicts of arrays)."""
    out = []

    def get(s, m):
        return runs.get(f"{where}-{s}", {}).get(m)

    a, b = get("step", nonlinear), get("step", linear)
    a0, b0 = get("step-u0.0", nonlinear), get("step-u0.0", linear)
    if all(x is not None for x in (a, b, a0, b0)):
        n = _common(a, b, a0, b0)
        d6, d0 = _dev(a, b, n), _dev(a0, b0, n)
        out.append({"claim": f"{where}: the centrifugal term u*alpha'^2 separates the "
                             f"non-linear from the linearised step response when u(0) != 0 "
                             f"(Fig 4.5)",
                    "holds": bool(d6 > 3 * d0),
                    "numbers": {"max_dev_u0_0.6_m": d6, "max_dev_u0_0_m": d0,
                                "over_s": float(a["time"][n - 1]),
                                "ratio": d6 / d0 if d0 > 0 else None,
                                "models": [nonlinear, linear]}})
    a, b = get("wave", nonlinear), get("wave", linear)
    if a is not None and b is not None:
        vn, vl = _after_wave(a), _after_wave(b)
        out.append({"claim": f"{where}: after the two-pulse wave the linearised ball stops "
                             f"while the non-linear one keeps rolling (Fig 4.7)",
                    "holds": None if vn is None or vl is None else
                    bool(abs(vl) < 0.01 * abs(vn) and abs(vn) > 0.05),
                    "numbers": {"u_dot_end_nonlinear_m_s": vn, "u_dot_end_linear_m_s": vl,
                                "models": [nonlinear, linear]}})
    a4 = get("wave-u0.4", nonlinear)
    if a is not None and a4 is not None:
        v6, v4 = _after_wave(a), _after_wave(a4)
        out.append({"claim": f"{where}: with u(0) = 0.4 m instead of 0.6 m the ball rolls "
                             f"the opposite way after the transient (Fig 4.9)",
                    "holds": None if v6 is None or v4 is None else
                    bool(np.sign(v6) == -np.sign(v4) and v4 != 0),
                    "numbers": {"u_dot_end_u0_0.6_m_s": v6, "u_dot_end_u0_0.4_m_s": v4,
                                "model": nonlinear}})
    a10 = get("wave-10deg", nonlinear)
    b10 = get("wave-10deg", linear)
    if a is not None and b is not None and a10 is not None and b10 is not None:
        n = _common(a, b, a10, b10)
        d20, d10 = _dev(a, b, n), _dev(a10, b10, n)
        out.append({"claim": f"{where}: halving the amplitude (20 -> 10 deg) shrinks the "
                             f"non-linear/linear gap more than in proportion (Fig 4.8)",
                    "holds": bool(d10 < 0.5 * d20),
                    "numbers": {"max_dev_20deg_m": d20, "max_dev_10deg_m": d10,
                                "over_s": float(a["time"][n - 1]),
                                "models": [nonlinear, linear]}})
    return out
