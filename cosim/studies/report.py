"""The words of the model-fidelity report: verdicts, tables, the legend, report.md.

Every number printed here is a field of a comparison row (:mod:`cosim.studies.compare`)
formatted by one of the ``fmt_*`` functions below, so that a verdict, a table cell and
summary.json cannot disagree: each printed string parses back to the row's float at
its printed precision (tests/unit/studies/test_report_coherence.py checks it).
"""

from __future__ import annotations

import csv

from cosim.studies.deviation import RESOLUTION

__all__ = ["model_names", "is_cell", "verdict_counts", "verdict_sentences", "format_table", "format_claims",
           "format_report", "status_words", "physical_words", "fmt_m", "fmt_mm", "LEGEND",
           "write_trajectories"]


def fmt_m(v: float) -> str:
    """A deviation in a table (m, four significant digits)."""
    return f"{v:.3e}"


def fmt_mm(v: float) -> str:
    """A deviation in a verdict (mm, three significant digits)."""
    return f"{v * 1e3:.3g} mm"


def model_names(scenarios: dict, references: bool = True) -> list[str]:
    """Every model of the comparison in order, with or without the rolling references."""
    out = []
    for b in scenarios.values():
        out += [m for m in b["models"] if m not in out and (references or m != b["reference"])]
    return out


def is_cell(block: dict, model: str, key: str) -> bool:
    """Whether (scenario ``block``, ``model``) is a cell of the ``key`` figure, in the
    verdicts and the heat map alike: of ``max_dev_m`` every model but the rolling
    reference; of ``physical_max_dev_m``, where there is a physical ball, every model
    but that ball's own plant."""
    if key == "physical_max_dev_m":
        p = block.get("physical") or {}
        return p.get("outcome") is not None and p.get("plant") != model
    return model != block["reference"]


def verdict_counts(scenarios: dict, tol: float) -> dict:
    """Per model (the reference of a scenario aside), the cells of its verdict.

    Returns
    -------
    dict
        model -> ``{"rolling": {"within", "beyond", "unresolved", "failed"},
        "physical": {"within", "beyond", "failed"}, "reference_in": [scenario, ...]}``;
        each a list of ``(scenario, value)`` (``failed``: of scenario names). Rolling: a
        resolved ``max_dev_m`` at most ``tol`` is within, above it beyond; a cell that is
        not resolved is counted as neither; a scenario whose rolling reference the model
        is counts in ``reference_in``. Physical: ``physical_max_dev_m`` at most ``tol``
        or above it, in the scenarios that have a physical ball (the rolling reference
        included).
    """
    out = {}
    for m in model_names(scenarios):
        roll = {"within": [], "beyond": [], "unresolved": [], "failed": []}
        phys = {"within": [], "beyond": [], "failed": []}
        as_ref = []
        for s, b in scenarios.items():
            r = b["models"].get(m)
            if r is None:
                continue
            if m == b["reference"]:
                as_ref.append(s)
            elif "max_dev_m" not in r:
                roll["failed"].append(s)
            else:
                v = r["max_dev_m"]
                key = ("unresolved" if not r["resolved"] else "within" if v <= tol
                       else "beyond")
                roll[key].append((s, v))
            if not is_cell(b, m, "physical_max_dev_m"):
                continue
            if r.get("physical_max_dev_m") is None:
                phys["failed"].append(s)
            else:
                v = r["physical_max_dev_m"]
                phys["within" if v <= tol else "beyond"].append((s, v))
        out[m] = {"rolling": roll, "physical": phys, "reference_in": as_ref}
    return out


def _worst(cells) -> str:
    return ", ".join(f"{s} ({fmt_mm(v)})" for s, v in sorted(cells, key=lambda c: -c[1]))


def verdict_sentences(counts: dict, tol: float) -> dict[str, str]:
    """One sentence per model from :func:`verdict_counts`; the only figures it names are
    ``max_dev_m`` (rolling) and ``physical_max_dev_m`` (physical) of its cells."""
    band = f"{tol * 1e3:g} mm"
    out = {}
    for m, c in counts.items():
        r, p = c["rolling"], c["physical"]
        n = sum(len(r[k]) for k in ("within", "beyond", "unresolved", "failed"))
        parts = []
        if c["reference_in"]:
            parts.append(f"the rolling reference in {len(c['reference_in'])} scenarios")
        if n:
            text = (f"within {band} of the rolling reference in {len(r['within'])} of {n}"
                    f" scenarios, beyond it in {len(r['beyond'])}")
            if r["beyond"]:
                text += f" ({_worst(r['beyond'])})"
            parts.append(text + f", not resolved in {len(r['unresolved'])}")
        text = f"{m}: " + "; ".join(parts)
        np_ = sum(len(p[k]) for k in ("within", "beyond", "failed"))
        if np_:
            text += (f"; within {band} of the physical ball in {len(p['within'])} of {np_}, "
                     f"beyond it in {len(p['beyond'])}")
            if p["beyond"]:
                text += f" ({_worst(p['beyond'])})"
        if r["failed"]:
            text += f"; its run failed in {', '.join(r['failed'])}"
        out[m] = text + "."
    return out


def status_words(row: dict) -> str:
    """What became of a run, in words: "ok", "left the plate at t = 0.42 s", ..."""
    st, at = row.get("status", "ok"), row.get("status_at_s")
    when = "" if at is None else f" at t = {at:.3f} s"
    return {"ok": "ok", "off-plate": f"left the plate{when}", "ended": f"ended{when}",
            "contact-lost": f"contact lost{when}", "slip": f"slipped{when}"}.get(
                st, f"failed{when}")


def physical_words(p: dict | None) -> str:
    """What the physical ball does, in a sentence ("" where the scenario has none)."""
    if not p:
        return ""
    if p.get("outcome") is None:
        return f"The physical ball (`{p['plant']}`) could not be run: {p.get('error')}."
    events = []  # (time, words), told in the order they happen
    if p["lift_off_at_s"] is not None:
        events.append((p["lift_off_at_s"], f"lifts off at t = {p['lift_off_at_s']:.3f} s"))
        if p["landed_at_s"] is not None:
            events.append((p["landed_at_s"], f"lands at t = {p['landed_at_s']:.3f} s"))
    if p["slip_at_s"] is not None:
        events.append((p["slip_at_s"], f"slides from t = {p['slip_at_s']:.3f} s"))
    if p["off_plate_at_s"] is not None:
        events.append((p["off_plate_at_s"],
                       f"leaves the plate at t = {p['off_plate_at_s']:.3f} s"))
    parts = [w for _, w in sorted(events)] or ["rolls throughout"]
    if p["lift_off_at_s"] is not None and p["landed_at_s"] is None and \
            p["off_plate_at_s"] is None:
        parts.append("and is still in flight at the end")
    if p["outcome"] == "rolls":
        return f"The physical ball (`{p['plant']}`) rolls throughout."
    text = f"The physical ball (`{p['plant']}`) {p['outcome']}: it " + ", ".join(parts)
    if p["max_height_m"] > 0:
        text += f"; it flies up to {p['max_height_m'] * 1e3:.3g} mm above the plate"
    return text + "."


def _split_words(row: dict, headline: str) -> str:
    at = row.get("sensor_split_at_s")
    if headline != "closed loop" or at is None or at > row["window_s"][1]:
        return ""
    return f"readings part at t = {at:.3f} s"


def _window(w) -> str:
    return f"[{w[0]:g}, {w[1]:.3f}]"


LEGEND = (
    "**How to read this.** `max_dev_m` is the largest distance of a model's ball from the "
    "rolling reference's ball at the same ticks, over the row's window `window_s` = "
    "[t0, t1]: from the start until the first of the reference's lift-off or slip (after "
    "which the rolling assumption is no longer physics), either ball reaching the plate's "
    "edge, or the stop time. Its headline kind says which runs are compared: *closed "
    "loop*, the scenario as it runs (the open-loop experiments, the LQR loops and Ker's "
    "touch-panel loops), or *shared motion*, where each model is driven by the "
    "reference's recorded plate motion (Rentsch's camera loops, whose quantised readings "
    "make closed loops part). `reference_uncertainty_m` is the reference's own numerical "
    "error over the same window and by the same kind of run (the reference once more at "
    "twice its solver steps, Richardson-extrapolated); `coupling_uncertainty_m` is the "
    "co-simulation's own error, what the 1 ms coupling alone moves the ball (the "
    "scenario's loop on the reference's analytic twin at 1 ms and 2 ms, every period "
    "the same in seconds, Richardson-extrapolated for its first order); a deviation is "
    f"*resolved* when it is at least {RESOLUTION:g} times their sum, and a cell that is not "
    "resolved (hatched) is counted neither within nor beyond the tolerance. A closed loop that parts at a "
    "differing sensor reading inside the window is marked with a dot. "
    "`physical_max_dev_m` is the distance from the *physical ball* (unilateral contact: it "
    "may lift off, fly and slide), by the same headline kind, over `physical_window_s`, "
    "from 0 until either ball leaves the plate or the run ends; it measures whether the "
    "rolling assumption holds, not numerics, and has no `resolved`.")


def format_table(block: dict, scenario: str) -> str:
    """The scenario's rows as plain text (the CLI prints it)."""
    ref, head = block["reference"], block.get("headline", "closed loop")
    lines = [f"scenario {scenario}: max_dev_m of the ball from '{ref}' ({head})"]
    if block.get("physical"):
        lines.append(physical_words(block["physical"]))
    lines.append(f"{'model':<16} {'max_dev_m':>10} {'window_s':>16} {'ref. error':>10} "
                 f"{'coupling':>10} {'resolved':>8} {'physical':>10} {'final err':>10}  status")
    for name, r in block["models"].items():
        if "max_dev_m" not in r:
            lines.append(f"{name:<16} failed: {r['error']}")
            continue
        res = "-" if r["resolved"] is None else "yes" if r["resolved"] else "no"
        unc = r["reference_uncertainty_m"]
        phys = r.get("physical_max_dev_m")
        extra = _split_words(r, head)
        cu = r.get("coupling_uncertainty_m")
        lines.append(f"{name:<16} {fmt_m(r['max_dev_m']):>10} {_window(r['window_s']):>16} "
                     f"{'-' if unc is None else fmt_m(unc):>10} "
                     f"{'-' if cu is None else fmt_m(cu):>10} {res:>8} "
                     f"{'-' if phys is None else fmt_m(phys):>10} "
                     f"{fmt_m(r['final_error_m']):>10}  {status_words(r)}"
                     + (f"; {extra}" if extra else ""))
    return "\n".join(lines)


def format_claims(claims) -> str:
    lines = []
    for c in claims:
        nums = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                         for k, v in c["numbers"].items())
        word = {True: "agrees", False: "DISAGREES", None: "not checkable"}[c["holds"]]
        lines.append(f"[{word}] {c['claim']}: {nums}")
    return "\n".join(lines)


def _cell(v, f=fmt_m) -> str:
    return "-" if v is None else f(v)


def _error_bars(block: dict) -> str:
    """One sentence: the reference's own error and the coupling's, side by side."""
    ref, cu = block.get("reference_uncertainty_m"), block.get("coupling_uncertainty_m")
    a = ("The reference's own numerical error is " + fmt_m(ref) + " m" if ref is not None
         else "The reference has no error bar of its own")
    b = (f"the 1 ms coupling's own error, measured on `{block.get('coupling_twin')}` at "
         f"1 ms and 2 ms, is {fmt_m(cu)} m" if cu is not None
         else "the coupling's own error was not measured")
    return f"{a}; {b} (over the reference's window)."


def _section(s: str, block: dict, plots: bool, plotted) -> list[str]:
    head = block.get("headline", "closed loop")
    out = [f"## {s}", ""]
    if block.get("physical"):
        out += [physical_words(block["physical"]), ""]
    out += [block["description"] + ".", "",
            f"Rolling reference: `{block['reference']}`; headline: {head}. "
            f"Paper: {block['paper_claim']}.", "", _error_bars(block), ""]
    if block.get("status", "ok") != "ok":
        out += [f"**The scenario failed**: {block['error']}", ""]
    out += ["| model | max_dev_m [m] | window_s [s] | reference_uncertainty_m [m] | "
            "coupling_uncertainty_m [m] | resolved | physical_max_dev_m [m] | "
            "physical_window_s [s] | rms_dev_m [m] | final_error_m [m] | max angle [rad] | "
            "settling [s] | status |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    others = []
    for m, r in block["models"].items():
        if "max_dev_m" not in r:
            out.append(f"| {m} | - | - | - | - | - | - | - | - | - | - | - | "
                       f"failed: {r['error']} |")
            continue
        settle = r.get("settling_time_s", "-")
        settle = "never" if settle is None else (
            f"{settle:.2f}" if isinstance(settle, float) else settle)
        res = "-" if r["resolved"] is None else "yes" if r["resolved"] else "**no**"
        pw = r.get("physical_window_s")
        words = status_words(r)
        split = _split_words(r, head)
        if split:
            words += f"; {split}"
        if r.get("shared_motion_status", "ok") != "ok":
            words += "; on the shared motion " + status_words(
                {"status": r["shared_motion_status"],
                 "status_at_s": r["shared_motion_status_at_s"]})
        out.append(f"| {m} | {fmt_m(r['max_dev_m'])} | {_window(r['window_s'])} | "
                   f"{_cell(r['reference_uncertainty_m'])} | "
                   f"{_cell(r.get('coupling_uncertainty_m'))} | {res} | "
                   f"{_cell(r.get('physical_max_dev_m'))} | "
                   f"{'-' if pw is None else _window(pw)} | {fmt_m(r['rms_dev_m'])} | "
                   f"{fmt_m(r['final_error_m'])} | {r['max_abs_angle_rad']:.4f} | {settle} | "
                   f"{words} |")
        if any(k in r for k in ("max_dev_after_window_m", "closed_loop_max_dev_m")):
            others.append((m, r))
    if others:
        out += ["", "Other figures (not the headline): the distance after the window and, "
                "where a sensor closes the loop, the closed loops until their first "
                "differing reading.", "",
                "| model | max_dev_after_window_m [m] | closed_loop_max_dev_m [m] | "
                "sensor_split_at_s [s] | closed_loop_max_dev_before_split_m [m] |",
                "|---|---|---|---|---|"]
        for m, r in others:
            at = r.get("sensor_split_at_s")
            split = "-" if "sensor_split_at_s" not in r else "never" if at is None \
                else f"{at:.3f}"
            out.append(f"| {m} | {_cell(r.get('max_dev_after_window_m'))} | "
                       f"{_cell(r.get('closed_loop_max_dev_m'))} | {split} | "
                       f"{_cell(r.get('closed_loop_max_dev_before_split_m'))} |")
    if plots and (plotted is None or s in plotted):
        out += ["", f"![{s}]({s}.png)"]
    out.append("")
    return out


def format_report(summary: dict, plots: bool = True, plotted=None) -> str:
    """report.md: the figure and its legend, the verdicts, what the physical ball does,
    one section per scenario, Rentsch's §4.1 claims."""
    out = ["# Model fidelity report", ""]
    if plots:
        out += ["![summary](summary.png)", ""]
    out += [LEGEND, ""]
    out += [f"- {v}" for v in summary.get("verdicts", {}).values()]
    phys = [(s, b["physical"]) for s, b in summary["scenarios"].items() if b.get("physical")]
    if phys:
        out += ["", "What the physical ball does:", ""]
        out += [f"- {s}: {physical_words(p)}" for s, p in phys]
    out += ["", f"Wall time {summary['wall_s']:.1f} s with {summary['jobs']} job(s).", ""]
    for s, block in summary["scenarios"].items():
        out += _section(s, block, plots, plotted)
    if summary["claims"]:
        out += ["## Rentsch §4.1 claims", ""]
        for c in summary["claims"]:
            nums = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                             for k, v in c["numbers"].items())
            word = {True: "agrees", False: "disagrees",
                    None: "not checkable (the ball left the plate before)"}[c["holds"]]
            out.append(f"- **{word}**: {c['claim']} ({nums})")
        out.append("")
    return "\n".join(out)


def write_trajectories(path, runs):
    """DIR/trajectories/NAME.csv: time, the set-point and every model's u, v."""
    import numpy as np
    names = list(runs)
    first = runs[names[0]]
    n = len(first["time"])
    # by columns of Python floats (a numpy item taken one at a time costs more than its
    # formatting); a run that ended early leaves its cells empty
    cols = [[f"{t:.6f}" for t in np.asarray(first["time"]).tolist()],
            np.asarray(first["u_ref"]).tolist(), np.asarray(first["v_ref"]).tolist()]
    for m in names:
        r = runs[m]
        k = min(len(r["time"]), n)
        for c in ("u", "v"):
            cols.append(np.asarray(r[c][:k]).tolist() + [""] * (n - k))
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "u_ref", "v_ref"] + [f"{m}.{c}" for m in names for c in ("u", "v")])
        w.writerows(zip(*cols))
