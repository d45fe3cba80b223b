"""How far a change of rounding moves a scenario, against how far one ulp moves it.

``python -m benchmarks.rounding --against DIR [--plant exudyn-ker] [--scenario NAME ...]``
runs each scenario on the plant in this checkout and in another one (``git worktree add
DIR COMMIT``), and in that other one a second time with every input the plant receives
nudged by one ulp (``numpy.nextafter``) at every tick. It prints, per scenario, the
largest distance of the ball (u, v in m) between the two checkouts and between the
other checkout and its nudged self, and from when each exceeds ``--tol``.

A change that only rounds differently (the same equations, other operations) moves a
result by no more than the nudge does: a closed loop that amplifies a one-ulp
difference amplifies any rounding alike, so "within 1e-12 m" can hold only where the
nudge stays within it. Exit 0 when every scenario's change is within ``--tol`` or within
10 times the nudge's deviation, 1 otherwise.

Each run is a fresh process of its checkout (as in :mod:`benchmarks.same_bits`).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.same_bits import HERE, run_cases

__all__ = ["deviation", "main"]

KER = ("ker-test1", "ker-test2", "ker-test3")

NUDGE = """
import numpy as _np
from cosim.plants import registry as _registry
_cls = type(_registry.plant({plant!r}, {{}}))
_set = _cls.set_inputs
_cls.set_inputs = lambda self, values: _set(
    self, [_np.nextafter(x, _np.inf) if x else x for x in values])
"""


def _cases(plant: str, scenarios, nudge: bool) -> list:
    pre = NUDGE.format(plant=plant).strip().replace("\n", "\n    ") + "\n    " if nudge else ""
    return [(f"{s}@{plant}", f"{pre}r = cosim.run_scenario({s!r}, plant={plant!r})")
            for s in scenarios]


def deviation(a: Path, b: Path, i: int, tol: float) -> tuple[float, float | None]:
    """(largest |Δu|, |Δv| in m, first time it exceeds ``tol`` or None) of case ``i``."""
    za, zb = np.load(a / f"{i}.npz"), np.load(b / f"{i}.npz")
    t = za["time"]
    n = min(len(t), len(zb["time"]))
    d = np.maximum(np.abs(za["sig:u"][:n] - zb["sig:u"][:n]),
                   np.abs(za["sig:v"][:n] - zb["sig:v"][:n]))
    over = np.flatnonzero(d > tol)
    return float(d.max()), (float(t[over[0]]) if over.size else None)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.rounding",
                                 description=__doc__.split("\n\n")[1])
    ap.add_argument("--against", type=Path, required=True, metavar="DIR",
                    help="the other checkout (git worktree add DIR COMMIT)")
    ap.add_argument("--plant", default="exudyn-ker", help="plant (default %(default)s)")
    ap.add_argument("--scenario", action="append", dest="scenarios", metavar="NAME",
                    help="scenario (repeatable; default Ker's tests: " + ", ".join(KER) + ")")
    ap.add_argument("--tol", type=float, default=1e-12, help="m (default %(default)g)")
    args = ap.parse_args(argv)
    scenarios = args.scenarios or list(KER)
    with tempfile.TemporaryDirectory() as tmp:
        here, there, nudged = (Path(tmp) / k for k in ("here", "there", "nudged"))
        run_cases(HERE, here, _cases(args.plant, scenarios, False))
        run_cases(args.against.resolve(), there, _cases(args.plant, scenarios, False))
        run_cases(args.against.resolve(), nudged, _cases(args.plant, scenarios, True))
        bad = 0
        print(f"{args.plant}: largest distance of the ball (m), and from when it exceeds "
              f"{args.tol:g} m")
        for i, s in enumerate(scenarios):
            (dc, tc), (dn, tn) = (deviation(here, there, i, args.tol),
                                  deviation(nudged, there, i, args.tol))
            ok = dc <= args.tol or dc <= 10 * dn
            bad += not ok
            print(f"  {s:<16} this change {dc:9.3g} (from {tc if tc is not None else '-'} s)"
                  f"   one ulp {dn:9.3g} (from {tn if tn is not None else '-'} s)"
                  f"{'' if ok else '   MORE THAN ROUNDING'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
