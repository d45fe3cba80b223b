"""``ssp run`` against libcosim on the same SSD: two FMUs, 1 ms, per step.

The SSD: the project's reduced and linear plants (FMI 2.0 Co-Simulation) tilting each
other through gains (u of one, times 0.05, is beta of the other), under the jacobi
coupling, with libcosim's OSP base step. Timed in one run, alternating, best of
``--repeat``: (a) libcosim (libcosimpy) stepping the SSD, (b) this master in-process
(``--no-isolate``), (c) this master with every FMU in a child process (the default for a
user's FMUs). Both record the outputs every step: libcosim in its own loop
(``simulate_until``) with a time-series observer (the figure the ratios use), and also
as a Python loop of ``step(1)`` reading its last-value observer after every step (what a
Python user of libcosimpy pays). Targets (issue 19): (b) no slower than (a), (c) at most
2 x (a).

Run:  .venv/bin/python -m benchmarks.performance.bench_ssp [--seconds 60] [--repeat 3]
Writes results/benchmarks/ssp.json.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from benchmarks.performance import description

H = 1e-3
OUTS = ("u", "v", "u_dot", "v_dot")


def write_ssd(folder: str, seconds: float) -> str:
    """The two-plant SSD in ``folder`` (the FMUs copied beside it)."""
    from cosim.models.fmu.build import build
    os.makedirs(folder, exist_ok=True)
    comps, conns = [], []
    for name in ("reduced", "linear"):
        shutil.copy(build(name, "2.0").path, os.path.join(folder, f"{name}.fmu"))
        io = "".join(f'<ssd:Connector name="{n}" kind="input"><ssc:Real/></ssd:Connector>'
                     for n in ("beta", "beta_dot"))
        io += "".join(f'<ssd:Connector name="{n}" kind="output"><ssc:Real/></ssd:Connector>'
                      for n in OUTS)
        comps.append(f'<ssd:Component name="{name}" source="{name}.fmu"><ssd:Connectors>'
                     f'{io}</ssd:Connectors></ssd:Component>')
    for a, b in (("reduced", "linear"), ("linear", "reduced")):
        for src, dst in (("u", "beta"), ("u_dot", "beta_dot")):
            conns.append(f'<ssd:Connection startElement="{a}" startConnector="{src}" '
                         f'endElement="{b}" endConnector="{dst}"><ssc:LinearTransformation '
                         'factor="0.05" offset="0.001"/></ssd:Connection>')
    text = ('<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription '
            'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
            'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
            'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" '
            f'name="bench" version="1.0"><ssd:System name="bench"><ssd:Elements>'
            f'{"".join(comps)}</ssd:Elements><ssd:Connections>{"".join(conns)}'
            '</ssd:Connections></ssd:System>'
            f'<ssd:DefaultExperiment startTime="0" stopTime="{seconds}"><ssd:Annotations>'
            '<ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm>'
            f'<osp:FixedStepAlgorithm baseStepSize="{H}"/></osp:Algorithm></ssc:Annotation>'
            '</ssd:Annotations></ssd:DefaultExperiment></ssd:SystemStructureDescription>')
    with open(os.path.join(folder, "SystemStructure.ssd"), "w") as fh:
        fh.write(text)
    return folder


def libcosim(folder: str, seconds: float, own_loop: bool = True):
    """Seconds per step of libcosim stepping the SSD (and its last u of reduced):
    ``own_loop`` its own loop (``simulate_until``) with a time-series observer recording
    the outputs, else a Python loop of ``step(1)`` reading them after every step."""
    try:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
    except Exception as exc:  # not installed, or its native library does not load
        return None, f"libcosimpy not usable: {type(exc).__name__}: {exc}"
    from libcosimpy.CosimEnums import CosimVariableType
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(folder)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    index = {i.name.decode(): i.index for i in ex.slave_infos()}
    vr = {n: [v.reference for v in ex.slave_variables(i) if v.name.decode() in OUTS]
          for n, i in index.items()}
    n = round(seconds / H)
    if own_loop:
        series = CosimObserver.create_time_series(buffer_size=n + 10)
        ex.add_observer(series)
        for name, i in index.items():
            for r in vr[name]:
                series.start_time_series(i, r, CosimVariableType.REAL)
        t = time.perf_counter()
        ex.simulate_until(int(round(seconds * 1e9)))  # libcosim counts nanoseconds
        dt = (time.perf_counter() - t) / n
    else:
        t = time.perf_counter()
        for _ in range(n):
            ex.step(1)
            for name, i in index.items():
                obs.last_real_values(i, vr[name])
        dt = (time.perf_counter() - t) / n
    u = obs.last_real_values(index["reduced"], vr["reduced"][:1])[0]
    del ex
    return dt, u


def ours(folder: str, seconds: float, isolate: bool):
    """Seconds per step of this master running the SSD (the step loop's wall time)."""
    from cosim.ssp import load_ssp, output_signals
    m = load_ssp(folder, isolate=isolate)
    r = m.run(seconds, record=output_signals(m))
    return r.wall_s / round(seconds / H), float(r["reduced.u"][-1])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default="results/benchmarks/ssp.json")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = write_ssd(tmp, args.seconds)
        best = {"libcosim": None, "libcosim_python_loop": None, "in_process": None,
                "isolated": None}
        last = {}
        note = None
        for _ in range(args.repeat):
            for key, own in (("libcosim", True), ("libcosim_python_loop", False)):
                lc, u_lc = libcosim(folder, args.seconds, own)
                if lc is None:
                    note = u_lc
                else:
                    last[key] = u_lc
                    best[key] = min(lc, best[key] or lc)
            for key, iso in (("in_process", False), ("isolated", True)):
                dt, u = ours(folder, args.seconds, iso)
                last[key] = u
                best[key] = min(dt, best[key] or dt)
    out = {"seconds": args.seconds, "h_s": H, "repeat": args.repeat,
           "us_per_step": {k: None if v is None else v * 1e6 for k, v in best.items()},
           "final_reduced_u_m": last, "note": note}
    if best["libcosim"]:
        out["ratio_in_process_to_libcosim"] = best["in_process"] / best["libcosim"]
        out["ratio_isolated_to_libcosim"] = best["isolated"] / best["libcosim"]
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(out, fh, indent=2)
    print(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
