"""An SSP system as a :class:`~cosim.core.master.Master`, and its run to files.

:func:`load_ssp` builds the master: one :func:`cosim.fmi.fmu` component per FMU of the
flattened system (:mod:`cosim.ssp.reader`), named by its path, its parameters set, its
period the OSP step size hint; one connection per input, carrying the connection's
transformations and unit conversions as modifiers. :func:`run_ssp` runs it and writes
``trajectory.csv`` and ``summary.json``: every component output the SSD declares as
``component.connector`` and every system's output connector as ``system.connector``
(the top-level system by its name, a nested one by its path: ``sys.y``, ``sub.y``),
computed from the component output behind it through the connections' transformations.

The coupling (docs/semantics.md, "Couplings"): what the caller says; else the one our
own annotation names (an export writes it); else ``jacobi`` for an SSD written for
libcosim (it carries the OSP ``FixedStepAlgorithm``); else ``feedthrough``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from cosim.core.artifacts import Outcome, file_sha256
from cosim.core.connection import apply_chain
from cosim.core.errors import ConfigurationError, CosimError
from cosim.core.master import COUPLINGS, Master
from cosim.ssp.reader import SSPError, System, read_ssp, ssp_kind

__all__ = ["load_ssp", "run_ssp", "Experiment", "choose_coupling", "output_signals"]

#: SSP connector kinds and the FMU causalities each may name
_CAUSALITY = {"input": ("input",), "output": ("output",), "inout": ("input", "output"),
              "parameter": ("parameter", "structuralParameter", "input"),
              "calculatedParameter": ("calculatedParameter",)}


@dataclass(frozen=True)
class Experiment:
    """The SSD's DefaultExperiment: ``start`` and ``stop`` (s; stop None if not given)
    and the base ``step`` (s) the master runs at."""
    start: float
    stop: float | None
    step: float


def choose_coupling(system: System, coupling: str | None) -> str:
    """The coupling to run ``system`` with (see the module's docstring)."""
    chosen = coupling or system.coupling or ("jacobi" if system.osp else "feedthrough")
    if chosen not in COUPLINGS:
        where = "the SSD's annotation" if coupling is None else "coupling"
        raise SSPError(system.file, where, f"coupling {chosen!r} is unknown",
                       expected=" or ".join(COUPLINGS))
    return chosen


def _check_connectors(system: System, comp, fmu_file) -> None:
    variables = fmu_file.variables
    for c in comp.connectors.values():
        element = f"connector '{comp.name}.{c.name}'"
        var = variables.get(c.name)
        if var is None:
            raise SSPError(system.file, element, f"the FMU {os.path.basename(comp.source)} "
                           f"has no variable '{c.name}'", expected="a connector named as a "
                           "variable of the FMU")
        if var.causality not in _CAUSALITY.get(c.kind, ()):
            raise SSPError(system.file, element, f"is a {c.kind} connector of the FMU's "
                           f"{var.causality} '{c.name}'", expected=f"a {c.kind} variable")
        have = ssp_kind(var.type)
        if c.type is not None and c.type != have:
            raise SSPError(system.file, element, f"is a {c.type} connector of the FMU's "
                           f"{have} '{c.name}'", expected=f"a {have} connector")


def _apply_settings(system: System, settings: dict) -> None:
    """``--set NAME=VALUE``: a system's input or parameter connector by its spelled
    name (``sys.x``, ``sub.x``; a top-level one also by its bare name ``x``) onto every
    component connector it feeds, or ``component.parameter`` directly."""
    for name, value in settings.items():
        key = system.connector_key(name)
        if key is not None and system.system_connectors[key].kind in ("input", "parameter",
                                                                      "inout"):
            system.set_connector(key, value)
            continue
        comp, dot, rest = name.partition(".")  # an FMU's variable names may have dots
        if dot and comp in system.components:
            system.components[comp].parameters[rest] = value
            continue
        top = f"{system.name}."
        known = sorted(k[len(top):] if k.startswith(top) else k
                       for k, c in system.system_connectors.items()
                       if c.kind in ("input", "parameter", "inout"))
        raise SSPError(system.file, f"parameter '{name}'", "no such system connector or "
                       "component", expected="one of: " + (", ".join(known) or "(none)")
                       + ", or COMPONENT.PARAMETER")


def _add_table(master: Master, system: System, comp) -> None:
    """A signal table (:mod:`cosim.ssp.table`): its output connectors' columns."""
    from cosim.ssp.table import SignalTable, read_table
    element = f"component '{comp.name}'"
    if comp.parameters:
        raise SSPError(system.file, element, "parameters bound to a signal table: "
                       + ", ".join(comp.parameters), expected="no parameters (a table "
                       "has none)")
    names = list(comp.connectors)
    times, values = read_table(system.file, element, comp.source, names)
    hold = {n for n, c in comp.connectors.items()
            if c.type in ("Integer", "Enumeration", "Boolean")}
    try:
        master.add(SignalTable(comp.name, times, values, hold), period=comp.step_hint)
    except ConfigurationError as exc:
        raise SSPError(system.file, element, exc.detail, expected=exc.expected) from None


def _unprefixed(comp, variables) -> None:
    """Parameter names that repeat the component's name (``dq.k`` in a binding of
    ``dq``, as some tools write component-level .ssv/.ssm files) are the FMU's ``k``
    where the FMU has ``k`` and no ``dq.k``."""
    prefix = comp.name.rpartition("/")[2] + "."
    for p in list(comp.parameters):
        if p not in variables and p.startswith(prefix) and p[len(prefix):] in variables:
            comp.parameters.setdefault(p[len(prefix):], comp.parameters[p])
            del comp.parameters[p]


def load_ssp(path, *, coupling: str | None = None, h: float | None = None,
             settings: dict | None = None, isolate: bool | None = None,
             seed: int = 0, step_timeout: float = 10.0, loops: str | None = None) -> Master:
    """An SSP system as a master, ready to run.

    Parameters
    ----------
    path : str or path-like
        An ``.ssp`` archive, an ``.ssd`` file or a folder with ``SystemStructure.ssd``.
    coupling : {"jacobi", "feedthrough", "implicit", "strong"}, optional
        Default: as the module's docstring says.
    h : float, optional
        The base step (s); default the OSP ``FixedStepAlgorithm`` base step, else 1 ms.
    settings : dict, optional
        ``{name: value}``: a system's input or parameter connector by its name
        (``sys.x`` for the top-level system ``sys``, ``sub.x`` for a nested one; a
        top-level connector also as ``x``), onto every component connector it feeds,
        or ``component.parameter``; text is parsed by the variable's type.
    isolate : bool, optional
        Run each FMU in a child process (default: as :func:`cosim.fmi.fmu`, a user's
        FMU isolated).
    seed : int, optional
        The master's seed.
    step_timeout : float, optional
        Isolated FMUs: seconds a step may take.
    loops : {None, "fixed-point", "newton"}, optional
        How algebraic loops are solved (:class:`~cosim.core.master.Master`); default
        the SSD's own annotation, else refused.

    Returns
    -------
    Master
        Components named as in the SSD (``sub/comp`` in a nested system);
        ``master.default_experiment`` (:class:`Experiment`), ``master.ssp`` (the
        :class:`~cosim.ssp.reader.System`).

    Raises
    ------
    SSPError
        For a file refused (what :func:`~cosim.ssp.reader.read_ssp` refuses, a connector
        or parameter the FMU does not have, a period that is not a multiple of the base
        step), before any FMU is loaded.

    Examples
    --------
    >>> import cosim
    >>> m = cosim.load_ssp("system.ssp")          # doctest: +SKIP
    >>> r = m.run(m.default_experiment.stop)       # doctest: +SKIP
    """
    from cosim.fmi import fmu
    from cosim.fmi.archive import FMUFile
    from cosim.fmi.isolated import ChildGroup
    system = read_ssp(path)
    group = ChildGroup()  # the system's isolated FMUs share one child process (but those
    #                       instantiated only once per process: cosim.fmi.fmu)
    chosen = choose_coupling(system, coupling)
    _apply_settings(system, dict(settings or {}))
    step = h if h is not None else (system.base_step or 1e-3)
    try:
        master = Master(h=step, seed=seed, coupling=chosen, loops=loops or system.loops)
    except ConfigurationError as exc:
        what = "base step" if exc.variable == "h" else exc.variable or "master"
        raise SSPError(system.file, what, exc.detail, expected=exc.expected) from None
    master.ssp = system
    master.default_experiment = Experiment(system.start, system.stop, master.h)
    for comp in system.components.values():
        element = f"component '{comp.name}'"
        if comp.kind == "table":
            _add_table(master, system, comp)
            continue
        try:
            f = FMUFile(comp.source, comp.name)
        except ConfigurationError as exc:
            raise SSPError(system.file, element, exc.detail, expected=exc.expected) from None
        _check_connectors(system, comp, f)
        _unprefixed(comp, f.variables)
        for p in comp.parameters:
            if p not in f.variables:
                raise SSPError(system.file, f"parameter '{comp.name}.{p}'", "the FMU "
                               f"{os.path.basename(comp.source)} has no such variable",
                               expected="a parameter of the FMU")
        try:
            c = fmu(f, name=comp.name, settings=comp.parameters, isolate=isolate,
                    kind=comp.kind, step_timeout=step_timeout, group=group)
            master.add(c, period=comp.step_hint)
            group.set_period(comp.name, master.period[comp.name])
        except ConfigurationError as exc:
            what = f"{element}, variable '{exc.variable}'" if exc.variable else element
            raise SSPError(system.file, what, exc.detail, expected=exc.expected) from None
    for link in system.links:
        if link.external:
            continue  # a top-level input: fed from outside (an SSP plant), else its start
        try:
            master.connect(link.src, link.dst, modifiers=link.modifiers)
        except ConfigurationError as exc:
            raise SSPError(system.file, link.element, exc.detail,
                           expected=exc.expected) from None
    return master


def output_signals(master: Master) -> list[str]:
    """Every output of the system as ``Component.connector``: the output connectors the
    SSD declares of each component (all of the FMU's outputs where it declares none)."""
    out = []
    for comp in master.ssp.components.values():
        c = master.components[comp.name]
        declared = [n for n, k in comp.connectors.items() if k.kind in ("output", "inout")
                    and n in c.outputs]
        has_outputs = any(k.kind in ("output", "inout") for k in comp.connectors.values())
        out += [f"{comp.name}.{n}" for n in (declared if has_outputs else c.outputs)]
    return out


def fmu_hashes(master: Master) -> dict[str, str]:
    """``{component: sha256 of its FMU file}``."""
    return {comp.name: file_sha256(comp.source) for comp in master.ssp.components.values()}


def run_ssp(path, out_dir: str | None = None, *, stop_time: float | None = None,
            h: float | None = None, coupling: str | None = None, record_every: int = 1,
            settings: dict | None = None, isolate: bool | None = None,
            progress=False, real_time: float | None = None,
            loops: str | None = None) -> Outcome:
    """Run an SSP; its outcome writes trajectory.csv and summary.json.

    Parameters
    ----------
    path : str or path-like
        The SSP (see :func:`load_ssp`).
    out_dir : str, optional
        Write the files there at once (else :meth:`Outcome.write`; the command line's
        default is ``results/ssp``).
    stop_time : float, optional
        Default: the DefaultExperiment's stopTime.
    h, coupling, settings, isolate, loops
        As :func:`load_ssp`.
    record_every : int
        Record every N-th base step.
    real_time : float, optional
        Pace the run to the wall clock at this factor (``Master.run``).

    Returns
    -------
    Outcome
        The summary: file, coupling, start and stop, h, status, the FMUs' hashes, the
        components' periods, wall time; ``outcome.data`` the record.

    Raises
    ------
    SSPError
        A refused file, before any step (nothing written).
    SimulationError
        A failure during the run, after what was recorded is written
        (``exc.outcome``).
    """
    master = load_ssp(path, coupling=coupling, h=h, settings=settings, isolate=isolate,
                      loops=loops)
    system, exp = master.ssp, master.default_experiment
    stop = stop_time if stop_time is not None else exp.stop
    if stop is None:
        raise SSPError(system.file, "DefaultExperiment", "no stop time", expected="a "
                       "DefaultExperiment stopTime or a stop time")
    signals = output_signals(master)
    hashes = fmu_hashes(master)  # each FMU hashed once: the summary and its provenance
    summary = {"file": os.path.basename(str(path)), "system": system.name,
               "coupling": master.coupling.name, "start_time_s": exp.start,
               "stop_time_s": float(stop), "h_s": master.h,
               "components": {n: {"fmu": os.path.basename(c.source),
                                  "period_s": master.period[n] * master.h}
                              for n, c in system.components.items()},
               "fmu_sha256": hashes, "settings": dict(settings or {})}
    error = None
    try:
        result = master.run(stop, record=signals, every=record_every, progress=progress,
                            start_time=exp.start, real_time=real_time)
    except CosimError as exc:
        if exc.result is None:
            raise
        error, result = exc, exc.result
    for key, (src, mods) in master.ssp.system_outputs.items():  # as SSP names them
        if src in result:
            result.add_column(key, [apply_chain(mods, v) for v in result[src]])
            signals.append(key)
    summary.update({"status": result.status, "error": None if error is None else str(error),
                    "t_end_s": result.t_end, "rows": len(result), "wall_s": result.wall_s,
                    "signals": signals})
    for key in ("real_time", "loops"):
        if key in result.metrics:
            summary[key] = result.metrics[key]
    outcome = Outcome(summary, [lambda art: art.csv("trajectory.csv", result)],
                      coupling=master.coupling.name, data=result,
                      fmus={n: {"path": c.source, "sha256": hashes[n]}
                            for n, c in system.components.items()})
    return outcome.finish(out_dir, error)
