"""``validity-map``: where do the simpler models stay within a tolerance of the reference?

Open loop: the plate tilts by beta = A sin(2 pi f t) (so the ball rolls along u), the
ball starts at rest at u(0) = distance from the pivot. For every grid point the
deviation of each model's ball position from the reference model's is the largest
distance over the horizon. Writes DIR/validity.csv (the raw grid), DIR/<model>.png (heat
maps of log10 deviation over amplitude x frequency, one panel per distance, with the
contour where the deviation reaches the tolerance) and DIR/summary.json.
"""

from __future__ import annotations

import itertools
import math
import time

import numpy as np

from cosim.blocks.sources import Constant, Signal
from cosim.core.artifacts import Outcome
from cosim.core.errors import ConfigurationError, CosimError
from cosim.studies.metrics import MU_DEFAULT, contact_metrics
from cosim.models.motion import tick_motion
from cosim.core.master import Master
from cosim.studies.engine import resolve_jobs
from cosim.studies.parallel import run_jobs
from cosim.models import RENTSCH_BALL
from cosim.plants import registry
from cosim.plants.registry import REGISTRY

HOLLOW = RENTSCH_BALL.settings()


def _run_point(args):
    model, amp, freq, dist, horizon, settings = args
    w = 2 * math.pi * freq
    m = Master()
    beta, rate, acc = tick_motion(lambda t: amp * math.sin(w * t),
                                  lambda t: amp * w * math.cos(w * t), m.h)
    m.add(Signal("plate", {"beta": beta, "beta_dot": rate, "beta_ddot": acc}))
    m.add(Constant("level", {"zero": 0.0}))
    p = m.add(registry.plant(model, {**HOLLOW, **settings, "u0": dist}))
    for port in p.inputs:
        m.connect(f"plate.{port}" if port.startswith("beta") else "level.zero", f"plant.{port}")
    err = None
    record = ["plant.u", "plant.v"] + [f"plant.{c}" for c in ("F_n", "F_t") if c in p.outputs]
    try:
        r = m.run(horizon, record=record)
    except CosimError as exc:
        err, r = str(exc), exc.result
    contact = {}
    if "plant.F_n" in r and len(r):
        mu = float(settings.get("contact.mu", MU_DEFAULT))
        contact = contact_metrics(r.time, r["plant.F_n"], r["plant.F_t"], mu)
    return r["plant.u"].copy(), r["plant.v"].copy(), err, contact


def validity_map(amplitudes, frequencies, distances, models=("reduced", "linear", "linear-di"),
                 reference: str = "full", horizon: float = 5.0, tol: float = 1e-3,
                 out_dir: str | None = None, jobs: int = 1, settings=None,
                 progress: bool = True, plot: bool = True,
                 scheduler: str | None = None) -> Outcome:
    """The deviation of simpler models from ``reference`` over a grid, open loop:
    beta = A sin(2 pi f t), the ball at rest at u(0) = distance.

    Parameters
    ----------
    amplitudes, frequencies, distances : sequence of float
        The grid: tilt amplitudes (rad), frequencies (Hz), initial distances (m).
    models : sequence of str
        The kinematic plate plants to map.
    reference : str
        The reference plant (default full).
    horizon, tol : float
        The horizon (s) and the tolerance (m) of the verdict ``within_tol``.
    out_dir : str, optional
        Write validity.csv, summary.json and a heat map per model there at once (else
        :meth:`Outcome.write`; the command line's default is ``results/validity-map``).
    jobs, scheduler
        Where the runs go (:class:`cosim.studies.engine.Engine`).
    settings : dict, optional
        Plant settings for every model.

    Returns
    -------
    Outcome
        The summary (fractions within the tolerance, counts, wall time);
        ``outcome.data`` the rows of validity.csv.

    Raises
    ------
    ConfigurationError
        For a model that is not a kinematic plate plant.
    """
    settings = dict(settings or {})
    for name in (reference, *models):
        if name not in REGISTRY or REGISTRY[name].input_kind != "kinematic":
            raise ConfigurationError("validity-map", f"model '{name}' cannot be tilted by "
                                     "angles", variable="models",
                                     expected="kinematic plate plants: " + ", ".join(
                                         n for n, e in REGISTRY.items()
                                         if e.input_kind == "kinematic"))
    grid = list(itertools.product(amplitudes, frequencies, distances))
    names = [reference, *[m for m in models if m != reference]]
    tasks = [(m, a, f, d, horizon, settings) for (a, f, d) in grid for m in names]
    t0 = time.perf_counter()
    jobs = resolve_jobs(jobs)
    results = run_jobs(_run_point, tasks, jobs, "validity-map", progress,
                       chunksize=max(1, len(tasks) // (8 * max(jobs, 1))), scheduler=scheduler)
    by = {(t[0], t[1], t[2], t[3]): r for t, r in zip(tasks, results)}
    rows = []
    for (a, f, d) in grid:
        ru, rv, rerr, rc = by[(reference, a, f, d)]
        for m in names[1:]:
            u, v, err, _ = by[(m, a, f, d)]
            n = min(len(u), len(ru))
            dev = float(np.hypot(u[:n] - ru[:n], v[:n] - rv[:n]).max())
            # where the reference's own motion needs the plate to pull the ball (or more
            # friction than mu), the glued models are outside their assumption
            rows.append({"model": m, "amplitude_rad": a, "frequency_hz": f, "distance_m": d,
                         "max_dev_m": dev, "within_tol": dev <= tol,
                         "contact_lost_at_s": rc.get("contact_lost_at_s"),
                         "slip_at_s": rc.get("slip_at_s"),
                         "contact_holds": rc.get("contact_lost_at_s") is None
                         and rc.get("slip_at_s") is None,
                         "status": "ok" if err is None and rerr is None else "failed"})
    wall = time.perf_counter() - t0
    summary = {"reference": reference, "models": names[1:], "horizon_s": horizon,
               "tolerance_m": tol, "amplitudes_rad": list(amplitudes),
               "frequencies_hz": list(frequencies), "distances_m": list(distances),
               "points": len(grid), "runs": len(tasks), "jobs": jobs, "wall_s": wall,
               "fraction_within_tol": {m: float(np.mean([r["within_tol"] for r in rows
                                                         if r["model"] == m]))
                                       for m in names[1:]},
               "fraction_contact_holds": float(np.mean([r["contact_holds"] for r in rows
                                                        if r["model"] == names[1]]))
               if len(names) > 1 else None}
    files = [lambda art: art.table("validity.csv", rows)]
    if plot:
        files += [lambda art, m=m: art.figure(f"{m}.png", lambda p: _plot(
            p, m, rows, amplitudes, frequencies, distances, tol, reference, horizon))
            for m in names[1:]]
    outcome = Outcome(summary, files, data=rows)
    return outcome.finish(out_dir)


def _plot(path, model, rows, amps, freqs, dists, tol, reference, horizon):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(dists), figsize=(3.6 * len(dists) + 1.5, 3.6),
                             squeeze=False, constrained_layout=True)
    grid = {(r["amplitude_rad"], r["frequency_hz"], r["distance_m"]): r["max_dev_m"]
            for r in rows if r["model"] == model}
    holds = {(r["amplitude_rad"], r["frequency_hz"], r["distance_m"]): r["contact_holds"]
             for r in rows if r["model"] == model}
    A = np.degrees(np.array(amps))
    F = np.array(freqs)
    logs = [math.log10(max(v, 1e-12)) for v in grid.values()]
    vmin, vmax = math.floor(min(logs)), math.ceil(max(logs))
    for ax, d in zip(axes[0], dists):
        Z = np.array([[math.log10(max(grid[(a, f, d)], 1e-12)) for a in amps] for f in freqs])
        im = ax.pcolormesh(A, F, Z, shading="nearest", vmin=vmin, vmax=vmax, cmap="viridis")
        if len(amps) > 1 and len(freqs) > 1 and Z.min() < math.log10(tol) < Z.max():
            ax.contour(A, F, Z, levels=[math.log10(tol)], colors="r", linewidths=1.5)
        # the region where the reference's ball would leave the plate or slide: hatched,
        # bounded by its own (white) line
        C = np.array([[0.0 if holds[(a, f, d)] else 1.0 for a in amps] for f in freqs])
        if C.any() and len(amps) > 1 and len(freqs) > 1:
            ax.contourf(A, F, C, levels=[0.5, 1.5], hatches=["//"], colors="none")
            if not C.all():
                ax.contour(A, F, C, levels=[0.5], colors="w", linewidths=1.5)
        elif C.any():  # a line of points: mark them
            fi, ai = np.nonzero(C)
            ax.scatter(A[ai], F[fi], marker="x", color="w", s=60)
        ax.set_title(f"u(0) = {d:g} m", fontsize=9)
        ax.set_xlabel("tilt amplitude [deg]")
    axes[0][0].set_ylabel("frequency [Hz]")
    fig.colorbar(im, ax=axes[0].tolist(), label=f"log10 max deviation over {horizon:g} s [m]")
    fig.suptitle(f"{model} vs {reference}: red line = {tol * 1e3:g} mm; hatched: contact "
                 f"lost or slipping (the reference's own forces)", fontsize=10)
    fig.savefig(path, dpi=100)
    plt.close(fig)
