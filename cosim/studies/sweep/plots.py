"""A sweep's plots: each metric against each swept key, and for two keys a map per
model with the tolerance contour."""

from __future__ import annotations

import math
import os

import numpy as np

from cosim.studies.sweep.point import METRICS
from cosim.studies.sweep.spec import is_number

__all__ = ["plots"]

def _safe_name(text: str) -> str:
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in text)


def _axis_values(rows, key):
    """Numbers to plot ``key`` at, and tick labels where the values are not numbers."""
    vals = [r[key] for r in rows]
    if all(isinstance(v, bool) for v in vals):
        return [float(v) for v in vals], {0.0: "false", 1.0: "true"}
    if all(is_number(v) for v in vals):
        return [float(v) for v in vals], None
    names = sorted({str(v) for v in vals})
    return [float(names.index(str(v))) for v in vals], {float(i): n for i, n in
                                                       enumerate(names)}


def plots(out_dir: str, res) -> list[str]:
    """DIR/<key>.png of each swept key and, for two keys, DIR/map_<model>.png, of the
    :class:`~cosim.studies.sweep.SweepResult` ``res``; returns the paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    s = res.summary
    keys = list(s["keys"])
    models, reference = s["models"], s["reference"]
    # t_end_s is the stop time but where a run failed: the failures are in the CSV
    metrics = [m for m in METRICS if m != "t_end_s"
               and any(isinstance(r[m], float) for r in res.rows)]
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], marker="o", ls="", color=f"C{j}", label=m)
               for j, m in enumerate(models)]
    paths = []
    for key in keys:
        n = len(metrics)
        ncol = min(3, n) or 1
        nrow = max(1, math.ceil(n / ncol))
        fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow), squeeze=False,
                                 constrained_layout=True)
        for ax, metric in zip(axes.flat, metrics):
            positive = True
            for j, m in enumerate(models):
                if m == reference and metric.endswith("_dev_m"):
                    continue  # zero by definition
                pts = [r for r in res.rows if r["model"] == m and isinstance(r[metric], float)]
                if not pts:
                    continue
                x, ticks = _axis_values(pts, key)
                y = [r[metric] for r in pts]
                positive &= all(v > 0 for v in y)
                ax.plot(x, y, "o", ms=3, alpha=0.6, color=f"C{j}", label=m)
                if key in s["spec"].get("grid", {}):  # the mean over samples at each value
                    xs = sorted(set(x))
                    ax.plot(xs, [np.mean([b for a, b in zip(x, y) if a == xv]) for xv in xs],
                            "-", color=f"C{j}", lw=1)
                if ticks:
                    ax.set_xticks(list(ticks), list(ticks.values()))
            if positive and ax.lines:
                ax.set_yscale("log")
            ax.set_xlabel(key)
            ax.set_ylabel(metric)
            ax.grid(True, alpha=0.3)
        for ax in list(axes.flat)[n:]:
            ax.set_visible(False)
        fig.legend(handles=handles, loc="outside lower center", ncols=len(models), fontsize=8)
        fig.suptitle(f"sweep {s['scenario']}: metrics against {key} (reference {reference})",
                     fontsize=10)
        path = os.path.join(out_dir, f"{_safe_name(key)}.png")
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    if len(keys) == 2 and "max_dev_m" in metrics:
        for m in models:
            if m != reference:
                p = _map(out_dir, res, keys, m, plt)
                if p:
                    paths.append(p)
    return paths


def _map(out_dir, res, keys, model, plt) -> str | None:
    """max_dev_m of ``model`` over the two swept keys (the largest over the samples),
    log scale, with the contour where it reaches the tolerance."""
    kx, ky = keys
    s = res.summary
    tol = s["tolerance_m"]
    rows = [r for r in res.rows if r["model"] == model]
    if not all(is_number(r[k]) or isinstance(r[k], bool) for r in rows for k in keys):
        return None
    worst: dict[tuple, float] = {}
    for r in rows:
        d = r["max_dev_m"]
        z = math.log10(max(d, 1e-12)) if isinstance(d, float) and math.isfinite(d) else math.nan
        xy = (float(r[kx]), float(r[ky]))
        worst[xy] = z if xy not in worst or math.isnan(worst[xy]) else max(worst[xy], z)
    fig, ax = plt.subplots(figsize=(6, 4.8), constrained_layout=True)
    level = math.log10(tol)
    grid = s["spec"].get("grid", {})
    if kx in grid and ky in grid:
        X = sorted({xy[0] for xy in worst})
        Y = sorted({xy[1] for xy in worst})
        Z = np.array([[worst.get((x, y), math.nan) for x in X] for y in Y])
        im = ax.pcolormesh(X, Y, Z, shading="nearest", cmap="viridis")
        finite = Z[np.isfinite(Z)]
        if len(X) > 1 and len(Y) > 1 and finite.size and finite.min() < level < finite.max():
            ax.contour(X, Y, Z, levels=[level], colors="r", linewidths=1.5)
    else:
        xs, ys, zs = (np.array(v) for v in zip(*[(x, y, z) for (x, y), z in worst.items()
                                                 if math.isfinite(z)])) \
            if any(math.isfinite(z) for z in worst.values()) else ([], [], [])
        im = ax.scatter(xs, ys, c=zs, cmap="viridis", s=18)
        if len(zs) >= 3 and zs.min() < level < zs.max():
            try:
                ax.tricontour(xs, ys, zs, levels=[level], colors="r", linewidths=1.5)
            except (ValueError, RuntimeError):  # points on a line: no triangulation
                pass
    fig.colorbar(im, ax=ax, label="log10 max deviation [m] (largest over samples)")
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    ax.set_title(f"{model} vs {s['reference']} ({s['scenario']}): red line = "
                 f"{tol * 1e3:g} mm", fontsize=9)
    path = os.path.join(out_dir, f"map_{_safe_name(model)}.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
