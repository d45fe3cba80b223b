"""Bode plots of the designs (matplotlib, Agg backend, PNG files).

* continuous §4.2 designs: the closed loop r -> y with its -3 dB bandwidth
  (Appendix D, beamcontrsim.m);
* discrete §4.4 / §4.5 designs: the closed loop r -> y, and the sensitivity S and the
  complementary sensitivity T up to the Nyquist frequency (Fig. 4.27).

Magnitudes and phases come from python-control's ``frequency_response``.
"""

from __future__ import annotations

import math
import os

import numpy as np

from cosim.core.errors import ConfigurationError


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _bode(ax_mag, ax_ph, sys, omega, label, style="-"):
    r = sys.frequency_response(omega)
    mag = np.squeeze(r.magnitude)
    ph = np.unwrap(np.squeeze(r.phase))
    ph -= 2.0 * np.pi * np.round(ph[0] / (2.0 * np.pi))
    ax_mag.semilogx(omega, 20.0 * np.log10(mag), style, label=label)
    ax_ph.semilogx(omega, np.degrees(ph), style, label=label)


def _figure(plt, title):
    fig, (am, ap) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    fig.suptitle(title)
    am.set_ylabel("magnitude [dB]")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("frequency [rad/s]")
    for a in (am, ap):
        a.grid(True, which="both", alpha=0.3)
    return fig, am, ap


def write_bode_plots(design, directory: str, plant=None) -> list[str]:
    """Write the PNG Bode plots of ``design`` into ``directory``; return the paths.

    ``design`` is an :class:`~cosim.controllers.design.AxisDesign` (then ``plant`` is
    its continuous axis plant) or a Rentsch44Design / Rentsch45Design.
    """
    from .design import AxisDesign, bandwidth, closed_loop
    plt = _pyplot()
    os.makedirs(directory, exist_ok=True)
    paths = []
    if isinstance(design, AxisDesign):
        if plant is None:
            raise ConfigurationError("bode", "a continuous design needs its plant",
                                     variable="plant", expected="the plant of the design")
        cl = closed_loop(plant, design.K, design.k0)
        bw = bandwidth(cl)
        omega = np.geomspace(0.1, 100.0, 600)
        fig, am, ap = _figure(plt, f"{design.method}: closed loop r -> y")
        _bode(am, ap, cl, omega, "r -> y")
        am.axhline(-3.0, color="k", lw=0.8, ls=":")
        am.axvline(bw, color="k", lw=0.8, ls="--", label=f"bandwidth {bw:.2f} rad/s")
        am.legend()
        p = os.path.join(directory, f"{design.method}-closed-loop.png")
        fig.savefig(p, dpi=100)
        plt.close(fig)
        return [p]
    nyq = math.pi / design.T
    # the ZOH plant has a zero at z = -1: stop just short of the Nyquist frequency
    omega = np.geomspace(0.1, 0.995 * nyq, 600)
    name = design.as_dict()["method"]
    fig, am, ap = _figure(plt, f"{name}: closed loop r -> y (T = {design.T:g} s)")
    cl = design.state_feedback_loop()
    _bode(am, ap, cl, omega, "r -> y")
    bw = bandwidth(cl)
    am.axhline(-3.0, color="k", lw=0.8, ls=":")
    am.axvline(bw, color="k", lw=0.8, ls="--", label=f"bandwidth {bw:.2f} rad/s")
    am.legend()
    p = os.path.join(directory, f"{name}-closed-loop.png")
    fig.savefig(p, dpi=100)
    plt.close(fig)
    paths.append(p)
    _, S, T = design.loop_functions()
    fig, am, ap = _figure(plt, f"{name}: sensitivity S and complementary sensitivity T")
    _bode(am, ap, S, omega, "S = 1/(1 + PC)")
    _bode(am, ap, T, omega, "T = PC/(1 + PC)", "--")
    am.axvline(nyq, color="k", lw=0.8, ls=":", label="Nyquist")
    am.set_ylim(bottom=max(am.get_ylim()[0], -60.0))
    am.legend()
    p = os.path.join(directory, f"{name}-sensitivity.png")
    fig.savefig(p, dpi=100)
    plt.close(fig)
    paths.append(p)
    return paths
