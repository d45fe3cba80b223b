"""How far one run's ball is from another's: the numbers of a comparison row.

Every figure here is a plain function of records (column name -> array), so that the
report, its figure, summary.json and sweeps compute each one once and the same way:

* the **headline** ``max_dev_m``: the largest distance of the ball position (u, v) from
  the reference's at the same ticks over the row's window ``window_s`` = [t0, t1]. The
  window ends at the first of: the rolling reference's lift-off or slip (its contact
  assumption breaks: after that neither ball is physics), either ball reaching the
  plate's edge (the records end there), the stop time. A reference with unilateral
  contact (the physical ball) is physics throughout: its window runs to the end.
* the reference's own numerical error ``reference_uncertainty_m``: the distance between
  the reference and the same run at twice the solver steps over the *same* window, made
  by the same kind of run as the headline, Richardson-extrapolated
  (difference / (1 - 2^-p), p the reference's convergence order).
* the co-simulation's own error ``coupling_uncertainty_m``: the distance between the
  scenario's closed loop on the cheapest twin of the reference (an analytic plant) at
  the base step h and at 2h (every period and delay the same in seconds) over the same
  window, Richardson-extrapolated for the coupling's first order in h (the input held
  over a tick), difference / (2^p - 1): what of a deviation the 1 ms coupling alone
  could make. (At h/2 the estimate is the same in the asymptotic range, which the
  coupling is in from 2 ms down, but the run costs four times the 2h one: the default
  suite's wall time grew by 12-18 % with it, by less than 10 % with 2h.)
* ``resolved``: ``max_dev_m >= RESOLUTION * (reference_uncertainty_m +
  coupling_uncertainty_m)``, exactly.
* the **physical** figures: the distance from the ball with unilateral contact
  (lift-off, slip) from 0 until either ball leaves the plate or the run ends, and what
  that ball does (:func:`physical_outcome`).
"""

from __future__ import annotations

import numpy as np

from cosim.studies.metrics import tracking_metrics

__all__ = ["RESOLUTION", "distance", "assumption_end", "window_length", "headline",
           "uncertainty", "coupling_uncertainty", "COUPLING_ORDER", "richardson",
           "is_resolved", "physical", "physical_outcome",
           "split_tick", "closed_loop_figures", "OUTCOMES"]

#: a deviation counts as a finding only from this many times the reference's own error
RESOLUTION = 2.0
#: the coupling's convergence order in the base step h (a zero-order hold over a tick;
#: tests/validation/test_coupling_error.py observes it)
COUPLING_ORDER = 1

#: what the physical ball does, the worst first ("lifts off": still in flight at the end)
OUTCOMES = ("leaves the plate", "lifts off", "hops and lands", "slides", "rolls")


def distance(run: dict, ref: dict) -> np.ndarray:
    """|p - p_ref| at the ticks both records have (m)."""
    n = min(len(run["time"]), len(ref["time"]))
    return np.hypot(run["u"][:n] - ref["u"][:n], run["v"][:n] - ref["v"][:n])


def assumption_end(case) -> float | None:
    """When a rolling run's contact assumption broke (its ball would lift off or slide),
    None if it held or the run's plant has unilateral contact of its own."""
    if not case or case.status not in ("contact-lost", "slip"):
        return None
    return case.status_at_s


def window_length(time: np.ndarray, n: int, end_s: float | None) -> int:
    """The samples of ``time[:n]`` strictly before ``end_s`` (at least one)."""
    if end_s is None:
        return n
    return max(1, min(n, int(np.searchsorted(time[:n], end_s))))


def headline(run: dict, ref: dict, ref_break_s: float | None) -> dict:
    """The headline figures of ``run`` against ``ref``: ``max_dev_m``, ``rms_dev_m``,
    ``final_dev_m`` (at the window's end) over ``window_s``, and the largest distance
    after the window, ``max_dev_after_window_m``, where the window ends before the
    records do. ``ref_break_s``: when the reference's contact assumption broke."""
    dev = distance(run, ref)
    k = window_length(run["time"], len(dev), ref_break_s)
    w = dev[:k]
    out = {"max_dev_m": float(w.max()), "rms_dev_m": float(np.sqrt(np.mean(w ** 2))),
           "final_dev_m": float(w[-1]),
           "window_s": [float(run["time"][0]), float(run["time"][k - 1])]}
    if k < len(dev):
        out["max_dev_after_window_m"] = float(dev[k:].max())
    return out


def richardson(difference: float, order: int) -> float:
    """The error of a run from its difference to the same run at twice the solver steps,
    for a method of convergence order ``order``: difference / (1 - 2^-order)."""
    return difference / (1.0 - 2.0 ** -order)


def uncertainty(ref: dict, fine: dict, window_s, order: int) -> float:
    """The reference's own error over ``window_s``: ``ref`` against ``fine`` (the same
    run at twice the solver steps, of the same kind as the headline's), extrapolated."""
    dev = distance(ref, fine)
    k = int(np.searchsorted(ref["time"][:len(dev)], window_s[1], side="right"))
    return richardson(float(dev[:max(1, k)].max()), order)


def coupling_uncertainty(at_h: dict, at_2h: dict, window_s) -> float:
    """The coupling's own error over ``window_s`` of the twin's run at h (``at_h``),
    from the same run at 2h (``at_2h``, whose ticks are every other one of h):
    their largest distance at the common ticks / (2^p - 1), p :data:`COUPLING_ORDER`."""
    coarse = {k: np.asarray(v)[::2] for k, v in at_h.items()}
    # the error of the 2h run is difference / (1 - 2^-p); the h run's is 2^p times less
    return uncertainty(coarse, at_2h, window_s, COUPLING_ORDER) * 2.0 ** -COUPLING_ORDER


def is_resolved(max_dev_m: float, uncertainty_m: float | None,
                coupling_m: float | None = None) -> bool:
    """A deviation the numerics can tell from zero: at least RESOLUTION times the
    reference's error and the coupling's together. With no error bar at all (a
    reference without a solver-step knob, no coupling run) every deviation counts."""
    if uncertainty_m is None and coupling_m is None:
        return True
    return max_dev_m >= RESOLUTION * ((uncertainty_m or 0.0) + (coupling_m or 0.0))


def physical(run: dict, phys: dict) -> dict:
    """``physical_max_dev_m`` over ``physical_window_s``: the distance of ``run``'s ball
    from the physical ball's from 0 until either leaves the plate or the run ends."""
    dev = distance(run, phys)
    return {"physical_max_dev_m": float(dev.max()),
            "physical_window_s": [float(run["time"][0]), float(run["time"][len(dev) - 1])]}


def physical_outcome(case) -> dict:
    """What the ball with unilateral contact does in ``case`` (a run of such a plant):
    ``outcome`` (the worst of OUTCOMES that happened), ``lift_off_at_s`` (first tick with
    a gap under the ball), ``landed_at_s`` (first tick in contact again after it),
    ``slip_at_s`` (first tick its contact point slides), ``off_plate_at_s``,
    ``max_height_m`` (the largest gap)."""
    d = case.data
    t = d["time"]
    fly = np.asarray(d.get("gap", np.zeros(len(t)))) > 0.0
    lift = landed = None
    if fly.any():
        i = int(np.argmax(fly))
        lift = float(t[i])
        back = np.flatnonzero(~fly[i:])
        landed = float(t[i + back[0]]) if len(back) else None
    off = case.ended_at_s if case.ended == "off-plate" else None
    slip = case.contact.get("slip_at_s")
    outcome = ("leaves the plate" if off is not None else
               "lifts off" if lift is not None and landed is None else
               "hops and lands" if lift is not None else
               "slides" if slip is not None else "rolls")
    return {"outcome": outcome, "lift_off_at_s": lift, "landed_at_s": landed,
            "slip_at_s": slip, "off_plate_at_s": off,
            "max_height_m": float(np.max(d["gap"])) if "gap" in d and len(t) else 0.0}


def split_tick(run: dict, ref: dict) -> int | None:
    """The first tick at which the two runs' sensor readings differ (None: never, or no
    sensor)."""
    if "u_meas" not in run or "u_meas" not in ref:
        return None
    n = min(len(run["time"]), len(ref["time"]))
    differ = np.flatnonzero((run["u_meas"][:n] != ref["u_meas"][:n])
                            | (run["v_meas"][:n] != ref["v_meas"][:n]))
    return int(differ[0]) if len(differ) else None


def closed_loop_figures(run: dict, ref: dict, tracking: bool) -> dict:
    """The closed loop's own figures of a row, whatever the headline: ``final_error_m``
    (distance from the final set-point), ``max_abs_angle_rad``, ``t_end_s``; where a
    sensor closes the loop, ``closed_loop_max_dev_m`` (the whole run),
    ``sensor_split_at_s`` (the first differing reading) and
    ``closed_loop_max_dev_before_split_m``; with ``tracking`` the scenario's figures of
    merit (settling time, tracking errors)."""
    n = min(len(run["time"]), len(ref["time"]))
    angles = ("theta_x", "theta_y") if "theta_x" in run else ("alpha", "beta")
    end = np.array([run["u_ref"][n - 1], run["v_ref"][n - 1]])
    out = {"final_error_m": float(np.hypot(run["u"][n - 1] - end[0], run["v"][n - 1] - end[1])),
           "max_abs_angle_rad": float(max(np.abs(run[a][:n]).max() for a in angles)),
           "t_end_s": float(run["time"][n - 1])}
    if "u_meas" in run:
        dev = distance(run, ref)
        split = split_tick(run, ref)
        out["closed_loop_max_dev_m"] = float(dev.max())
        out["sensor_split_at_s"] = None if split is None else float(run["time"][split])
        before = dev if split is None else dev[:split]   # split 0: parted at once
        out["closed_loop_max_dev_before_split_m"] = float(before.max()) if len(before) else 0.0
    if tracking:
        m = tracking_metrics(run["time"][:n], run["u"][:n], run["v"][:n], run["u_ref"][:n],
                             run["v_ref"][:n])
        out.update({k: m[k] for k in ("settling_time_s", "max_error_after_2s_m",
                                      "rms_error_m")})
    return out
