"""How an FMU's variables become a component's ports and settings.

Ports are the FMU's inputs and outputs of type Real, Integer or Boolean (FMI 3.0: Float64,
Float32, Int8..Int64, UInt8..UInt64, Boolean; enumerations as integers). They appear at
the component as floats: an integer input takes the nearest integer, a Boolean input is
true where the value is not zero, and Boolean outputs read 0.0 or 1.0. A port is named by
its variable unless ``mapping`` (``{ours: theirs}``) gives it our name.

Settings (``{variable: value}``) set parameters and start values of inputs before
initialisation; a value may be text (as read from a command line) and is parsed by the
variable's type.

Refused with a ConfigurationError naming the file and the variable: a mapping to a
variable that is not an input or output, a variable mapped twice, two variables under one
signal name, two inputs on one value reference (the FMU could not tell them apart;
aliased *outputs* are legal FMI and are read once), a setting for a variable that cannot
be set, and a value that is not of the variable's type.
"""

from __future__ import annotations

from cosim.core.errors import ConfigurationError
from cosim.core.settings import parse_bool

__all__ = ["Ports", "Element", "array_shape", "element_names", "parse_value",
           "resolve_settings", "feedthrough_outputs", "parse_maps",
           "split_settings", "MAP_PREFIX", "int_range", "check_integer"]

REAL_TYPES = ("Real", "Float64")
MAP_PREFIX = "map:"


class Element:
    """One element of an FMI 3.0 array variable as a port: the variable, seen through its
    flat (row-major) ``index`` among ``size`` values, named as SSP and Modelica name
    array elements (``y[2]``, ``A[1,2]``; 1-based)."""

    def __init__(self, var, index: int, size: int, name: str):
        self.var, self.index, self.size, self.name = var, index, size, name
        starts = str(var.start).split() if var.start is not None else []
        self.start = starts[index] if index < len(starts) else (
            starts[0] if len(starts) == 1 else None)

    def __getattr__(self, attr):
        return getattr(self.var, attr)


def array_shape(file, var, structural: dict | None = None) -> tuple[int, ...]:
    """The dimensions of ``var`` (empty for a scalar): fixed sizes, or the values of the
    structural parameters that size it (``structural``: name -> value given in the
    settings, else the parameter's start value)."""
    shape = []
    for d in getattr(var, "dimensions", None) or []:
        if d.start is not None:
            shape.append(int(d.start))
            continue
        sp = d.variable if getattr(d, "variable", None) is not None else next(
            v for v in file.md.modelVariables if v.valueReference == d.valueReference)
        value = (structural or {}).get(sp.name, sp.start)
        shape.append(int(float(value)))
    return tuple(shape)


def element_names(name: str, shape: tuple[int, ...]) -> list[str]:
    """``y[1]``, ``y[2]``, ... (row-major, 1-based) of an array of ``shape``."""
    import itertools
    return [f"{name}[{','.join(str(i + 1) for i in idx)}]"
            for idx in itertools.product(*(range(n) for n in shape))]


def _expand(file, var, structural):
    """The ports of ``var``: itself, or one :class:`Element` per value of an array."""
    shape = array_shape(file, var, structural) if file.standard.arrays() else ()
    if not shape:
        return [var]
    names = element_names(var.name, shape)
    return [Element(var, i, len(names), n) for i, n in enumerate(names)]


class Ports:
    """The inputs and outputs of an FMU under our names.

    Attributes
    ----------
    inputs, outputs : tuple of str
        Port names (ours where ``mapping`` renames, else the FMU's).
    in_vars, out_vars : list
        fmpy's variables behind them, in the same order.
    """

    def __init__(self, file, mapping: dict | None, component: str,
                 structural: dict | None = None):
        f, std = file, file.standard
        ports = [e for v in f.md.modelVariables if v.causality in ("input", "output")
                 and std.port_type(v) is not None for e in _expand(f, v, structural)]
        by_name = {p.name: p for p in ports}
        theirs_to_ours = {}
        for ours, theirs in (mapping or {}).items():
            var = by_name.get(theirs, f.variables.get(theirs))
            if var is None or var not in ports:
                what = (f"the FMU has no variable '{theirs}'" if var is None else
                        f"'{theirs}' is a {var.causality} {var.type}, not an input or output "
                        "of type Real, Integer or Boolean")
                raise ConfigurationError(component, f"{f.path}: mapping '{ours}' -> "
                                         f"'{theirs}': {what}", variable=theirs,
                                         expected="one of: " + ", ".join(v.name for v in ports))
            if theirs in theirs_to_ours:
                raise ConfigurationError(component, f"{f.path}: '{theirs}' is mapped twice "
                                         f"(to '{theirs_to_ours[theirs]}' and '{ours}')",
                                         variable=theirs, expected="one signal per variable")
            theirs_to_ours[theirs] = ours
        self.in_vars = [v for v in ports if v.causality == "input"]
        self.out_vars = [v for v in ports if v.causality == "output"]
        self.inputs = tuple(theirs_to_ours.get(v.name, v.name) for v in self.in_vars)
        self.outputs = tuple(theirs_to_ours.get(v.name, v.name) for v in self.out_vars)
        for names in (self.inputs, self.outputs):
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise ConfigurationError(component, f"{f.path}: two FMU variables map to "
                                         f"signal '{dup[0]}'", variable=dup[0],
                                         expected="distinct signal names")
        seen = {}
        for v in self.in_vars:
            key = (std.vr_space(v), v.valueReference, getattr(v, "index", 0))
            if key in seen:
                raise ConfigurationError(component, f"{f.path}: inputs '{seen[key].name}' and "
                                         f"'{v.name}' share value reference {v.valueReference}",
                                         variable=v.name,
                                         expected="one value reference per input")
            seen[key] = v
        self.variable = dict(zip(self.inputs + self.outputs, self.in_vars + self.out_vars))
        self.path = f.path

    def start_inputs(self, settings_values: dict, initial_inputs: dict | None,
                     component: str) -> list[float]:
        """Input values at t = 0: the FMU's start values, then settings, then
        ``initial_inputs`` (by our names)."""
        w = []
        for v in self.in_vars:
            try:
                w.append(float(v.start) if v.start is not None else 0.0)
            except ValueError:  # "true"/"false" of a Boolean
                w.append(1.0 if str(v.start).strip().lower() == "true" else 0.0)
        for var, val in settings_values:
            for i, v in enumerate(self.in_vars):
                if getattr(v, "var", v) is var:
                    x = val[v.index] if isinstance(val, list) else val
                    if isinstance(x, int) and not isinstance(x, bool):  # carried as a float
                        check_integer(component, self.path, var, x, port=True)
                    w[i] = float(x)
        for k, val in (initial_inputs or {}).items():
            if k not in self.inputs:
                raise ConfigurationError(component, "no such input", variable=k,
                                         expected="one of: " + ", ".join(self.inputs))
            w[self.inputs.index(k)] = float(val)
        return w


#: the range of each integer type (FMI 3.0 names; FMI 2.0 Integer is 32-bit)
INT_RANGE = {"Int8": (-2 ** 7, 2 ** 7 - 1), "UInt8": (0, 2 ** 8 - 1),
             "Int16": (-2 ** 15, 2 ** 15 - 1), "UInt16": (0, 2 ** 16 - 1),
             "Int32": (-2 ** 31, 2 ** 31 - 1), "UInt32": (0, 2 ** 32 - 1),
             "Int64": (-2 ** 63, 2 ** 63 - 1), "UInt64": (0, 2 ** 64 - 1),
             "Integer": (-2 ** 31, 2 ** 31 - 1), "Enumeration": (-2 ** 63, 2 ** 63 - 1)}
#: a port carries its value as a float: integers beyond this are not exact in it
EXACT_IN_FLOAT = 2 ** 53


def int_range(type_name: str, port: bool = False) -> tuple[int, int]:
    """The values an integer type holds; for a port, which carries them as floats, no
    more than +-2^53."""
    lo, hi = INT_RANGE.get(type_name, INT_RANGE["Int64"])
    if port:
        lo, hi = max(lo, -EXACT_IN_FLOAT), min(hi, EXACT_IN_FLOAT)
    return lo, hi


def check_integer(component: str, path: str, var, value: int, port: bool = False) -> int:
    """``value`` if it fits the integer type of ``var`` (:func:`int_range`), else a
    ConfigurationError naming the variable."""
    lo, hi = int_range(var.type, port)
    if not lo <= value <= hi:
        raise ConfigurationError(component, f"{path}: {var.name}={value} does not fit "
                                 f"{var.type}" + (" carried as a float" if port else ""),
                                 variable=var.name, expected=f"an integer in [{lo}, {hi}]")
    return value


def parse_value(component: str, path: str, var, text, file=None, structural=None):
    """A setting's value as the Python type of ``var`` (text accepted); for an array
    variable a list (or nested lists, row-major) of as many values as it has, flat."""
    shape = (array_shape(file, var, structural) if file is not None and file.standard.arrays()
             else ())
    if shape:
        import numpy as np
        values = np.asarray(text.split() if isinstance(text, str) else text,
                            dtype=object).reshape(-1)
        n = int(np.prod(shape))
        if len(values) != n:
            raise ConfigurationError(component, f"{path}: {var.name} takes {n} values "
                                     f"(dimensions {'x'.join(map(str, shape))}), got "
                                     f"{len(values)}", variable=var.name,
                                     expected=f"a list of {n} values, row-major")
        return [parse_value(component, path, var, v) for v in values]
    t = var.type
    try:
        if t in REAL_TYPES or t == "Float32":
            return float(text)
        if t == "Boolean":
            return parse_bool(var.name, float(text) if str(text).strip() in ("0.0", "1.0")
                              else text, component)
        if t in ("Integer", "Enumeration") or t.startswith(("Int", "UInt")):
            if isinstance(text, int) and not isinstance(text, bool):
                value = text
            elif isinstance(text, str) and text.strip().lstrip("+-").isdigit():
                value = int(text)  # exact, even beyond 2^53
            else:
                f = float(text)
                if f != int(f):
                    raise ValueError(text)
                value = int(f)
            return check_integer(component, path, var, value)
        if t == "Binary":  # bytes, or their hex text (as the model description writes it)
            return bytes(text) if isinstance(text, (bytes, bytearray)) else \
                bytes.fromhex(str(text))
        return str(text)
    except ConfigurationError:  # it parsed, but does not fit its type
        raise
    except (TypeError, ValueError, OverflowError):
        raise ConfigurationError(component, f"{path}: {var.name}={text!r} is not a {t}",
                                 variable=var.name, expected=f"a {t} value") from None


def resolve_settings(file, settings: dict | None, component: str) -> list[tuple]:
    """``{variable: value}`` -> ``[(fmpy variable, parsed value)]``, refusing what cannot
    be set before initialisation."""
    # parameters and inputs, and the start values of states and outputs the FMU takes
    # as given (initial="exact", a height of the Reference-FMUs' bouncing example)
    settable = [v.name for v in file.md.modelVariables if v.variability != "constant" and (
        v.causality in ("parameter", "input", "structuralParameter")
        or (v.causality in ("output", "local") and v.initial == "exact"))]
    out = []
    for key, text in (settings or {}).items():
        var = file.variables.get(key)
        if var is None or var.name not in settable:
            raise ConfigurationError(component, f"{file.path}: no parameter or input '{key}'",
                                     variable=key, expected="one of: " + ", ".join(settable))
        out.append((var, text))
    # the structural parameters first: they size the arrays set after them
    structural = {var.name: parse_value(component, file.path, var, text)
                  for var, text in out if var.causality == "structuralParameter"}
    out.sort(key=lambda vt: vt[0].causality != "structuralParameter")
    return [(var, structural[var.name] if var.name in structural else
             parse_value(component, file.path, var, text, file, structural))
            for var, text in out]


def structural_values(settings: list) -> dict:
    """name -> value of the structural parameters among resolved ``settings``."""
    return {var.name: val for var, val in settings if var.causality == "structuralParameter"}


def feedthrough_outputs(file, kind: str, in_vars, out_vars) -> list[bool]:
    """For each of ``out_vars``, whether it depends on an input of the same instant, by
    the FMU's ModelStructure.

    An output that lists its dependencies depends on the inputs it lists. One that lists
    none depends, by the standard's default, on all inputs; we take that default for
    Model Exchange, but for Co-Simulation only an explicit dependency counts, so that an
    ordinary plant FMU that leaves the list out does not close an algebraic loop.
    """
    if not in_vars:
        return [False] * len(out_vars)
    inputs = {id(getattr(v, "var", v)) for v in in_vars}
    declared = {id(u.variable): u.dependencies for u in file.md.outputs}
    out = []
    for v in out_vars:
        deps = declared.get(id(getattr(v, "var", v)), [])
        if deps is None:
            out.append(kind == "ModelExchange")
        else:
            out.append(any(id(d) in inputs for d in deps))
    return out


def split_settings(settings: dict) -> tuple[dict, dict]:
    """Settings with ``map:OURS`` entries -> (settings, ``{ours: theirs}`` mapping)."""
    starts, mapping = {}, {}
    for k, v in settings.items():
        if k.startswith(MAP_PREFIX):
            mapping[k[len(MAP_PREFIX):]] = v
        else:
            starts[k] = v
    return starts, mapping


def parse_maps(pairs: list[str] | None) -> dict[str, str]:
    """``["alpha=phi", ...]`` -> settings ``{"map:alpha": "phi"}`` (one pair per entry)."""
    out = {}
    for p in pairs or []:
        ours, sep, theirs = p.partition("=")
        ours, theirs = ours.strip(), theirs.strip()
        if not sep or not ours or not theirs or "=" in theirs:
            raise ConfigurationError("plant", f"mapping {p!r}", variable=p,
                                     expected="one OURS=THEIRS pair per mapping entry")
        if MAP_PREFIX + ours in out:
            raise ConfigurationError("plant", f"mapping {p!r}: '{ours}' is mapped twice",
                                     variable=ours, expected="one mapping per signal")
        out[MAP_PREFIX + ours] = theirs
    return out
