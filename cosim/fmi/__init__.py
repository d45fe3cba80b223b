"""FMUs as components of the master: any FMI 2.0 or 3.0 FMU, Co-Simulation or Model Exchange.

Modules: :mod:`~cosim.fmi.archive` (the file and its checks), :mod:`~cosim.fmi.naming`
(ports, mapping, settings, feedthrough), :mod:`~cosim.fmi.instance` (what both kinds
share), :mod:`~cosim.fmi.cosim_slave` and :mod:`~cosim.fmi.model_exchange` (the two
kinds), :mod:`~cosim.fmi.isolated` and :mod:`~cosim.fmi.child` (an FMU in a child
process, over :mod:`cosim.core.pipe`). The project's own FMUs are built from C by
:mod:`cosim.models.fmu.build`.
fmpy is imported only inside this package.
"""

from __future__ import annotations

import math

from cosim.core.errors import ConfigurationError

__all__ = ["fmu"]


def fmu(path, *, name: str, mapping: dict | None = None, settings: dict | None = None,
        isolate: bool | None = None, step_timeout: float = 10.0, kind: str | None = None,
        feedthrough: bool | dict | None = None, input_motion=None, group=None):
    """An FMU as a component: a plant, a controller, a sensor, anything with ports.

    Parameters
    ----------
    path : str, path-like or FMUFile
        The ``.fmu`` file (FMI 2.0 or 3.0), or the :class:`~cosim.fmi.archive.FMUFile`
        already opened on it.
    name : str
        The component's name in the master.
    mapping : dict, optional
        ``{ours: theirs}``: the port ``ours`` is the FMU's variable ``theirs``. Ports that
        need no other name are named by their variables. Real, Integer and Boolean inputs
        and outputs (FMI 3.0: Float64/32, Int*/UInt*, Boolean) are all ports, carried as
        floats.
    settings : dict, optional
        ``{variable: value}``: parameters and start values of inputs, set before
        initialisation; text values are parsed by the variable's type.
    isolate : bool, optional
        Run the FMU in a child process, so that a crash or a hang of the FMU ends the run
        with an error instead of ending this process. Default: isolated, unless the FMU
        declares itself the project's own
        (:attr:`cosim.fmi.archive.FMUFile.in_process_by_default`).
    step_timeout : float, optional
        Isolated FMUs: seconds of wall time a step (or the set-up) may take before the
        child process is killed and the run fails (default 10).
    kind : {"CoSimulation", "ModelExchange"}, optional
        The interface to use (default: Co-Simulation where the FMU has it). A Model
        Exchange FMU is integrated by :class:`~cosim.fmi.model_exchange.ModelExchangeFMU`.
    feedthrough : bool or dict, optional
        Overrides what the FMU declares of its outputs' dependencies on its inputs:
        ``False`` (no output depends on an input of the same instant), ``True``, or
        ``{"y": ["u"]}`` per output by our port names (the outputs not named keep the
        declaration). Default: the declaration, by the rule of docs/semantics.md.
    group : ChildGroup, optional
        Isolated FMUs: share this group's child process with its other FMUs (one
        round trip a tick for those due together; :class:`cosim.fmi.isolated.ChildGroup`,
        what an SSP system's FMUs use). Default: the run's isolated FMUs without a group
        share one child process, each stepped alone in it
        (:meth:`cosim.fmi.isolated.IsolatedFMU.gather`), unless the FMU can be
        instantiated only once per process; ``ChildGroup()`` gives it one of its own.
        Such an FMU does not share a group given here either: it gets one of its own.
    input_motion : object, optional
        Model Exchange: how the inputs move inside a communication step
        (``input_motion.bind(inputs)`` returns ``motion(w, tau)``; picklable, for the
        child process). Default: held. A plant whose inputs are a motion known
        between the ticks passes its own.

    Returns
    -------
    Component
        A component with the FMU's ports; its period is given at ``Master.add``. It has
        feedthrough where the FMU declares an output that depends on an input
        (ModelStructure; see docs/semantics.md, "FMUs"), or where ``feedthrough`` says.

    Raises
    ------
    ConfigurationError
        A file that is not a usable FMU (FMI 1.0, no binary for this platform, duplicate
        variable names, ...), a mapping or setting naming what the FMU does not have, two
        inputs on one value reference, bad ``isolate``, ``step_timeout`` or
        ``feedthrough`` (naming a port the FMU does not have).

    Examples
    --------
    A controller exported by another tool, its ports renamed to the scenario's signals:

    >>> from cosim.core.master import Master
    >>> from cosim.fmi import fmu
    >>> m = Master(h=1e-3)
    >>> ctrl = m.add(fmu("pid.fmu", name="controller", mapping={"e": "error_in"},
    ...                  settings={"Kp": 2.0}), period=0.01)  # doctest: +SKIP
    """
    from cosim.fmi.archive import CS, ME, FMUFile
    from cosim.fmi.cosim_slave import CoSimulationFMU
    from cosim.fmi.isolated import ChildGroup, IsolatedFMU
    from cosim.fmi.model_exchange import ModelExchangeFMU
    if isolate is not None and not isinstance(isolate, bool):
        raise ConfigurationError(name, f"isolate={isolate!r}", variable="isolate",
                                 expected="True, False or None")
    try:
        step_timeout = float(step_timeout)
    except (TypeError, ValueError):
        step_timeout = math.nan
    if not (step_timeout > 0 and math.isfinite(step_timeout)):
        raise ConfigurationError(name, f"step timeout {step_timeout!r} s is refused",
                                 variable="step_timeout", expected="a positive number of "
                                 "seconds")
    f = path if isinstance(path, FMUFile) else FMUFile(path, name)
    kind = kind or f.default_kind()
    cls = {CS: CoSimulationFMU, ME: ModelExchangeFMU}.get(kind)
    if cls is None:
        f.check_kind(kind)  # refuses it, naming the kinds that exist
    kw = {"mapping": dict(mapping or {}), "settings": dict(settings or {})}
    if feedthrough is not None:
        kw["feedthrough"] = feedthrough
    if input_motion is not None and kind == ME:
        kw["input_motion"] = input_motion
    local = cls(f, name, **kw)
    if isolate is None:
        isolate = not f.in_process_by_default
    if group is not None and f.once_per_process(kind):
        group = ChildGroup()   # its globals are never shared: a process of its own
    return IsolatedFMU(local, kw, step_timeout, group=group) if isolate else local
