"""Any FMU as a component of the master: FMI 2.0 or 3.0, Co-Simulation or Model Exchange.

Co-Simulation goes through fmpy's ``FMU2Slave`` / ``FMU3Slave``; Model Exchange through
``FMU2Model`` / ``FMU3Model``, integrated by scipy (DOP853, tight tolerances) with the
FMU's event indicators located on the solver's dense output. Value references are resolved
once when the component is made; each step then makes one call that sets all inputs, the
step, and one call that gets all outputs (fmpy's checked C calls on buffers made once).

Variables are mapped to the scenario's signals by name: ``mapping`` holds pairs
``ours -> theirs`` (``--map ours=theirs``); names that match need no entry. Units are
checked where both sides declare them (``SIGNAL_UNITS`` for ours, the FMU's unit
definitions for theirs). A file that is not an FMU, has no binary for this platform, has
an unsupported FMI version or kind, or a mapping or setting naming a variable that does
not exist is refused with a ConfigurationError that names the file, the variable and what
exists instead.

Kinematic inputs (``X``, ``X_dot``, ``X_ddot`` under our names) are extrapolated within
a Model Exchange step by their Taylor polynomial, as :class:`cosim.plants.analytic.ModelPlant`
does; the project's own Co-Simulation FMUs do the same inside ``doStep``.

``make_fmu_plant`` builds the plants ``fmu:NAME`` (FMI 2.0 CS), ``fmu3:NAME`` (FMI 3.0 CS),
``fmu-me:NAME`` and ``fmu3-me:NAME`` (Model Exchange) for NAME in reduced, linear,
linear-di, ker, and ``path/to/any.fmu`` (or ``fmu:path``, ``fmu-me:path``) for a user's own.
"""

from __future__ import annotations

import collections
import logging
import os
import shutil
import zipfile
from ctypes import byref, c_double
from pathlib import Path

from cosim.core.component import Component
from cosim.core.errors import BallOffPlate, ConfigurationError, CosimError, SimulationError

log = logging.getLogger("cosim.fmu")

#: units of the scenario's signals (ours), as a unit name and base-unit exponents
SIGNAL_UNITS = {}
for _n in ("alpha", "beta", "theta_x", "theta_y"):
    SIGNAL_UNITS[_n] = ("rad", {})
    SIGNAL_UNITS[_n + "_dot"] = ("rad/s", {"s": -1})
    SIGNAL_UNITS[_n + "_ddot"] = ("rad/s2", {"s": -2})
for _n in ("u", "v", "x", "y"):
    SIGNAL_UNITS[_n] = ("m", {"m": 1})
    SIGNAL_UNITS[_n + "_dot"] = ("m/s", {"m": 1, "s": -1})
    SIGNAL_UNITS[_n + "_ddot"] = ("m/s2", {"m": 1, "s": -2})
for _n in ("omega_u", "omega_v", "omega_w"):
    SIGNAL_UNITS[_n] = ("rad/s", {"s": -1})
SIGNAL_UNITS["F1"] = SIGNAL_UNITS["F2"] = ("N", {"kg": 1, "m": 1, "s": -2})

_REAL = ("Real", "Float64")
_CS, _ME = "CoSimulation", "ModelExchange"


def _exponents(base) -> dict:
    """Base-unit exponents of an fmpy BaseUnit, without rad (angles are dimensionless)."""
    return {k: getattr(base, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd")
            if getattr(base, k)}


# FMI 2 loggers are variadic; fmpy formats the messages in a native proxy that forwards to
# ONE process-wide Python callback (the last one given to addLoggerProxy). So there is one
# logger for all components, never freed, that finds the component by its environment
# pointer and passes any other FMU's messages on to fmpy's default printer.
_LOG_TARGETS: dict = {}
_LOG_IDS = iter(range(1, 1 << 62))
_FMI2_LOGGER = None


def _dispatch_fmi2_log(env, instance, status, category, message):
    target = _LOG_TARGETS.get(env)
    if target is not None:
        target._on_log(status, category, message)
    else:
        from fmpy.fmi1 import printLogMessage
        printLogMessage(env, instance, status, category, message)


def _fmi2_logger():
    global _FMI2_LOGGER
    if _FMI2_LOGGER is None:
        from fmpy.fmi2 import fmi2CallbackLoggerTYPE
        _FMI2_LOGGER = fmi2CallbackLoggerTYPE(_dispatch_fmi2_log)
    return _FMI2_LOGGER


def _register_log_target(component) -> int:
    env = next(_LOG_IDS)
    _LOG_TARGETS[env] = component
    return env


def _fmi_version(xml: bytes) -> str | None:
    """The fmiVersion attribute of a model description, read before parsing the rest."""
    import io
    import xml.etree.ElementTree as ET
    try:
        for _, el in ET.iterparse(io.BytesIO(xml), events=("start",)):
            return el.get("fmiVersion", "")
    except ET.ParseError:
        return None  # unreadable: reported when the whole file is parsed
    return None


class FMUFile:
    """An FMU file, opened and checked once: model description, kinds, binary."""

    def __init__(self, path, component: str = "plant"):
        self.path = str(path)
        self.component = component
        p = self.path
        if not os.path.isfile(p):
            raise ConfigurationError(component, f"{p}: no such file", variable="plant",
                                     expected="an existing .fmu file")
        if not zipfile.is_zipfile(p):
            raise ConfigurationError(component, f"{p} is not an FMU (not a zip archive)",
                                     variable="plant", expected="an .fmu archive")
        with zipfile.ZipFile(p) as zf:
            names = zf.namelist()
        if "modelDescription.xml" not in names:
            raise ConfigurationError(component, f"{p} is not an FMU (no modelDescription.xml)",
                                     variable="modelDescription.xml",
                                     expected="an .fmu archive with a modelDescription.xml")
        with zipfile.ZipFile(p) as zf:
            version = _fmi_version(zf.read("modelDescription.xml"))
        if version is not None and not (version == "2.0" or version.startswith("3.")):
            raise ConfigurationError(component, f"{p}: FMI version {version or '(none)'} is "
                                     "not supported", variable="fmiVersion",
                                     expected="FMI 2.0 or 3.0")
        import fmpy
        try:
            md = fmpy.read_model_description(p, validate=False)
        except Exception as exc:  # a broken XML file
            raise ConfigurationError(component, f"{p}: unreadable modelDescription.xml: "
                                     f"{str(exc).splitlines()[0]}",
                                     variable="modelDescription.xml",
                                     expected="a valid FMI 2.0 or 3.0 model description") from None
        self.md = md
        self.version = md.fmiVersion
        if not (self.version == "2.0" or self.version.startswith("3.")):
            raise ConfigurationError(component, f"{p}: FMI version {self.version} is not "
                                     "supported", variable="fmiVersion",
                                     expected="FMI 2.0 or 3.0")
        self.fmi3 = self.version.startswith("3.")
        self.kinds = tuple(k for k, el in ((_CS, md.coSimulation), (_ME, md.modelExchange))
                           if el is not None)
        if not self.kinds:
            raise ConfigurationError(component, f"{p} supports neither Co-Simulation nor "
                                     "Model Exchange", variable="kind",
                                     expected="an FMU with a CoSimulation or ModelExchange "
                                     "interface")
        self.platform = fmpy.platform_tuple if self.fmi3 else fmpy.platform
        self._names = names
        self.variables = {v.name: v for v in md.modelVariables}
        self.units = {u.name: u for u in md.unitDefinitions}

    def check_kind(self, kind: str) -> None:
        if kind not in (_CS, _ME):
            raise ConfigurationError(self.component, f"{self.path}: unknown FMU kind '{kind}'",
                                     variable="kind", expected=f"{_CS} or {_ME}")
        if kind not in self.kinds:
            raise ConfigurationError(self.component, f"{self.path} has no {kind} interface",
                                     variable="kind",
                                     expected="one of the kinds it has: " + ", ".join(self.kinds))
        ident = self.model_identifier(kind)
        import fmpy
        lib = f"binaries/{self.platform}/{ident}{fmpy.sharedLibraryExtension}"
        if lib not in self._names:
            have = sorted({n.split("/")[1] for n in self._names
                           if n.startswith("binaries/") and n.count("/") >= 2 and n.split("/")[1]})
            raise ConfigurationError(self.component, f"{self.path} has no binary for this "
                                     f"platform ({lib})", variable=self.platform,
                                     expected="a binary for " + self.platform + "; it has: "
                                     + (", ".join(have) if have else "no binaries"))

    def model_identifier(self, kind: str) -> str:
        el = self.md.coSimulation if kind == _CS else self.md.modelExchange
        return el.modelIdentifier

    def names(self, *causalities) -> list[str]:
        return [v.name for v in self.md.modelVariables if v.causality in causalities]

    def unit_of(self, var) -> str | None:
        u = var.unit
        if u is None and var.declaredType is not None:
            u = getattr(var.declaredType, "unit", None)
        return u

    def check_unit(self, ours: str, var) -> None:
        """Refuse a variable whose declared unit is not that of our signal ``ours``."""
        theirs = self.unit_of(var)
        if theirs is None or ours not in SIGNAL_UNITS:
            return
        name, exps = SIGNAL_UNITS[ours]
        if theirs == name:
            return
        unit = self.units.get(theirs)
        base = unit.baseUnit if unit is not None else None
        if base is not None and _exponents(base) == exps and base.factor == 1.0 \
                and base.offset == 0.0:
            return
        raise ConfigurationError(self.component, f"{self.path}: variable '{var.name}' is in "
                                 f"'{theirs}' but signal '{ours}' is in '{name}'",
                                 variable=var.name, expected=f"unit '{name}' (or one with the "
                                 "same base units and factor 1)")


def _parse_start(component, path, var, text):
    t = var.type
    try:
        if t in _REAL or t == "Float32":
            return float(text)
        if t == "Boolean":
            s = str(text).strip().lower()
            if s in ("1", "true", "yes", "on"):
                return True
            if s in ("0", "false", "no", "off"):
                return False
            raise ValueError(text)
        if t in ("Integer", "Enumeration") or t.startswith(("Int", "UInt")):
            return int(text)
        return str(text)
    except (TypeError, ValueError):
        raise ConfigurationError(component, f"{path}: {var.name}={text!r} is not a {t}",
                                 variable=var.name, expected=f"a {t} value") from None


class FMUComponent(Component):
    """An FMU stepped by the master.

    Parameters
    ----------
    path: the .fmu file.
    name: component name.
    kind: "CoSimulation" or "ModelExchange" (default: Co-Simulation if it has it).
    mapping: ``{our_signal: fmu_variable}`` for names that differ.
    start_values: ``{fmu_variable: value}`` for parameters and inputs, set before
        initialisation.
    initial_inputs: ``{our_signal: value}`` inputs at t = 0.
    substeps: for the project's FMUs, RK4 sub-steps per base step (sets rk4.h_max).
    feedthrough: whether the outputs depend on the inputs of the same tick (default False:
        a plant).
    rtol, atol: Model Exchange integration tolerances.
    """

    def __init__(self, path, name: str = "plant", kind: str | None = None,
                 mapping: dict | None = None, start_values: dict | None = None,
                 initial_inputs: dict | None = None, substeps: int | None = None,
                 feedthrough: bool = False, rtol: float = 1e-10, atol: float = 1e-12):
        self.name = name
        self.file = f = FMUFile(path, name)
        self.path = f.path
        self.kind = kind or (_CS if _CS in f.kinds else _ME)
        f.check_kind(self.kind)
        self.feedthrough = bool(feedthrough)
        self.rtol, self.atol = float(rtol), float(atol)
        mapping = dict(mapping or {})
        reals_in = [v for v in f.md.modelVariables if v.causality == "input" and v.type in _REAL]
        reals_out = [v for v in f.md.modelVariables
                     if v.causality == "output" and v.type in _REAL]
        ports = reals_in + reals_out
        available = [v.name for v in ports]
        theirs_to_ours = {}
        for ours, theirs in mapping.items():
            var = f.variables.get(theirs)
            if var is None or var not in ports:
                what = (f"the FMU has no variable '{theirs}'" if var is None else
                        f"'{theirs}' is a {var.causality} {var.type}, not a real input or "
                        "output")
                raise ConfigurationError(name, f"{f.path}: --map {ours}={theirs}: {what}",
                                         variable=theirs,
                                         expected="one of: " + ", ".join(available))
            if theirs in theirs_to_ours:
                raise ConfigurationError(name, f"{f.path}: '{theirs}' is mapped twice",
                                         variable=theirs, expected="one --map per variable")
            theirs_to_ours[theirs] = ours
        self._in_vars = reals_in
        self._out_vars = reals_out
        self.inputs = tuple(theirs_to_ours.get(v.name, v.name) for v in reals_in)
        self.outputs = tuple(theirs_to_ours.get(v.name, v.name) for v in reals_out)
        for names in (self.inputs, self.outputs):
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise ConfigurationError(name, f"{f.path}: two FMU variables map to signal "
                                         f"'{dup[0]}'", variable=dup[0],
                                         expected="distinct signal names")
        for ours, var in zip(self.inputs + self.outputs, reals_in + reals_out):
            f.check_unit(ours, var)
        self._in_vr = [v.valueReference for v in reals_in]
        self._out_vr = [v.valueReference for v in reals_out]
        # start values, by FMU variable name
        settable = [v.name for v in f.md.modelVariables
                    if v.causality in ("parameter", "input", "structuralParameter")]
        self._starts = []
        for key, text in (start_values or {}).items():
            var = f.variables.get(key)
            if var is None or var.name not in settable:
                raise ConfigurationError(name, f"{f.path}: no parameter or input '{key}'",
                                         variable=key, expected="one of: " + ", ".join(settable))
            self._starts.append((var, _parse_start(name, f.path, var, text)))
        self.substeps = substeps
        if substeps is not None:
            if "rk4.h_max" not in f.variables:
                raise ConfigurationError(name, f"{f.path}: 'substeps' applies to the "
                                         "project's own FMUs only (no rk4.h_max)",
                                         variable="substeps", expected="one of: "
                                         + ", ".join(settable))
            if int(substeps) != substeps or substeps < 1:
                raise ConfigurationError(name, f"substeps={substeps!r}", variable="substeps",
                                         expected="a positive integer")
        w0 = []
        for v in reals_in:
            try:
                w0.append(float(v.start) if v.start is not None else 0.0)
            except ValueError:
                w0.append(0.0)
        for var, val in self._starts:
            if var in reals_in:
                w0[reals_in.index(var)] = float(val)
        for k, val in (initial_inputs or {}).items():
            w0[self.input_index(k)] = float(val)
        self.w = w0
        self._y = [0.0] * len(self.outputs)
        # our kinematic triples (X, X_dot, X_ddot): Taylor extrapolation in Model Exchange
        idx = {n: i for i, n in enumerate(self.inputs)}
        self._triples = [(idx[n], idx[n + "_dot"], idx[n + "_ddot"]) for n in self.inputs
                         if n + "_dot" in idx and n + "_ddot" in idx]
        # the project's FMUs: ball position and plate half-sizes, to name a ball off the plate
        self._plate = [(o, f"plate.half_{o}") for o in ("u", "v")
                       if f"plate.half_{o}" in f.variables and o in self.outputs]
        self.messages = collections.deque(maxlen=50)
        self._fmu = None
        self._unzip = None
        self._started = False

    # --- the FMU's log -----------------------------------------------------------------
    def _on_log(self, status: int, category, message) -> None:
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        cat = category.decode("utf-8", "replace") if isinstance(category, bytes) else category
        self.messages.append(text)
        # discards and errors reach the user in the error the component raises
        level = (logging.DEBUG, logging.WARNING, logging.INFO, logging.INFO,
                 logging.INFO)[min(max(int(status), 0), 4)]
        log.log(level, "%s [%s]: %s", self.name, cat, text)

    def _last_message(self) -> str:
        return self.messages[-1] if self.messages else "(the FMU logged no message)"

    # --- set-up ------------------------------------------------------------------------
    def setup(self, h: float) -> None:
        import fmpy
        from fmpy.fmi1 import FMICallException
        self.h = h
        f = self.file
        self._unzip = fmpy.extract(f.path)
        ident = f.model_identifier(self.kind)
        try:
            self._instantiate(ident)
            self._initialise(h)
        except FMICallException as exc:
            self._cleanup()
            raise ConfigurationError(self.name, f"{f.path}: {exc.function} failed during "
                                     f"set-up: {self._last_message()}",
                                     variable=exc.function, expected="an FMU that initialises "
                                     "with these settings") from None
        except Exception as exc:
            self._cleanup()
            if isinstance(exc, CosimError):
                raise
            raise ConfigurationError(self.name, f"{f.path}: cannot load the FMU: {exc}",
                                     variable="binaries/" + f.platform,
                                     expected="a binary that loads on this machine") from None
        self._started = True

    def _instantiate(self, ident: str) -> None:
        from fmpy import fmi2, fmi3
        f, md = self.file, self.file.md
        kw = dict(guid=md.guid, unzipDirectory=self._unzip, modelIdentifier=ident,
                  instanceName=self.name)
        if f.fmi3:
            cls = fmi3.FMU3Slave if self.kind == _CS else fmi3.FMU3Model
            self._fmu = fmu = cls(**kw)

            def log3(env, status, category, message):
                self._on_log(status, category, message)
            fmu.instantiate(logMessage=log3)
        else:
            from fmpy import calloc, free
            cls = fmi2.FMU2Slave if self.kind == _CS else fmi2.FMU2Model
            self._fmu = fmu = cls(**kw)
            cb = fmi2.fmi2CallbackFunctions()
            cb.logger = _fmi2_logger()
            cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(calloc)
            cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(free)
            self._env = _register_log_target(self)
            cb.componentEnvironment = self._env
            try:
                from fmpy.logging import addLoggerProxy
                addLoggerProxy(byref(cb))   # formats the FMU's printf-style messages
            except Exception:  # pragma: no cover - the proxy is part of fmpy's wheels
                pass
            self._callbacks = cb
            fmu.instantiate(callbacks=cb)

    def _set_typed(self, var, value) -> None:
        fmu, vr = self._fmu, [var.valueReference]
        t = var.type
        if t in _REAL:
            (fmu.setFloat64 if self.file.fmi3 else fmu.setReal)(vr, [float(value)])
        elif t == "Float32":
            fmu.setFloat32(vr, [float(value)])
        elif t == "Boolean":
            fmu.setBoolean(vr, [bool(value)])
        elif t == "String":
            fmu.setString(vr, [str(value)])
        elif self.file.fmi3:
            getattr(fmu, "set" + (t if t != "Enumeration" else "Int64"))(vr, [int(value)])
        else:
            fmu.setInteger(vr, [int(value)])

    def _initialise(self, h: float) -> None:
        from fmpy import fmi2, fmi3
        f, fmu = self.file, self._fmu
        if not f.fmi3:
            fmu.setupExperiment(startTime=0.0)
        for var, val in self._starts:
            self._set_typed(var, val)
        if self.substeps is not None:
            self._set_typed(f.variables["rk4.h_max"], h / int(self.substeps))
        n_in, n_out = len(self._in_vr), len(self._out_vr)
        if f.fmi3:
            fmu.enterInitializationMode(startTime=0.0)
            vt, rt = fmi3.fmi3ValueReference, fmi3.fmi3Float64
            self._set_real, self._get_real = fmu.fmi3SetFloat64, fmu.fmi3GetFloat64
        else:
            fmu.enterInitializationMode()
            vt, rt = fmi2.fmi2ValueReference, fmi2.fmi2Real
            self._set_real, self._get_real = fmu.fmi2SetReal, fmu.fmi2GetReal
        # buffers made once: one set call for all inputs, one get call for all outputs
        self._vr_in = (vt * n_in)(*self._in_vr)
        self._buf_in = (rt * n_in)(*self.w)
        self._vr_out = (vt * n_out)(*self._out_vr)
        self._buf_out = (rt * n_out)()
        self._n_in, self._n_out = n_in, n_out
        self._push_inputs()
        fmu.exitInitializationMode()
        if self.kind == _ME:
            self._me_start()
        else:
            self._cs_start()
        self._pull_outputs()

    def _push_inputs(self) -> None:
        if self.file.fmi3:
            self._set_real(self._fmu.component, self._vr_in, self._n_in, self._buf_in,
                           self._n_in)
        else:
            self._set_real(self._fmu.component, self._vr_in, self._n_in, self._buf_in)

    def _pull_outputs(self) -> None:
        if self.file.fmi3:
            self._get_real(self._fmu.component, self._vr_out, self._n_out, self._buf_out,
                           self._n_out)
        else:
            self._get_real(self._fmu.component, self._vr_out, self._n_out, self._buf_out)
        self._y = self._buf_out[:]

    # --- the step protocol -------------------------------------------------------------
    def set_inputs(self, values) -> None:
        self._buf_in[:] = values
        if self.kind == _CS:
            self._push_inputs()
        else:
            self.w = list(values)

    def get_outputs(self):
        return self._y

    def _cs_start(self) -> None:
        from fmpy import fmi3
        fmu = self._fmu
        if self.file.fmi3:
            self._flags = [fmi3.fmi3Boolean() for _ in range(3)]
            self._t_last = fmi3.fmi3Float64()
            self._step_args = tuple(byref(b) for b in self._flags) + (byref(self._t_last),)
            self._do_step_c = fmu.fmi3DoStep
            self._no_set_prior = fmi3.fmi3Boolean(True)
        else:
            self._do_step_c = fmu.fmi2DoStep

    def do_step(self, tick: int, n: int) -> None:
        if self.kind == _ME:
            return self._me_step(tick, n)
        from fmpy.fmi1 import FMICallException
        h = self.h
        comp = self._fmu.component
        try:
            if self.file.fmi3:
                self._do_step_c(comp, tick * h, n * h, self._no_set_prior, *self._step_args)
                if self._flags[1].value:  # terminateSimulation
                    self._ended((tick + n) * h)
            else:
                self._do_step_c(comp, tick * h, n * h, 1)
        except FMICallException as exc:
            self._step_failed(exc, tick, n)
        self._pull_outputs()

    def _step_failed(self, exc, tick, n):
        from fmpy import fmi2
        t_end = (tick + n) * self.h
        if not self.file.fmi3 and exc.status == fmi2.fmi2Discard:
            try:
                ended = self._fmu.getBooleanStatus(fmi2.fmi2Terminated)
            except Exception:
                ended = False
            if ended:
                self._ended(t_end)
        raise SimulationError(self.name, f"{exc.function} failed ({self.file.path}): "
                              f"{self._last_message()}", time=tick * self.h,
                              expected="a successful step") from None

    def _ended(self, t: float):
        """The FMU asked to end the simulation at t: name the ball off the plate if so."""
        try:
            self._pull_outputs()
        except Exception:
            pass
        for o, half_name in self._plate:
            val = self._y[self.outputs.index(o)]
            half = self._read_real(half_name)
            if not abs(val) < half * (1.0 - 1e-9):  # a located crossing sits on the edge
                raise BallOffPlate(self.name, f"ball left the plate at {o}={val:.4f} m "
                                   f"(FMU: {self._last_message()})", variable=o, time=t,
                                   expected=f"|{o}| <= {half:g} m")
        raise SimulationError(self.name, f"the FMU ended the simulation: {self._last_message()}",
                              time=t)

    def _read_real(self, name: str) -> float:
        vr = [self.file.variables[name].valueReference]
        fmu = self._fmu
        return (fmu.getFloat64(vr) if self.file.fmi3 else fmu.getReal(vr))[0]

    # --- Model Exchange ----------------------------------------------------------------
    def _me_start(self) -> None:
        import numpy as np
        fmu, f = self._fmu, self.file
        self._event_iteration(0.0, initial=True)
        fmu.enterContinuousTimeMode()
        if f.fmi3:
            self._nx = fmu.getNumberOfContinuousStates()
            self._nz = fmu.getNumberOfEventIndicators()
            self._get_dx = fmu.getContinuousStateDerivatives
        else:
            self._nx = f.md.numberOfContinuousStates
            self._nz = f.md.numberOfEventIndicators
            self._get_dx = fmu.getDerivatives
        nx, nz = self._nx, self._nz
        self._xb = (c_double * max(nx, 1))()
        self._dxb = (c_double * max(nx, 1))()
        self._zb = (c_double * max(nz, 1))()
        self._xv = np.ctypeslib.as_array(self._xb)[:nx]
        self._dxv = np.ctypeslib.as_array(self._dxb)[:nx]
        self._zv = np.ctypeslib.as_array(self._zb)[:nz]
        fmu.getContinuousStates(self._xb, nx)
        self._x = self._xv.copy()
        self._z = self._indicators() if nz else None
        self._h_try = None
        self._t_event = self._next_event  # from the event iteration
        self._needs_completed = True
        if not f.fmi3 and f.md.modelExchange is not None:
            self._needs_completed = not getattr(f.md.modelExchange,
                                                "completedIntegratorStepNotNeeded", False)
        elif f.fmi3:
            self._needs_completed = bool(getattr(f.md.modelExchange,
                                                 "needsCompletedIntegratorStep", True))

    def _event_iteration(self, t: float, initial: bool = False) -> None:
        fmu, f = self._fmu, self.file
        self._next_event = None
        while True:
            if f.fmi3:
                (need, terminate, _, changed, defined, t_next) = fmu.updateDiscreteStates()
            else:
                (need, terminate, _, changed, defined, t_next) = fmu.newDiscreteStates()
            if terminate:
                if initial:
                    raise ConfigurationError(self.name, f"{f.path}: the FMU ended the "
                                             f"simulation at initialisation: "
                                             f"{self._last_message()}", variable="initial",
                                             expected="a state the FMU accepts")
                self._ended(t)
            if defined:
                self._next_event = t_next
            if not need:
                return

    def _inputs_at(self, tau: float) -> None:
        """Put the inputs tau s after the step's start into the input buffer."""
        w = self.w
        buf = self._buf_in
        buf[:] = w
        if tau != 0.0:
            for i, j, k in self._triples:
                a, ad, add = w[i], w[j], w[k]
                buf[i] = a + ad * tau + 0.5 * add * tau * tau
                buf[j] = ad + add * tau

    def _load(self, t: float, x, t0: float) -> None:
        fmu = self._fmu
        fmu.setTime(t)
        self._inputs_at(t - t0)
        self._push_inputs()
        self._xv[:] = x
        fmu.setContinuousStates(self._xb, self._nx)

    def _rhs(self, t, x, t0):
        self._load(t, x, t0)
        self._get_dx(self._dxb, self._nx)
        return self._dxv.copy()

    def _indicators(self):
        self._fmu.getEventIndicators(self._zb, self._nz)
        return self._zv.copy()

    def _me_step(self, tick: int, n: int) -> None:
        import numpy as np
        from scipy.integrate import DOP853
        from scipy.optimize import brentq
        t0, t1 = tick * self.h, (tick + n) * self.h
        x, t = self._x, t0
        fmu = self._fmu
        if self._nx == 0 and self._nz == 0 and self._t_event is None:
            t = t1  # nothing to integrate: outputs are functions of time and inputs
        while t < t1:
            t_stop = t1
            if self._t_event is not None and t < self._t_event < t1:
                t_stop = self._t_event
            solver = DOP853(lambda tt, xx: self._rhs(tt, xx, t0), t, x, t_stop,
                            rtol=self.rtol, atol=self.atol,
                            first_step=min(self._h_try or (t_stop - t), t_stop - t))
            event_at = None
            while solver.status == "running":
                t_prev = solver.t
                msg = solver.step()
                if solver.status == "failed":
                    raise SimulationError(self.name, f"integration failed: {msg}",
                                          time=solver.t, expected="a successful step")
                self._h_try = getattr(solver, "h_abs", None) or self._h_try
                if self._nz:
                    self._load(solver.t, solver.y, t0)
                    z = self._indicators()
                    crossed = np.flatnonzero(np.sign(z) != np.sign(self._z))
                    if crossed.size:
                        dense = solver.dense_output()

                        def zi(tt, i):
                            self._load(tt, dense(tt), t0)
                            return self._indicators()[i] - 0.0
                        roots = []
                        for i in crossed:
                            try:
                                roots.append(brentq(zi, t_prev, solver.t, args=(int(i),),
                                                    xtol=1e-12, rtol=1e-14))
                            except ValueError:
                                roots.append(solver.t)
                        event_at = min(roots)
                        x = dense(event_at)
                        t = event_at
                        break
                    self._z = z
                if self._needs_completed:
                    self._load(solver.t, solver.y, t0)
                    enter, terminate = fmu.completedIntegratorStep()
                    if terminate:
                        self._ended(solver.t)
                    if enter:
                        event_at = solver.t
                        x, t = solver.y.copy(), solver.t
                        break
            else:
                x, t = solver.y.copy(), solver.t
            if event_at is not None or (self._t_event is not None and t == self._t_event):
                self._load(t, x, t0)
                fmu.enterEventMode()
                self._event_iteration(t)
                fmu.enterContinuousTimeMode()
                fmu.getContinuousStates(self._xb, self._nx)
                x = self._xv.copy()
                self._t_event = self._next_event
                if self._nz:
                    self._load(t, x, t0)
                    self._z = self._indicators()
                continue
        self._x = np.asarray(x, dtype=float)
        self._load(t1, self._x, t0)
        if self._nz:
            self._z = self._indicators()
        self._pull_outputs()

    # --- the end -----------------------------------------------------------------------
    def terminate(self) -> None:
        fmu = self._fmu
        try:
            if fmu is not None and self._started:
                try:
                    fmu.terminate()
                except Exception:
                    pass
        finally:
            self._cleanup()

    def _cleanup(self) -> None:
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            try:
                fmu.freeInstance()
            except Exception:
                pass
        _LOG_TARGETS.pop(getattr(self, "_env", None), None)
        if self._unzip is not None:
            shutil.rmtree(self._unzip, ignore_errors=True)
            self._unzip = None
        self._started = False


# --- the plants of the registry ---------------------------------------------------------

#: plant name -> (FMU model, start values it implies)
BUILT = {"reduced": ("reduced", {}), "linear": ("linear", {"r_term": "true"}),
         "linear-di": ("linear", {"r_term": "false"}), "ker": ("ker", {})}
#: prefix -> (FMI version, kind)
PREFIXES = {"fmu": ("2.0", _CS), "fmu3": ("3.0", _CS), "fmu-me": ("2.0", _ME),
            "fmu3-me": ("3.0", _ME)}
MAP_PREFIX = "map:"


def split_settings(settings: dict) -> tuple[dict, dict]:
    """``--set`` settings -> (start values, ``map:ours`` -> theirs mapping)."""
    starts, mapping = {}, {}
    for k, v in settings.items():
        if k.startswith(MAP_PREFIX):
            mapping[k[len(MAP_PREFIX):]] = v
        else:
            starts[k] = v
    return starts, mapping


def is_fmu_plant(plant: str) -> bool:
    prefix, sep, rest = plant.partition(":")
    return plant.endswith(".fmu") or (bool(sep) and prefix in PREFIXES)


def make_fmu_plant(plant: str, settings: dict | None = None, name: str = "plant",
                   initial_inputs: dict | None = None) -> FMUComponent:
    """Build the FMU plant ``plant`` (see the module doc) with ``--set`` style settings."""
    starts, mapping = split_settings(dict(settings or {}))
    prefix, sep, rest = plant.partition(":")
    version, kind = PREFIXES.get(prefix, (None, None)) if sep else (None, None)
    target = rest if sep and prefix in PREFIXES else plant
    substeps = starts.pop("substeps", None)
    if substeps is not None:
        try:
            substeps = int(substeps)
        except ValueError:
            raise ConfigurationError(name, f"substeps={substeps!r}", variable="substeps",
                                     expected="a positive integer") from None
    if target.endswith(".fmu"):
        path = Path(target)
        if version is not None:
            f = FMUFile(path, name)
            if f.version[0] != version[0]:
                raise ConfigurationError(name, f"{path} is an FMI {f.version} FMU, "
                                         f"'{prefix}:' names FMI {version}", variable="plant",
                                         expected="fmu:/fmu-me: for FMI 2.0, fmu3:/fmu3-me: "
                                         "for FMI 3.0, or the bare path")
        return FMUComponent(path, name=name, kind=kind, mapping=mapping, start_values=starts,
                            initial_inputs=initial_inputs, substeps=substeps)
    if target not in BUILT:
        raise ConfigurationError(name, f"unknown FMU plant '{plant}'", variable="plant",
                                 expected="one of: " + ", ".join(
                                     f"{p}:{m}" for p in PREFIXES for m in BUILT)
                                 + ", or path/to/file.fmu")
    from cosim.fmi.build import build
    model, implied = BUILT[target]
    built = build(model, version)
    starts = {**implied, **starts}
    return FMUComponent(built.path, name=name, kind=kind, mapping=mapping, start_values=starts,
                        initial_inputs=initial_inputs, substeps=substeps)


def fmu_factory(plant: str):
    """A registry factory for ``plant`` (the signature of cosim.plants' factories)."""
    def factory(settings: dict, name: str = "plant", initial_inputs=None):
        return make_fmu_plant(plant, settings, name, initial_inputs)
    return factory


def parse_maps(pairs: list[str] | None) -> dict[str, str]:
    """``["alpha=phi", ...]`` (``--map OURS=THEIRS``) -> settings ``{"map:alpha": "phi"}``."""
    out = {}
    for p in pairs or []:
        ours, sep, theirs = p.partition("=")
        ours, theirs = ours.strip(), theirs.strip()
        if not sep or not ours or not theirs or "=" in theirs:
            raise ConfigurationError("plant", f"--map {p!r}", variable=p,
                                     expected="one OURS=THEIRS per --map flag")
        if MAP_PREFIX + ours in out:
            raise ConfigurationError("plant", f"--map {p!r}: '{ours}' is mapped twice",
                                     variable=ours, expected="one --map per signal")
        out[MAP_PREFIX + ours] = theirs
    return out
