"""What every in-process FMU component shares: instantiation, typed values, the log, the end.

:class:`FMUInstance` is the part of a component that is the same for Co-Simulation
(:mod:`cosim.fmi.cosim_slave`) and Model Exchange (:mod:`cosim.fmi.model_exchange`): it
loads the FMU through fmpy's ``FMU2Slave``/``FMU3Slave``/``FMU2Model``/``FMU3Model`` by
the file's FMI adapter (:mod:`cosim.fmi.standards`, where the standards differ),
sets the settings, moves the ports' values in one call per type (buffers made once; the
all-Real case is one C call each way), keeps the FMU's log and ends the instance.

Two hooks let a layer above add what it knows about a particular FMU without this package
knowing it: ``on_setup(h)`` returns settings that depend on the base step; ``on_terminate(
component, t, message)`` is called where the FMU asks to end the simulation and may raise
a more specific :class:`~cosim.core.errors.SimulationError` than the generic one.
"""

from __future__ import annotations

import collections
import logging
import shutil

from cosim.core.component import Component, partly_feedthrough
from cosim.core.errors import ConfigurationError, CosimError, RunEnded, SimulationError
from cosim.fmi.archive import CS, FMUFile
from cosim.fmi.naming import (INT_RANGE, REAL_TYPES, Ports, int_range, resolve_settings,
                              structural_values)
from cosim.fmi.naming import feedthrough_outputs as declared_feedthrough
from cosim.fmi.standards import unregister_log_target

__all__ = ["FMUInstance", "FMUEnded", "end_of_simulation", "step_as_plant"]

log = logging.getLogger("cosim.fmi")


class FMUEnded(RunEnded):
    """The FMU asked to end the simulation (FMI 2 Terminated status, FMI 3
    terminateSimulation): a normal end of the run; carries the FMU's last message."""

    def __init__(self, component: str, message: str, *, time: float, path: str = ""):
        super().__init__(component, f"the FMU ended the simulation at t = {time:g} s "
                         f"({path}): {message}", time=time)
        self.message, self.path = message, path


def end_of_simulation(component, t: float, message: str):
    """Raise the error for an FMU that ended the simulation at ``t``: the component's
    ``on_terminate`` hook may raise a more specific one, else :class:`FMUEnded`."""
    hook = getattr(component, "on_terminate", None)
    if hook is not None:
        hook(component, t, message)
    raise FMUEnded(component.name, message, time=t, path=component.path)


def step_as_plant(component) -> None:
    """Step an FMU ``component`` (in-process or isolated) as a plant: where some of its
    outputs do not depend on its inputs (its state) and others do (a reaction force on
    an input acceleration), as one without feedthrough, whatever master steps it --
    the outputs that depend on the inputs are then read at the step's end, with the
    inputs the step integrated (docs/semantics.md, "FMUs"). An FMU whose every output
    depends on its inputs keeps its feedthrough."""
    if component.feedthrough and partly_feedthrough(component):
        component.feedthrough = False


def _status_label(status: int) -> str:
    return {1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal"}.get(int(status), str(status))


class FMUInstance(Component):
    """An FMU instance in this process, behind the component protocol (a base class).

    Parameters
    ----------
    file : FMUFile or path
        The FMU.
    name : str
        The component's name.
    mapping : dict, optional
        ``{ours: theirs}`` port names that differ from the FMU's variable names.
    settings : dict, optional
        ``{variable: value}`` parameters and input start values, set before
        initialisation (text is parsed by the variable's type).
    initial_inputs : dict, optional
        ``{port: value}`` inputs at t = 0 (by our names).
    feedthrough : bool or dict, optional
        Overrides the FMU's declared dependencies (docs/semantics.md, "FMUs"): True or
        False for the whole FMU, or ``{output: [inputs]}`` (our port names) for the
        outputs named; the others keep their declaration.
    """

    kind = CS

    def __init__(self, file, name: str, *, mapping: dict | None = None,
                 settings: dict | None = None, initial_inputs: dict | None = None,
                 feedthrough: bool | dict | None = None):
        self.name = name
        self.file = f = file if isinstance(file, FMUFile) else FMUFile(file, name)
        self.path = f.path
        f.check_kind(self.kind)
        # the settings first: structural parameters size the arrays among the ports
        self._settings = resolve_settings(f, settings, name)
        self.ports = p = Ports(f, mapping, name, structural_values(self._settings))
        self.inputs, self.outputs = p.inputs, p.outputs
        self.feedthrough = self._feedthrough(feedthrough)
        self.w = p.start_inputs(self._settings, initial_inputs, name)
        self._y = [0.0] * len(self.outputs)
        self.on_setup = None
        self.on_terminate = None
        self.messages = collections.deque(maxlen=50)
        self.warned: dict[str, int] = {}
        self._fmu = None
        self._unzip = None
        self._env = None
        self._started = False

    def _feedthrough(self, override) -> bool:
        """Whether an output depends on an input of the same instant: the FMU's
        declaration, or the caller's ``override``. Sets :attr:`feedthrough_outputs`,
        the names of those outputs."""
        p = self.ports
        if override is None:
            flags = declared_feedthrough(self.file, self.kind, p.in_vars, p.out_vars)
        elif isinstance(override, bool):
            self.feedthrough_outputs = frozenset(self.outputs if override else ())
            return override
        elif not isinstance(override, dict):
            raise ConfigurationError(self.name, f"feedthrough={override!r}",
                                     variable="feedthrough", expected="True, False or "
                                     "{output: [inputs it depends on]}")
        else:
            for out, ins in override.items():
                if out not in self.outputs:
                    raise ConfigurationError(self.name, f"{self.path}: feedthrough names no "
                                             f"output '{out}'", variable=out,
                                             expected="one of: " + ", ".join(self.outputs))
                for i in ins:
                    if i not in self.inputs:
                        raise ConfigurationError(self.name, f"{self.path}: feedthrough of "
                                                 f"'{out}' names no input '{i}'", variable=i,
                                                 expected="one of: "
                                                 + ", ".join(self.inputs))
            declared = declared_feedthrough(self.file, self.kind, p.in_vars, p.out_vars)
            flags = [bool(override[o]) if o in override else d
                     for o, d in zip(self.outputs, declared)]
        #: the outputs that depend on an input of the same instant (docs/semantics.md)
        self.feedthrough_outputs = frozenset(o for o, f in zip(self.outputs, flags) if f)
        return bool(self.feedthrough_outputs)

    # --- the FMU's log -----------------------------------------------------------------
    def on_log(self, status: int, category, message) -> None:
        """One message of the FMU's log: kept for the errors; a warning shown once."""
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        cat = category.decode("utf-8", "replace") if isinstance(category, bytes) else category
        self.messages.append(text)
        if int(status) == 1:  # fmi2Warning / fmi3Warning
            n = self.warned.get(text, 0)
            self.warned[text] = n + 1
            if n == 0:  # an FMU that warns every step would drown the run's own output
                log.warning("warning: component '%s' (%s): %s", self.name, self.path, text)
        else:  # discards and errors reach the user in the error the component raises
            log.debug("%s [%s] %s: %s", self.name, cat, _status_label(status), text)

    def last_message(self) -> str:
        return self.messages[-1] if self.messages else "(the FMU logged no message)"

    # --- set-up ------------------------------------------------------------------------
    def setup(self, h: float) -> None:
        import fmpy
        from fmpy.fmi1 import FMICallException
        if self._fmu is not None:  # a second run: start from a fresh instance
            self.terminate()
        self.h = h
        f = self.file
        self.messages.clear()
        try:
            self._unzip = fmpy.extract(f.path)
            self._instantiate()
            self._initialise(h)
        except FMICallException as exc:
            self._cleanup()
            raise ConfigurationError(self.name, f"{f.path}: {exc.function} failed during "
                                     f"set-up: {self.last_message()}",
                                     variable=exc.function, expected="an FMU that initialises "
                                     "with these settings") from None
        except CosimError:
            self._cleanup()
            raise
        except Exception as exc:  # the shared library does not load, a missing symbol, ...
            self._cleanup()
            raise ConfigurationError(self.name, f"{f.path}: cannot load the FMU: {exc}",
                                     variable="binaries/" + f.platform,
                                     expected="a binary that loads on this machine") from None
        self._started = True

    def _instantiate(self) -> None:
        f = self.file
        me = self.kind != CS
        kw = dict(guid=f.md.guid, unzipDirectory=self._unzip,
                  modelIdentifier=f.model_identifier(self.kind), instanceName=self.name)
        self._fmu, call = f.standard.make(kw, me, self)
        try:
            call()
        except Exception:
            if self._fmu.component:  # not fmpy's NULL check: something else failed
                raise
            function = f.standard.instantiate_function(me)
            raise SimulationError(self.name, f"{f.path}: {function} returned NULL: "
                                  f"{self.last_message()}", variable=function, time=0.0,
                                  expected="an FMU that instantiates") from None

    def set_value(self, name: str, value) -> None:
        """Set one variable by the FMU's name (a tunable parameter during the run)."""
        var = self.file.variables[name]
        t = self.file.standard.port_type(var) or var.type
        fmu, vr = self._fmu, [var.valueReference]
        values = value if isinstance(value, list) else [value]  # an array: all, row-major
        if t == "Boolean":
            fmu.setBoolean(vr, [bool(v) for v in values])
        elif t in REAL_TYPES or t == "Float32":
            getattr(fmu, "set" + t)(vr, [float(v) for v in values])
        elif t == "String":
            fmu.setString(vr, [str(v) for v in values])
        elif t == "Binary":
            fmu.setBinary(vr, [bytes(v) for v in values])
        else:
            getattr(fmu, "set" + t)(vr, [int(v) for v in values])

    def read(self, names) -> list[float]:
        """Values of the variables ``names`` (the FMU's names) as floats."""
        out = []
        for n in names:
            var = self.file.variables[n]
            t = self.file.standard.port_type(var)
            out.append(float(getattr(self._fmu, "get" + t)([var.valueReference])[0]))
        return out

    def _initialise(self, h: float) -> None:
        fmu, std = self._fmu, self.file.standard
        std.begin(fmu, self.t0)
        structural = [(v, val) for v, val in self._settings
                      if v.causality == "structuralParameter"]
        done = std.configure(fmu, structural, self.set_value)
        for var, val in self._settings:
            if var.name not in done:
                self.set_value(var.name, val)
        if self.on_setup is not None:
            for n, val in self.on_setup(h).items():
                self.set_value(n, val)
        std.enter_initialization(fmu, self.t0)
        self._make_io()
        self._win = list(self.w)
        self._push_inputs()
        fmu.exitInitializationMode()
        self._start()
        self._pull_outputs()

    # --- moving the ports' values ------------------------------------------------------
    def _make_io(self) -> None:
        """Per type one group of value references (outputs deduplicated: aliases are
        read once); Reals through ctypes buffers made once and fmpy's raw C call."""
        fmu, std = self._fmu, self.file.standard
        vt, rt = std.ctypes()
        real = std.real
        self._c_set, self._c_get = std.real_functions(fmu)

        def groups(variables, unique):
            """Per type: the value references (each once), every port's position among
            the values, the number of values (an array element's position is its
            variable's first plus its index; an aliased output reads its twin's)."""
            by = {}
            for v in variables:
                vrs, pos, off, n = by.setdefault(std.port_type(v), ([], [], {}, [0]))
                vr, idx = v.valueReference, getattr(v, "index", 0)
                if vr in off and (unique or idx > 0):
                    pos.append(off[vr] + idx)
                    continue
                off[vr] = n[0]
                n[0] += getattr(v, "size", 1)
                vrs.append(vr)
                pos.append(off[vr] + idx)
            return {t: (vrs, pos, n[0]) for t, (vrs, pos, off, n) in by.items()}
        ins = groups(self.ports.in_vars, unique=False)
        outs = groups(self.ports.out_vars, unique=True)
        t_in = [std.port_type(v) for v in self.ports.in_vars]
        t_out = [std.port_type(v) for v in self.ports.out_vars]
        self._in_real = [i for i, t in enumerate(t_in) if t == real]
        self._out_real = [i for i, t in enumerate(t_out) if t == real]
        vr_in, _, nv_in = ins.get(real, ([], [], 0))
        vr_out, where, nv_out = outs.get(real, ([], [], 0))
        # nValueReferences and nValues differ only where a variable is an array (FMI 3)
        self._vr_in, self._n_in = (vt * len(vr_in))(*vr_in), len(vr_in)
        self._buf_in = (rt * nv_in)()
        self._vr_out, self._n_out = (vt * len(vr_out))(*vr_out), len(vr_out)
        self._buf_out = (rt * nv_out)()
        # the raw calls' arguments, made once: the buffers' contents change, not they
        self._set_args = std.real_args(fmu.component, self._vr_in, self._n_in, self._buf_in,
                                       nv_in)
        self._get_args = std.real_args(fmu.component, self._vr_out, self._n_out,
                                       self._buf_out, nv_out)
        self._out_where = where  # position in the buffer of each Real output
        self._all_real_in = len(self._in_real) == len(t_in)
        self._plain_out = (len(self._out_real) == len(t_out) and where == list(range(len(where))))
        self._in_other = [(getattr(fmu, "set" + t), vrs, [i for i, tt in enumerate(t_in)
                                                          if tt == t], t)
                          for t, (vrs, _, _) in ins.items() if t != real]
        # an integer port carries its value as a float: exact within +-2^53
        self._int_range = {t: int_range(t, port=True) for _, _, _, t in self._in_other
                           if t in INT_RANGE}
        self._out_other = [(getattr(fmu, "get" + t), vrs, pos,
                            [i for i, tt in enumerate(t_out) if tt == t], nv)
                           for t, (vrs, pos, nv) in outs.items() if t != real]

    def _push_inputs(self) -> None:
        w = self._win
        if self._n_in:
            self._buf_in[:] = w if self._all_real_in else [w[i] for i in self._in_real]
            self._c_set(*self._set_args)
        for setter, vrs, idx, t in self._in_other:
            if t == "Boolean":
                setter(vrs, [w[i] != 0.0 for i in idx])
            elif t == "Float32":
                setter(vrs, [w[i] for i in idx])
            else:  # integers: the nearest (a float port carries them), if it fits
                values = [int(round(w[i])) for i in idx]
                lo, hi = self._int_range[t]
                if not all(lo <= v <= hi for v in values):
                    j = next(j for j, v in enumerate(values) if not lo <= v <= hi)
                    raise SimulationError(self.name, f"{self.path}: input {values[j]} does "
                                          f"not fit {t}", variable=self.inputs[idx[j]],
                                          expected=f"an integer in [{lo}, {hi}]")
                setter(vrs, values)

    # --- the state, saved and put back (the implicit coupling's rollback)
    @property
    def can_save_state(self) -> bool:
        """Whether the FMU can get and set its state (``canGetAndSetFMUstate`` of the
        interface it runs through)."""
        md = self.file.md
        interface = md.coSimulation if self.kind == CS else md.modelExchange
        return bool(getattr(interface, "canGetAndSetFMUstate", False))

    def save_state(self):
        """The FMU's state (``fmi2GetFMUstate``, ``fmi3GetFMUState``)."""
        if not self.can_save_state:
            raise ConfigurationError(self.name, f"{self.path} cannot get and set its "
                                     "state", variable="canGetAndSetFMUstate",
                                     expected="an FMU with canGetAndSetFMUstate")
        return self._fmu.getFMUState()

    def restore_state(self, state) -> None:
        self._fmu.setFMUState(state)

    def free_state(self, state) -> None:
        self._fmu.freeFMUState(state)

    def _pull_outputs(self) -> None:
        if self._n_out:
            self._c_get(*self._get_args)
        if self._plain_out:
            self._y = self._buf_out[:]
            return
        y = [0.0] * len(self.outputs)
        buf, where = self._buf_out, self._out_where
        for j, i in enumerate(self._out_real):
            y[i] = buf[where[j]]
        for getter, vrs, pos, idx, nv in self._out_other:
            vals = getter(vrs, nv) if nv != len(vrs) else getter(vrs)
            for j, i in enumerate(idx):
                y[i] = float(vals[pos[j]])
        self._y = y

    def get_outputs(self):
        return self._y

    def output_index(self, name: str) -> int:
        self._not_a_port(name, "output")
        return super().output_index(name)

    def input_index(self, name: str) -> int:
        self._not_a_port(name, "input")
        return super().input_index(name)

    def _not_a_port(self, name: str, what: str) -> None:
        """A String or Binary (or Clock) variable is no port: say so by its type."""
        ports = self.outputs if what == "output" else self.inputs
        var = self.file.variables.get(name)
        if name not in ports and var is not None and var.causality == what:
            raise ConfigurationError(self.name, f"{self.path}: {what} '{name}' is a "
                                     f"{var.type}, which is no port", variable=name,
                                     expected="a Real, Integer, Boolean or Enumeration "
                                     f"{what} (a {var.type} is settable as a parameter "
                                     "or start value only)")

    def _ended(self, t: float):
        """The FMU asked to end the simulation at ``t``."""
        try:
            self._pull_outputs()
        except Exception:  # outputs may not be readable any more; the end is the news
            pass
        end_of_simulation(self, t, self.last_message())

    def _step_failed(self, exc, t: float):
        """An FMI call failed during the step from ``t``: one SimulationError."""
        raise SimulationError(self.name, f"{exc.function} returned "
                              f"{_status_label(exc.status)} at t = {t:g} s ({self.path}): "
                              f"{self.last_message()}", time=t,
                              expected="a successful step") from None

    # --- the end -----------------------------------------------------------------------
    def terminate(self) -> None:
        fmu = self._fmu
        try:
            if fmu is not None and self._started:
                try:
                    fmu.terminate()
                except Exception:  # an FMU in its error state refuses; free it anyway
                    pass
        finally:
            self._cleanup()

    def _cleanup(self) -> None:
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            try:  # fmpy's freeInstance also unloads the library; without an instance
                if getattr(fmu, "component", None):  # (instantiate returned NULL) unload it
                    fmu.freeInstance()
                else:
                    fmu.freeLibrary()
            except Exception:
                pass
        unregister_log_target(self._env)
        self._env = None
        if self._unzip is not None:
            shutil.rmtree(self._unzip, ignore_errors=True)
            self._unzip = None
        self._started = False
