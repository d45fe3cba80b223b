"""Watch a run: the plate from above with the ball(s), their paths, the reference and the
tilt, as an animated GIF (matplotlib + Pillow, no display needed).

The downhill arrow is the direction the ball is pushed: u'' ~ +c g beta, v'' ~ -c g alpha
(Rentsch eq 3.71; Ker's plant: the gradient of its plate height), drawn from the plate
centre with a length proportional to the tilt. A ball in flight (a ``gap`` column, the
``exudyn-contact`` plant) is drawn hollow, its size growing with the height.
"""

from __future__ import annotations

import numpy as np

__all__ = ["animate"]


def _tilt(d: dict, k: int) -> tuple[float, float]:
    if "theta_x" in d:  # Ker: height x sin(theta_x) + y sin(theta_y): downhill is -grad
        return -float(d["theta_x"][k]), -float(d["theta_y"][k])
    return float(d["beta"][k]) if "beta" in d else 0.0, \
        -float(d["alpha"][k]) if "alpha" in d else 0.0


def animate(path: str, runs: dict, title: str = "", fps: int = 15,
            half_sizes: tuple[float, float] | None = None, speed: float = 1.0) -> int:
    """Write ``path`` (a GIF) of the balls of ``runs`` on the plate seen from above.

    Parameters
    ----------
    path : str
        The GIF to write.
    runs : dict
        Model name -> record (column name -> array): ``time``, ``u``, ``v`` and, where
        present, ``u_ref``, ``v_ref``, the plate angles (``alpha``, ``beta`` or
        ``theta_x``, ``theta_y``) and ``gap``. The first run's reference and tilt are
        drawn.
    title : str
        Above the plate.
    fps : int
        Frames per second of the GIF (one frame per 1/fps s of simulated time at
        ``speed`` 1).
    half_sizes : (float, float), optional
        The plate's half-sizes (m) to draw its edge; default: around the paths.
    speed : float
        Simulated seconds per second of animation.

    Returns
    -------
    int
        The number of frames.

    Examples
    --------
    >>> import cosim, tempfile, os
    >>> r = cosim.run_scenario("lqr-step", plant="linear")
    >>> first = {k: v[:1001] for k, v in r.as_dict().items()}   # its first second
    >>> n = animate(os.path.join(tempfile.mkdtemp(), "a.gif"), {"linear": first})
    >>> n > 10
    True
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    names = list(runs)
    first = runs[names[0]]
    t = np.asarray(first["time"])
    t_end = max(float(np.asarray(r["time"])[-1]) for r in runs.values() if len(r["time"]))
    frames = np.arange(0.0, t_end + 1e-9, speed / fps)
    us = np.concatenate([np.asarray(r["u"]) for r in runs.values()])
    vs = np.concatenate([np.asarray(r["v"]) for r in runs.values()])
    reach = 1.15 * max(np.abs(us).max(), np.abs(vs).max(), 0.05)
    pu, pv = half_sizes if half_sizes is not None else (np.inf, np.inf)
    # the view: the paths, or the whole plate where they come near its edge
    hu, hv = min(reach, pu), min(reach, pv)
    fig, ax = plt.subplots(figsize=(5.2, 5.6))
    fu, fv = (pu if np.isfinite(pu) else 10 * hu), (pv if np.isfinite(pv) else 10 * hv)
    ax.add_patch(plt.Rectangle((-fu, -fv), 2 * fu, 2 * fv, fc="#f3efe4", ec="#8a7f66", lw=2))
    ax.set_xlim(-1.08 * hu, 1.08 * hu)
    ax.set_ylim(-1.08 * hv, 1.08 * hv)
    ax.set_aspect("equal")
    ax.set_xlabel("u [m]")
    ax.set_ylabel("v [m]")
    ax.set_title(title, fontsize=9)
    has_ref = "u_ref" in first and (np.any(first["u_ref"]) or np.any(first["v_ref"]))
    if has_ref:
        ax.plot(first["u_ref"], first["v_ref"], "k:", lw=0.8, label="reference")
        ref_dot, = ax.plot([], [], "kx", ms=8)
    tilt_scale = 0.6 * min(hu, hv) / 0.35   # the servo's angle limit reaches 60 % across
    arrow = ax.quiver([0.0], [0.0], [0.0], [0.0], angles="xy", scale_units="xy", scale=1,
                      color="#c0392b", width=0.012, label="downhill (tilt)")
    paths, balls = [], []
    for i, n in enumerate(names):
        c = f"C{i}"
        paths.append(ax.plot([], [], "-", color=c, lw=1.2)[0])
        balls.append(ax.plot([], [], "o", color=c, ms=9, label=n)[0])
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=10,
                    family="monospace")
    ax.legend(loc="lower right", fontsize=7)
    index = {n: np.asarray(r["time"]) for n, r in runs.items()}
    # the drawn paths at a few points a frame: the record keeps every tick
    step = {n: max(1, len(index[n]) // (4 * len(frames))) for n in names}

    def draw(tf):
        for (n, r), line, ball in zip(runs.items(), paths, balls):
            k = int(np.searchsorted(index[n], tf + 1e-12, side="right")) - 1
            k = max(0, min(k, len(index[n]) - 1))
            s = step[n]
            line.set_data(np.append(r["u"][:k + 1:s], r["u"][k]),
                          np.append(r["v"][:k + 1:s], r["v"][k]))
            ball.set_data([r["u"][k]], [r["v"][k]])
            flying = "gap" in r and r["gap"][k] > 0.0
            ball.set_markerfacecolor("none" if flying else ball.get_color())
            ball.set_markersize(9 + (min(60.0, 2e3 * float(r["gap"][k])) if flying else 0.0))
        k = max(0, min(int(np.searchsorted(t, tf + 1e-12, side="right")) - 1, len(t) - 1))
        du, dv = _tilt(first, k)
        arrow.set_UVC([du * tilt_scale], [dv * tilt_scale])
        if has_ref:
            ref_dot.set_data([first["u_ref"][k]], [first["v_ref"][k]])
        clock.set_text(f"t = {tf:6.2f} s")
        return []

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    anim.save(path, writer=PillowWriter(fps=fps), dpi=72)
    plt.close(fig)
    return len(frames)
