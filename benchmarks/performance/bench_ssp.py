"""SSP systems run by libcosim, ecos and this master, a step's cost in one run.

Three systems, each an SSD the peers read as they are:

- ``plants``: the project's reduced and linear plants (FMI 2.0 Co-Simulation) tilting
  each other through gains (u of one, times 0.05, is beta of the other), every output
  recorded at every step;
- ``reference``: two Modelica Reference-FMUs, ``Dahlquist`` -> LinearTransformation ->
  ``Feedthrough`` (FMI 2.0), a row every 1000 steps;
- ``lqr-step``: the scenario exported by ``ssp export`` (plant, servo, controller and
  reference as four of the project's FMUs), a row every 1000 steps;

all under the jacobi coupling with libcosim's OSP base step of 1 ms. Timed in one run,
alternating, best of ``--repeat``: libcosim (libcosimpy, ``simulate_until``, a
time-series observer on the recorded outputs), ecos (ecospy, ``step_until``), and this
master in-process with the native tick loop (cosim/core/native.py), in-process with
every tick in Python (``native=False``, the reference the native loop keeps the bits
of), and with every FMU in one child process (the default for a user's FMUs), the loop
running there (``isolated``) or every tick a round trip (``isolated_python``). A peer that
is not installed is reported as such (ecospy needs Debian's libtbb12).

Run:  .venv/bin/python -m benchmarks.performance.bench_ssp [--seconds 20] [--repeat 3]
Writes results/benchmarks/ssp.json.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from benchmarks.performance import REFERENCE_FMUS, description

H = 1e-3
OUTS = ("u", "v", "u_dot", "v_dot")
#: the systems: their recorded signals' decimation (1: every step)
EVERY = {"plants": 1, "reference": 1000, "lqr-step": 1000}
#: the signal whose last value each run reports (the same bits where the peers agree)
PROBE = {"plants": "reduced.u", "reference": "dahlquist.x", "lqr-step": "plant.u"}
#: the longest run of a system (s): the two plants tilt each other off the plate after
#: about 17 s, where the reduced FMU refuses its step
LONGEST = {"plants": 10.0}


def _ssd(name: str, elements: str, connections: str, seconds: float) -> str:
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription '
            'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
            'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
            'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" '
            f'name="{name}" version="1.0"><ssd:System name="{name}"><ssd:Elements>'
            f'{elements}</ssd:Elements><ssd:Connections>{connections}'
            '</ssd:Connections></ssd:System>'
            f'<ssd:DefaultExperiment startTime="0" stopTime="{seconds}"><ssd:Annotations>'
            '<ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm>'
            f'<osp:FixedStepAlgorithm baseStepSize="{H}"/></osp:Algorithm></ssc:Annotation>'
            '</ssd:Annotations></ssd:DefaultExperiment></ssd:SystemStructureDescription>')


def _component(name: str, source: str, connectors: list[tuple[str, str]]) -> str:
    io = "".join(f'<ssd:Connector name="{n}" kind="{k}"><ssc:Real/></ssd:Connector>'
                 for n, k in connectors)
    return (f'<ssd:Component name="{name}" source="{source}"><ssd:Connectors>{io}'
            '</ssd:Connectors></ssd:Component>')


def _gain(a, src, b, dst, factor, offset) -> str:
    return (f'<ssd:Connection startElement="{a}" startConnector="{src}" endElement="{b}" '
            f'endConnector="{dst}"><ssc:LinearTransformation factor="{factor}" '
            f'offset="{offset}"/></ssd:Connection>')


def write_ssd(folder: str, seconds: float) -> str:
    """The two-plant SSD in ``folder`` (the FMUs copied beside it)."""
    from cosim.models.fmu.build import build
    os.makedirs(folder, exist_ok=True)
    comps, conns = [], []
    for name in ("reduced", "linear"):
        shutil.copy(build(name, "2.0").path, os.path.join(folder, f"{name}.fmu"))
        comps.append(_component(name, f"{name}.fmu", [("beta", "input"),
                                                      ("beta_dot", "input")]
                                + [(n, "output") for n in OUTS]))
    for a, b in (("reduced", "linear"), ("linear", "reduced")):
        for src, dst in (("u", "beta"), ("u_dot", "beta_dot")):
            conns.append(_gain(a, src, b, dst, 0.05, 0.001))
    with open(os.path.join(folder, "SystemStructure.ssd"), "w") as fh:
        fh.write(_ssd("bench", "".join(comps), "".join(conns), seconds))
    return folder


def write_reference_ssd(folder: str, seconds: float) -> str:
    """Dahlquist -> LinearTransformation -> Feedthrough, the Reference-FMUs (FMI 2.0)."""
    os.makedirs(folder, exist_ok=True)
    for name in ("Dahlquist", "Feedthrough"):
        shutil.copy(os.path.join(REFERENCE_FMUS, f"{name}.fmu"), folder)
    comps = (_component("dahlquist", "Dahlquist.fmu", [("x", "output")])
             + _component("feedthrough", "Feedthrough.fmu",
                          [("Float64_continuous_input", "input"),
                           ("Float64_continuous_output", "output")]))
    conn = _gain("dahlquist", "x", "feedthrough", "Float64_continuous_input", 2.0, 0.5)
    with open(os.path.join(folder, "SystemStructure.ssd"), "w") as fh:
        fh.write(_ssd("reference", comps, conn, seconds))
    return folder


def write_lqr_ssd(folder: str, seconds: float) -> str:
    """The lqr-step scenario on ``fmu:reduced`` as ``ssp export`` writes it, unpacked,
    under jacobi."""
    import zipfile
    from cosim.studies.export import export_scenario
    path = export_scenario("lqr-step", os.path.join(folder, "lqr-step.ssp"),
                           plant="fmu:reduced", coupling="jacobi")
    with zipfile.ZipFile(path) as zf:
        zf.extractall(folder)
    os.remove(path)
    ssd = os.path.join(folder, "SystemStructure.ssd")
    with open(ssd) as fh:
        text = fh.read()
    # the run's length: the DefaultExperiment's stopTime
    import re
    text = re.sub(r'stopTime="[^"]*"', f'stopTime="{seconds}"', text, count=1)
    with open(ssd, "w") as fh:
        fh.write(text)
    return folder


SYSTEMS = {"plants": write_ssd, "reference": write_reference_ssd, "lqr-step": write_lqr_ssd}


def libcosim(folder: str, seconds: float, every: int = 1, probe: str = ""):
    """Seconds per step of libcosim's own loop (``simulate_until``) stepping the SSD,
    a time-series observer on every output of every FMU, and the value of ``probe``
    ("component.output") at the end."""
    try:
        from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
    except Exception as exc:  # not installed, or its native library does not load
        return None, f"libcosimpy not usable: {type(exc).__name__}: {exc}"
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(folder)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    n = round(seconds / H)
    series = CosimObserver.create_time_series(buffer_size=n // every + 10)
    ex.add_observer(series)
    first = None
    for info in ex.slave_infos():
        for v in ex.slave_variables(info.index):
            if v.causality == CosimVariableCausality.OUTPUT.value and \
                    v.type == CosimVariableType.REAL.value:
                series.start_time_series(info.index, v.reference, CosimVariableType.REAL)
                if f"{info.name.decode()}.{v.name.decode()}" == probe:
                    first = (info.index, v.reference)
    t = time.perf_counter()
    ex.simulate_until(int(round(seconds * 1e9)))  # libcosim counts nanoseconds
    dt = (time.perf_counter() - t) / n
    last = obs.last_real_values(first[0], [first[1]])[0] if first else None
    del ex
    return dt, last


def ecos(folder: str, seconds: float, every: int = 1, probe: str = ""):
    """Seconds per step of ecos (ecospy) stepping the SSD (``step_until``; nothing
    recorded: its CSV writer would time the disk)."""
    try:
        from ecospy import EcosSimulation
    except Exception as exc:  # not installed, or libecosc does not load (libtbb12)
        return None, f"ecospy not usable: {type(exc).__name__}: {exc}"
    sim = EcosSimulation(step_size=H, ssp_path=folder)
    sim.init()
    t = time.perf_counter()
    sim.step_until(seconds)
    dt = (time.perf_counter() - t) / round(seconds / H)
    last = sim.get_real(probe.replace(".", "::", 1)) if probe else None
    sim.terminate()
    sim.free()
    return dt, last


def ours(folder: str, seconds: float, isolate: bool, native: bool = True, every: int = 1,
         probe: str = ""):
    """Seconds per step of this master running the SSD (the step loop's wall time), the
    last value of ``probe`` (else the first recorded output), the ticks the native loop
    stepped, and the probe's name."""
    from cosim.core.coupling import COUPLINGS
    from cosim.ssp import load_ssp, output_signals
    m = load_ssp(folder, isolate=isolate)
    m.coupling = COUPLINGS[m.coupling.name](native=native)
    sig = output_signals(m)
    r = m.run(seconds, record=sig, every=every)
    probe = probe if probe in sig else sig[0]
    return (r.wall_s / round(seconds / H), float(r[probe][-1]),
            r.metrics.get("native_ticks", 0), probe)


RUNS = ("libcosim", "ecos", "native", "python", "isolated", "isolated_python")


def _measure(folder: str, seconds: float, every: int, repeat: int, probe: str) -> dict:
    best = dict.fromkeys(RUNS)
    last, notes, native_ticks = {}, {}, 0
    for _ in range(repeat):
        for key in ("native", "python", "isolated", "isolated_python", "libcosim", "ecos"):
            if key in ("libcosim", "ecos"):
                dt, val = (libcosim if key == "libcosim" else ecos)(folder, seconds, every,
                                                                  probe)
                if dt is None:
                    notes[key] = val
                    continue
            else:
                dt, val, ticks, probe = ours(folder, seconds, key.startswith("isolated"),
                                             not key.endswith("python"), every, probe)
                native_ticks = max(native_ticks, ticks) if key == "native" else native_ticks
            last[key] = val
            best[key] = min(dt, best[key] or dt)
    us = {k: None if v is None else v * 1e6 for k, v in best.items()}
    ratios = {f"{k}_to_{peer}": us[k] / us[peer]
              for k in ("native", "python", "isolated", "isolated_python")
              for peer in ("libcosim", "ecos") if us[k] and us[peer]}
    return {"us_per_step": us, "ratios": ratios, "probe": probe, "final_probe": last,
            "native_ticks": native_ticks, "notes": notes}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--systems", default=",".join(SYSTEMS),
                    help="comma-separated, of: " + ", ".join(SYSTEMS))
    ap.add_argument("--out", default="results/benchmarks/ssp.json")
    args = ap.parse_args(argv)
    out = {"seconds": args.seconds, "h_s": H, "repeat": args.repeat, "systems": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.systems.split(","):
            seconds = min(args.seconds, LONGEST.get(name, args.seconds))
            folder = SYSTEMS[name](os.path.join(tmp, name), seconds)
            out["systems"][name] = {"seconds": seconds,
                                    **_measure(folder, seconds, EVERY[name], args.repeat,
                                               PROBE[name])}
            print(name, json.dumps(out["systems"][name]["us_per_step"]), flush=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(out, fh, indent=2)
    print(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
