"""Shared helpers of the tests (not a test module)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

#: the checkout, and the Modelica Reference-FMUs beside it (shared/reference-fmus)
ROOT = Path(__file__).resolve().parents[1]
REFERENCE_FMUS = ROOT.parent / "shared" / "reference-fmus"


def two_axis_excitation(A=0.1, f_alpha=0.5, f_beta=0.65):
    """A smooth two-axis plate motion: sines with their exact derivatives."""
    wa, wb = 2 * math.pi * f_alpha, 2 * math.pi * f_beta

    def w(t):
        return [A * math.sin(wa * t), A * wa * math.cos(wa * t), -A * wa * wa * math.sin(wa * t),
                A * math.sin(wb * t), A * wb * math.cos(wb * t), -A * wb * wb * math.sin(wb * t)]
    return w


def write_input_csv(path, w, stop_time, h=1e-3, derivatives=True):
    n = round(stop_time / h)
    names = ["alpha", "alpha_dot", "alpha_ddot", "beta", "beta_dot", "beta_ddot"]
    keep = range(6) if derivatives else (0, 3)
    with open(path, "w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["time"] + [names[i] for i in keep])
        for k in range(n + 1):
            vals = w(k * h)
            wr.writerow([f"{k * h:.6f}"] + [repr(vals[i]) for i in keep])


def read_csv_columns(path):
    with open(path) as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return {name: data[:, j] for j, name in enumerate(head)}
