"""Same bits as another commit: a refactor's check, worktree against worktree.

``python -m benchmarks.same_bits [--against DIR] [--quick]`` runs a fixed set of cases
(the papers' scenarios on every plant family, both couplings, a replay, the physical
ball in contact and sliding, Reference-FMUs of FMI 2.0 and 3.0, Co-Simulation and Model
Exchange, an SSP) in this checkout and, with ``--against``, in another one
(``git worktree add DIR COMMIT``) with the same interpreter, and compares every
recorded signal and the status with ``np.array_equal``. Exit 0 when all are equal, 1
when one differs (each difference named with its largest deviation).

Each case runs in a fresh process of the checkout it belongs to (``PYTHONPATH`` is the
checkout), so that nothing of one tree's modules leaks into the other's.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["CASES", "run_cases", "compare"]

HERE = Path(__file__).resolve().parents[1]
REF = HERE.parent / "shared" / "reference-fmus"

#: (name, Python statement that sets ``r`` to a Result); short stop times keep it quick
CASES = [
    (f"{scn}@{plant}", f"r = cosim.run_scenario({scn!r}, plant={plant!r}, "
                       f"stop_time={stop!r})")
    for scn, plants, stop in [
        ("lqr-step", ["full", "reduced", "linear", "fmu:reduced", "fmu3:full",
                      "fmu-me:reduced", "fmu3-me:linear", "exudyn", "exudyn-contact"], 1.0),
        ("rentsch-circle", ["full", "fmu:full"], 1.5),
        ("rentsch-sync", ["full"], 2.0),
        ("rentsch-async", ["reduced"], 2.0),
        ("plate-wave", ["full", "linear", "exudyn"], 1.0),
        ("beam-pulse", ["beam", "fmu:beam"], 1.0),
        ("ker-test1", ["ker", "ker-full", "fmu:ker-full", "exudyn-ker",
                       "exudyn-contact-ker"], 1.0),
        ("ker-test3", ["ker-decoupled"], 1.0),
    ] for plant in plants
] + [
    ("lqr-step@full jacobi", "r = cosim.run_scenario('lqr-step', plant='full', "
     "stop_time=1.0, coupling='jacobi')"),
    ("lqr-step@fmu:reduced jacobi", "r = cosim.run_scenario('lqr-step', "
     "plant='fmu:reduced', stop_time=1.0, coupling='jacobi')"),
    ("lqr-step@linear replay", "r = cosim.run_scenario('lqr-step', plant='linear', "
     "stop_time=1.0, manipulations=[(300, 'reference.u_to', -0.05)])"),
    ("plate-wave-10deg@exudyn-contact (slides)", "r = cosim.run_scenario("
     "'plate-wave-10deg', plant='exudyn-contact', stop_time=1.0)"),
    ("ref-fmus", "r = ref_fmus()"),
]

PRELUDE = """
import sys, numpy as np, cosim
REF = @REF@
def ref_fmus():
    m = cosim.Master(h=1e-3)
    m.add(cosim.fmu(REF + '/2/Dahlquist.fmu', name='d2'))
    m.add(cosim.fmu(REF + '/3/Dahlquist.fmu', name='d3', kind='ModelExchange'))
    m.add(cosim.fmu(REF + '/2/VanDerPol.fmu', name='vdp', kind='ModelExchange'))
    m.add(cosim.fmu(REF + '/3/BouncingBall.fmu', name='bb', kind='ModelExchange'))
    m.add(cosim.fmu(REF + '/2/Feedthrough.fmu', name='ft'))
    m.connect('d2.x', 'ft.Float64_continuous_input')
    return m.run(2.0)
def save(r, path):  # here, not imported: the other checkout may not have this module
    arrays = {f"sig:{s}": np.asarray(r[s]) for s in r.signals}
    arrays["time"] = np.asarray(r.time)
    arrays["status"] = np.array(str(r.status))
    np.savez(path, **arrays)
""".replace("@REF@", repr(str(REF)))


def run_cases(tree: Path, out: Path, cases=CASES) -> None:
    """Run ``cases`` in checkout ``tree``, one process each, saving ``out/N.npz``."""
    out.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "PYTHONPATH": str(tree)}
    for i, (name, stmt) in enumerate(cases):
        code = (PRELUDE + f"\ntry:\n    {stmt}\nexcept cosim.CosimError as exc:\n"
                "    r = exc.result\n"
                f"save(r, {str(out / f'{i}.npz')!r})\n")
        p = subprocess.run([sys.executable, "-c", code], cwd=tree, env=env,
                           capture_output=True, text=True)
        if p.returncode:
            print(f"{name}: failed in {tree}:\n{p.stderr[-2000:]}", file=sys.stderr)


def compare(a: Path, b: Path, cases=CASES) -> list[str]:
    """The cases whose saved arrays differ between folders ``a`` and ``b``."""
    bad = []
    for i, (name, _) in enumerate(cases):
        fa, fb = a / f"{i}.npz", b / f"{i}.npz"
        if not (fa.exists() and fb.exists()):
            bad.append(f"{name}: missing in {'the first' if not fa.exists() else 'the second'}")
            continue
        za, zb = np.load(fa), np.load(fb)
        if set(za.files) != set(zb.files):
            bad.append(f"{name}: signals differ ({sorted(set(za.files) ^ set(zb.files))})")
            continue
        for key in za.files:
            x, y = za[key], zb[key]
            if x.shape != y.shape or not np.array_equal(x, y):
                dev = (np.max(np.abs(x - y)) if x.shape == y.shape and x.dtype.kind == "f"
                       else "shape/status")
                bad.append(f"{name}: {key} differs (max {dev})")
                break
    return bad


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.same_bits",
                                 description=__doc__.split("\n\n")[1])
    ap.add_argument("--against", type=Path, default=None, metavar="DIR",
                    help="another checkout (git worktree add DIR COMMIT) to compare with")
    ap.add_argument("--quick", action="store_true", help="the first eight cases only")
    args = ap.parse_args(argv)
    cases = CASES[:8] if args.quick else CASES
    with tempfile.TemporaryDirectory() as tmp:
        mine = Path(tmp) / "this"
        run_cases(HERE, mine, cases)
        if args.against is None:
            print(f"ran {len(cases)} cases; nothing to compare with (--against DIR)")
            return 0
        theirs = Path(tmp) / "other"
        run_cases(args.against.resolve(), theirs, cases)
        bad = compare(mine, theirs, cases)
    for line in bad:
        print(line)
    print(f"{len(cases) - len(bad)} of {len(cases)} cases the same bits")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
