"""The pictures of the model-fidelity report: the summary heat maps and one figure per
scenario (matplotlib, Agg).

:func:`cell_values` is what a heat map is drawn from and :func:`cell_label` what its
cells print, so the report's coherence test can hold them against the tables.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_summary", "plot_scenario", "cell_values", "cell_label", "PANELS"]

#: the summary's panels: (row key, title)
PANELS = (("max_dev_m", "max_dev_m: from the rolling reference"),
          ("physical_max_dev_m", "physical_max_dev_m: from the physical ball"))


from cosim.studies.report import is_cell, model_names


def cell_values(scenarios: dict, key: str) -> tuple[list, list, np.ndarray]:
    """(scenario names, model names, values): the heat map of ``key`` (m), NaN where a
    cell is not drawn or its row has no such figure. The physical panel has the rolling
    references as columns too."""
    names = list(scenarios)
    models = [m for m in model_names(scenarios, references=key == "physical_max_dev_m")
              if any(m in b["models"] and is_cell(b, m, key) for b in scenarios.values())]
    data = np.full((len(names), max(1, len(models))), np.nan)
    for i, s in enumerate(names):
        for j, m in enumerate(models):
            r = scenarios[s]["models"].get(m, {})
            if r.get(key) is not None and is_cell(scenarios[s], m, key):
                data[i, j] = r[key]
    return names, models, data


def cell_label(v: float) -> str:
    """The text in a heat-map cell (m, one significant digit)."""
    return f"{v:.0e}"


def plot_summary(path: str, scenarios: dict, tol: float) -> None:
    """Scenarios x models, log10 of the deviation: from the rolling reference (cells
    above ``tol`` outlined red, not resolved hatched, a closed loop whose readings part
    inside the window dotted, failed runs crossed) and, where any scenario has a
    physical ball, from it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle
    panels = [p for p in PANELS if p[0] == "max_dev_m"
              or any(b.get("physical") for b in scenarios.values())]
    names = list(scenarios)
    ncols = sum(len(cell_values(scenarios, key)[1]) for key, _ in panels)
    fig, axes = plt.subplots(1, len(panels), squeeze=False, sharey=True,
                             figsize=(5.0 + 1.0 * ncols, 1.4 + 0.38 * len(names)),
                             gridspec_kw={"width_ratios": [len(cell_values(scenarios, k)[1])
                                                           for k, _ in panels]})
    im = None
    for ax, (key, title) in zip(axes[0], panels):
        _, models, values = cell_values(scenarios, key)
        logv = np.log10(np.maximum(values, 1e-12))
        im = ax.imshow(logv, cmap="viridis", aspect="auto", vmin=-9, vmax=0)
        for i, s in enumerate(names):
            b = scenarios[s]
            for j, m in enumerate(models):
                r = b["models"].get(m)
                if r is None or not is_cell(b, m, key):
                    continue
                if r.get(key) is None:
                    ax.text(j, i, "x", ha="center", va="center", color="red")
                    continue
                v = r[key]
                unresolved = key == "max_dev_m" and r["resolved"] is False
                if v > tol and not unresolved:  # an unresolved cell counts neither way
                    ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="red",
                                           lw=2))
                if unresolved:
                    ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="//",
                                           ec="white", lw=0))
                if key == "max_dev_m" and b.get("headline") == "closed loop" and \
                        r.get("sensor_split_at_s") is not None and \
                        r["sensor_split_at_s"] <= r["window_s"][1]:
                    ax.plot(j + 0.36, i - 0.28, "o", ms=3.5, color="orange")
                ax.text(j, i, cell_label(v), ha="center", va="center", fontsize=7,
                        color="white" if logv[i, j] < -4 else "black")
        ax.set_xticks(range(len(models)), models, rotation=30, ha="right")
        ax.set_title(title, fontsize=9)
    axes[0][0].set_yticks(range(len(names)),
                          [f"{s} ({scenarios[s]['reference']})" for s in names])
    cb = fig.colorbar(im, ax=list(axes[0]))
    cb.set_label("log10 deviation [m]")
    cb.ax.axhline(np.log10(tol), color="red", lw=2)
    fig.suptitle(f"red: above {tol * 1e3:g} mm; hatched: not resolved (below "
                 "2x the reference's and the coupling's own errors, counted neither way); orange dot: the "
                 "closed loops' readings part inside the window; x: the run failed",
                 fontsize=8)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


def plot_scenario(path, scenario, runs, reference) -> None:
    """u, v and the distance from the reference of every model, against time."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullLocator
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    ref = runs[reference]
    # a plot needs no more than a couple of thousand points a line; the data files keep all
    k = max(1, len(ref["time"]) // 2000)
    for i, (name, r) in enumerate(runs.items()):
        color = f"C{i}"
        axes[0].plot(r["time"][::k], r["u"][::k], color=color, label=name)
        axes[1].plot(r["time"][::k], r["v"][::k], color=color, label=name)
        n = min(len(r["time"]), len(ref["time"]))
        dev = np.hypot(r["u"][:n] - ref["u"][:n], r["v"][:n] - ref["v"][:n])
        if name != reference:
            axes[2].semilogy(r["time"][:n:k], np.maximum(dev[::k], 1e-12), color=color,
                             label=name)
    if np.any(ref["u_ref"]) or np.any(ref["v_ref"]):
        axes[0].plot(ref["time"][::k], ref["u_ref"][::k], "k--", lw=0.8, label="set-point")
        axes[1].plot(ref["time"][::k], ref["v_ref"][::k], "k--", lw=0.8, label="set-point")
    axes[0].set_ylabel("u [m]")
    axes[1].set_ylabel("v [m]")
    axes[2].set_ylabel(f"|p - p_{reference}| [m] (closed loop)")
    axes[2].set_xlabel("time [s]")
    # no minor ticks on the deviation's decades, and one legend (the colours are the
    # same in all three panels): the two were 40 % of drawing a figure, the per-scenario
    # files a fifth of compare-models' work
    axes[2].yaxis.set_minor_locator(NullLocator())
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=8)
    axes[0].set_title(f"compare-models: {scenario}")
    fig.subplots_adjust(left=0.12, right=0.97, top=0.95, bottom=0.06, hspace=0.08)
    fig.savefig(path, dpi=80)
    plt.close(fig)
