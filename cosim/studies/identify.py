"""``identify``: the plant gain -c g from closed-loop data (Rentsch §4.6, eq 4.35).

The ZOH-discretised double integrator (eq 4.19) is (z - 1)^2 Y(z) = b T^2/2 (z + 1) U(z)
with b = -c g for the v axis (input alpha) and +c g for the u axis (input beta). With
y_filt(k) = (q - 1)^2 y(k) and u_filt(k) = T^2/2 (q + 1) u(k) this is y_filt = b u_filt;
b follows by linear regression after the means are removed. Both signals are first
low-pass filtered with the same discrete filter (Butterworth, cut-off at half the
Nyquist frequency, as Rentsch does), which leaves the relation intact. Data: the plate
command as it reaches the servo (held over each sample) and the ball position, both
taken at the controller's sample instants of a run of a named scenario.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from cosim.core.artifacts import Outcome
from cosim.core.errors import ConfigurationError, CosimError
from cosim.studies.scenarios import SCENARIOS
from cosim.studies.systems import build
from cosim.models import RENTSCH_BALL, Ball


def estimate_gain(y: np.ndarray, u: np.ndarray, T: float, prefilter: bool = True):
    """(gain, standard deviation of the estimate, y_filt, u_filt) of eq 4.35."""
    y = np.asarray(y, float)
    u = np.asarray(u, float)
    yf = y[2:] - 2 * y[1:-1] + y[:-2]
    uf = T * T / 2 * (u[1:-1] + u[:-2])
    if prefilter:
        # the low-pass goes after the difference operators: the operators commute, and
        # the filter's zero initial state then agrees with both differenced signals
        b, a = signal.butter(4, 0.5)           # half the Nyquist frequency
        yf = signal.lfilter(b, a, yf)
        uf = signal.lfilter(b, a, uf)
    yf = yf - yf.mean()
    uf = uf - uf.mean()
    gain = float(uf @ yf / (uf @ uf))
    resid = yf - gain * uf
    dof = max(len(yf) - 1, 1)
    std = float(np.sqrt(resid @ resid / dof / (uf @ uf)))
    return gain, std, yf, uf


def identify(scenario: str = "rentsch-circle", plant: str | None = None, axis: str = "v",
             out_dir: str | None = None, seed: int = 0, servo: bool = True,
             skip: float = 2.0, prefilter: bool = True) -> Outcome:
    """Estimate the double integrator's gain -c g (v axis; +c g on u) from a robot
    scenario's closed-loop record by the filtered regression of Rentsch eq 4.35.

    Parameters
    ----------
    scenario : str
        A robot scenario (default rentsch-circle).
    plant : str, optional
        The plant (default: the scenario's own).
    axis : {"v", "u"}
        The axis: v (input alpha) or u (input beta).
    out_dir : str, optional
        Write summary.json and identify.png there at once (else :meth:`Outcome.write`;
        the command line's default is ``results/identify``).
    seed : int
        The run's seed.
    servo : bool
        With the servo (False: the ideal actuator, linear-di only).
    skip : float
        Seconds of the record left out at its start (the transient).
    prefilter : bool
        Filter y and u before the regression (eq 4.35).

    Returns
    -------
    Outcome
        The summary: the gain, its standard deviation, the theory, the relative error,
        the paper's figure.

    Raises
    ------
    ConfigurationError
        For a scenario that is not a robot scenario or an unknown axis.
    """
    if scenario not in SCENARIOS or SCENARIOS[scenario].family != "robot":
        raise ConfigurationError("identify", f"scenario '{scenario}'", variable="scenario",
                                 expected="a robot scenario: " + ", ".join(
                                     n for n, s in SCENARIOS.items() if s.family == "robot"))
    if axis not in ("u", "v"):
        raise ConfigurationError("identify", f"axis '{axis}'", variable="axis",
                                 expected="u or v")
    scn = SCENARIOS[scenario]
    master, rec = build(scn, plant, seed=seed, servo=servo)
    try:
        master.run(scn.stop_time)
    except CosimError:
        if rec.rows < 10:
            raise
    T = scn.controller_period
    step = round(T / master.h)
    start = round(skip / master.h)
    idx = np.arange(start - start % step, rec.rows, step)
    y = rec.column(axis)[idx]
    u = rec.column("alpha_cmd" if axis == "v" else "beta_cmd")[idx]
    gain, std, yf, uf = estimate_gain(y, u, T, prefilter)
    ball = Ball.from_settings({**scn.ball, **scn.initial}, RENTSCH_BALL)
    theory = (-1.0 if axis == "v" else 1.0) * ball.c * 9.81
    summary = {"scenario": scenario, "plant": plant or scn.default_plant, "axis": axis,
               "servo": servo, "T_s": T, "samples": int(len(yf)), "gain": gain,
               "gain_std": std, "theory": theory, "rel_error": gain / theory - 1.0,
               "paper": "Rentsch §4.6: -c_estim g = -0.85 (std 0.08) against -c_theory g = "
                        "-0.71 on the real plant (his units), a 20 % difference"}
    outcome = Outcome(summary, [lambda art: art.figure("identify.png", lambda p: _plot(
        p, summary, gain, yf, uf, T, skip))], seeds=[seed], coupling=master.coupling.name)
    return outcome.finish(out_dir)


def _plot(path, summary, gain, yf, uf, T, skip) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 3.5))
    k = np.arange(len(yf)) * T + skip
    ax.plot(k, yf, label="y_filt")
    ax.plot(k, gain * uf, "--", label=f"{gain:.3f} u_filt")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("[m]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(f"identify {summary['scenario']} on {summary['plant']} "
                 f"({summary['axis']} axis)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
