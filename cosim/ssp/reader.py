"""Reading an SSP (System Structure and Parameterization 1.0) into a flat system.

An SSP is a zip holding ``SystemStructure.ssd`` (the system: components, connectors,
connections, units, the default experiment), the FMUs and ``.ssv``/``.ssm`` parameter
files; a bare ``.ssd`` file names its FMUs relative to itself. :func:`read_ssp` parses it
with lxml into a :class:`System`: every component of every nested system, named by its
path (``sub/comp``), every input fed by one :class:`Link` from a component's output or
from a top-level connector, the transformations and unit conversions along the way
folded into one modifier chain, and every parameter value resolved by the precedence of
SSP (outer bindings over inner ones).

The SSP 2.0 namespaces are read where they differ (``.../SSP2/...``), and its typed
connectors (Float64, Int32, ...) as their SSP 1.0 kinds. What this reader does not
support (signal dictionaries, enumeration mappings, components that are not FMUs) is
refused by name; every refusal is one :class:`SSPError` that names the file, the element
and what was expected.
"""

from __future__ import annotations

import math
import os
import re
import zipfile

from cosim.core.connection import Linear, Mapping, apply_chain
from cosim.ssp.structure import (CONNECTOR_TYPES, OSP_NS, OSP_TYPE, OUR_NS, OUR_TYPE,
                                 SSD_NAME, ComponentDef, Connector, Link, SSPError, System,
                                 ssp_kind)

__all__ = ["SSPError", "System", "ComponentDef", "Link", "read_ssp", "ssp_kind", "OSP_TYPE",
           "OUR_TYPE", "OUR_NS", "OSP_NS", "SSD_NAME"]

_SSP_NS = re.compile(r"^http://ssp-standard\.org/SSP[12]/(SystemStructure\w+)$")
_FMU_TYPES = ("application/x-fmu-sharedlibrary", None)


# --- XML helpers ---------------------------------------------------------------------------
def _local(el) -> str:
    from lxml import etree
    return etree.QName(el).localname if isinstance(el.tag, str) else ""


def _kids(el, name: str | None = None):
    return [c for c in el if isinstance(c.tag, str) and (name is None or _local(c) == name)]


def _kid(el, name: str):
    found = _kids(el, name)
    return found[0] if found else None


def _where(el) -> str:
    line = getattr(el, "sourceline", None)
    return f" (line {line})" if line else ""


class _Source:
    """The SSD's folder or archive: where relative file names are looked up."""

    def __init__(self, path: str):
        self.file = path  # as the caller named it, in every message
        self.tmp = None
        if os.path.isdir(path):
            path = os.path.join(path, SSD_NAME)
        if not os.path.isfile(path):
            raise SSPError(path, "file", "no such file", expected="an .ssp archive or an "
                           ".ssd file")
        if zipfile.is_zipfile(path):
            with zipfile.ZipFile(path) as zf:
                if SSD_NAME not in zf.namelist():
                    raise SSPError(path, SSD_NAME, "the archive has no SystemStructure.ssd",
                                   expected="an SSP archive with SystemStructure.ssd at "
                                   "its root")
                import tempfile
                self.tmp = tempfile.TemporaryDirectory(prefix="cosim-ssp-")
                zf.extractall(self.tmp.name)
            self.root, self.ssd = self.tmp.name, os.path.join(self.tmp.name, SSD_NAME)
        elif path.endswith(".ssp"):
            raise SSPError(path, "file", "not a zip archive", expected="an .ssp archive "
                           "(a zip with SystemStructure.ssd)")
        else:
            self.root, self.ssd = os.path.dirname(os.path.abspath(path)), path

    def resolve(self, uri: str) -> str:
        """A file the SSD names: relative to the SSD (the archive's root), absolute, or a
        ``file:`` URI."""
        if uri.startswith("file:"):
            uri = uri[5:]
            while uri.startswith("//"):
                uri = uri[1:]
        if os.path.isabs(uri):
            return uri
        return os.path.normpath(os.path.join(self.root, uri))

    def parse(self, path: str, element: str):
        from lxml import etree
        try:
            return etree.parse(path).getroot()
        except OSError:
            raise SSPError(self.file, element, f"{os.path.relpath(path, self.root)}: no such "
                           "file", expected="a file inside the archive or beside the SSD")
        except etree.XMLSyntaxError as exc:
            raise SSPError(self.file, element, f"malformed XML in "
                           f"{os.path.basename(path)}: {exc}", expected="well-formed XML")


def _ssp_kind(el, file: str, want: str) -> None:
    """Refuse a root element that is not SSP's ``want`` (e.g. SystemStructureDescription)."""
    from lxml import etree
    ns = etree.QName(el).namespace or ""
    m = _SSP_NS.match(ns)
    if _local(el) != want or not m:
        raise SSPError(file, _local(el) or "root", f"root element {{{ns}}}{_local(el)}",
                       expected=f"an SSP {want} (namespace http://ssp-standard.org/SSP1/...)")


def _float(file, element: str, text, what: str) -> float:
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise SSPError(file, element, f"{what} {text!r} is not a number",
                       expected="a number") from None
    if not math.isfinite(v):
        raise SSPError(file, element, f"{what} {text!r}", expected="a finite number")
    return v


# --- units ---------------------------------------------------------------------------------
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _units(root, file) -> dict:
    out = {}
    units = _kid(root, "Units")
    for u in _kids(units, "Unit") if units is not None else ():
        b = _kid(u, "BaseUnit")
        name = u.get("name")
        attrs = b.attrib if b is not None else {}
        exps = tuple(int(attrs.get(k, 0)) for k in _BASE)
        out[name] = (exps, _float(file, f"unit '{name}'", attrs.get("factor", 1.0), "factor"),
                     _float(file, f"unit '{name}'", attrs.get("offset", 0.0), "offset"))
    return out


def _unit_conversion(file, element: str, units: dict, a: str | None, b: str | None):
    """The Linear modifier that converts a value in unit ``a`` to unit ``b`` (None if none
    is needed)."""
    if not a or not b or a == b:
        return None
    for u in (a, b):
        if u not in units:
            raise SSPError(file, element, f"unit '{u}' has no definition",
                           expected="a unit defined in the SSD's Units to convert "
                           f"'{a}' to '{b}'")
    (ea, fa, oa), (eb, fb, ob) = units[a], units[b]
    if ea != eb:
        raise SSPError(file, element, f"unit '{a}' cannot be converted to '{b}'",
                       expected="connected units of the same base units")
    # SI value = factor * value + offset, for both ends
    return Linear(fa / fb, (oa - ob) / fb)


# --- connectors, parameters ------------------------------------------------------------------
def _connectors(el, file, where: str) -> dict[str, Connector]:
    out = {}
    block = _kid(el, "Connectors")
    for c in _kids(block, "Connector") if block is not None else ():
        name, kind = c.get("name"), c.get("kind")
        element = f"connector '{where}.{name}'"
        if not name or kind not in ("input", "output", "parameter", "calculatedParameter",
                                    "inout"):
            raise SSPError(file, element, f"kind {kind!r}{_where(c)}", expected="input, "
                           "output, parameter or calculatedParameter")
        typ, unit = None, None
        for t in _kids(c):
            tag = _local(t)
            if tag in ("Annotations", "ConnectorGeometry", "Dimension"):
                continue
            if tag not in CONNECTOR_TYPES:
                raise SSPError(file, element, f"type element {tag} is not supported",
                               expected="Real, Integer, Boolean, String, Enumeration or "
                               "Binary")
            typ, unit = CONNECTOR_TYPES[tag], t.get("unit")
        if name in out:
            raise SSPError(file, element, "declared twice", expected="unique connector names")
        out[name] = Connector(name, kind, typ, unit)
    return out


def _value(p, file, element):
    for t in _kids(p):
        tag = _local(t)
        if tag not in CONNECTOR_TYPES:
            continue
        kind, text = CONNECTOR_TYPES[tag], t.get("value")
        if kind == "Real":
            if text in ("INF", "-INF"):  # xs:double's infinities (a limit left open)
                return float(text.lower()), t.get("unit")
            return _float(file, element, text, "value"), t.get("unit")
        if kind == "Integer":
            try:
                return int(text), None
            except (TypeError, ValueError):
                raise SSPError(file, element, f"value {text!r}", expected="an integer")
        if kind == "Boolean":
            if text not in ("true", "false", "1", "0"):
                raise SSPError(file, element, f"value {text!r}", expected="true or false")
            return text in ("true", "1"), None
        return text, None
    raise SSPError(file, element, "no value", expected="a Real, Integer, Boolean, String, "
                   "Enumeration or Binary value")


def _parameter_set(ps, file) -> dict:
    """``{name: (value, unit)}`` of one ssv:ParameterSet."""
    out = {}
    block = _kid(ps, "Parameters")
    for p in _kids(block, "Parameter") if block is not None else ():
        name = p.get("name")
        out[name] = _value(p, file, f"parameter '{name}'")
    return out


def _mapping(root, file) -> dict:
    """``{source name: (target name, modifiers)}`` of an ssm:ParameterMapping."""
    out = {}
    for m in _kids(root, "MappingEntry"):
        src, dst = m.get("source"), m.get("target")
        mods = []
        t = _kid(m, "LinearTransformation")
        if t is not None:
            mods.append(Linear(_float(file, f"mapping '{src}'", t.get("factor", 1), "factor"),
                               _float(file, f"mapping '{src}'", t.get("offset", 0), "offset")))
        elif len([k for k in _kids(m) if _local(k) != "Annotations"]):
            raise SSPError(file, f"mapping '{src}'", f"{_local(_kids(m)[0])} is not supported",
                           expected="a LinearTransformation or none")
        out[src] = (dst, mods)
    return out


def _bindings(el, src: _Source, where: str) -> dict:
    """Every value the element's ParameterBindings give: ``{name: (value, unit,
    modifiers)}`` by the name inside the element (prefix removed, mapping applied)."""
    file = src.file
    out = {}
    block = _kid(el, "ParameterBindings")
    for b in _kids(block, "ParameterBinding") if block is not None else ():
        element = f"parameter binding of '{where}'"
        sets = []
        if b.get("source"):
            ssv = src.resolve(b.get("source"))
            root = src.parse(ssv, element + f" ({b.get('source')})")
            _ssp_kind(root, file, "ParameterSet")
            sets.append(_parameter_set(root, file))
        values = _kid(b, "ParameterValues")
        for ps in _kids(values, "ParameterSet") if values is not None else ():
            sets.append(_parameter_set(ps, file))
        mapping = {}
        m = _kid(b, "ParameterMapping")
        if m is not None:
            if m.get("source"):
                root = src.parse(src.resolve(m.get("source")), element
                                 + f" ({m.get('source')})")
                _ssp_kind(root, file, "ParameterMapping")
            else:
                root = _kid(m, "ParameterMapping")
            mapping = _mapping(root, file) if root is not None else {}
        prefix = b.get("prefix") or ""
        for values in sets:
            for name, (value, unit) in values.items():
                if prefix:  # only the parameters under the prefix, named without it
                    if not name.startswith(prefix):
                        continue
                    name = name[len(prefix):]
                mods = []
                if name in mapping:
                    name, mods = mapping[name]
                out[name] = (value, unit, mods)
    return out


def _step_hint(el, file, where) -> float | None:
    block = _kid(el, "Annotations")
    for a in _kids(block, "Annotation") if block is not None else ():
        if a.get("type") == OSP_TYPE:
            hint = _kid(a, "StepSizeHint")
            if hint is not None:
                return _float(file, f"component '{where}'", hint.get("value"),
                              "osp:StepSizeHint")
    return None


def _transformation(c, file, element):
    mods = []
    for t in _kids(c):
        tag = _local(t)
        if tag in ("Annotations", "ConnectionGeometry"):
            continue
        if tag == "LinearTransformation":
            mods.append(Linear(_float(file, element, t.get("factor", 1.0), "factor"),
                               _float(file, element, t.get("offset", 0.0), "offset")))
        elif tag in ("BooleanMappingTransformation", "IntegerMappingTransformation"):
            table = {}
            for e in _kids(t, "MapEntry"):
                a, b = e.get("source"), e.get("target")
                if tag.startswith("Boolean"):
                    table[float(a in ("true", "1"))] = float(b in ("true", "1"))
                else:
                    try:
                        table[float(int(a))] = float(int(b))
                    except (TypeError, ValueError):
                        raise SSPError(file, element, f"MapEntry {a!r} -> {b!r}",
                                       expected="integers") from None
            mods.append(Mapping(table))
        else:
            raise SSPError(file, element, f"{tag} is not supported by this reader",
                           expected="LinearTransformation, BooleanMappingTransformation or "
                           "IntegerMappingTransformation")
    return mods


# --- the system ----------------------------------------------------------------------------
class _Reader:
    def __init__(self, src: _Source, units: dict):
        self.src, self.file, self.units = src, src.file, units
        self.components: dict[str, ComponentDef] = {}
        self.nodes: dict[tuple, Connector] = {}   # (scope, connector) -> Connector
        self.edges: dict[tuple, tuple] = {}       # end node -> (start node, mods, element)
        self.values: list = []                    # (node, value, unit, mods, depth)

    def system(self, el, path: str, depth: int) -> None:
        file = self.file
        name = el.get("name") or "system"
        scope = ("sys", path)
        for c in _connectors(el, file, path or name).values():
            self.nodes[scope, c.name] = c
        self._bound(el, path, scope, depth)
        elements = _kid(el, "Elements")
        for child in _kids(elements) if elements is not None else ():
            tag, cname = _local(child), child.get("name")
            cpath = f"{path}/{cname}" if path else cname
            if not cname:
                raise SSPError(file, tag, f"an element without a name{_where(child)}",
                               expected="a name")
            if tag == "Component":
                self.component(child, cpath, depth + 1)
            elif tag == "System":
                self.system(child, cpath, depth + 1)
            else:
                raise SSPError(file, f"{tag} '{cname}'", "this element is not supported "
                               "by this reader", expected="Component or System elements")
        for tag in ("SignalDictionaries",):
            if _kid(el, tag) is not None:
                raise SSPError(file, f"{tag} of '{name}'", "signal dictionaries are not "
                               "supported by this reader", expected="direct connections")
        conns = _kid(el, "Connections")
        for c in _kids(conns, "Connection") if conns is not None else ():
            self.connection(c, path)

    def _bound(self, el, path, scope, depth):
        """The element's bindings, each a value for one of its connectors or, at a system,
        for ``element.connector`` inside it."""
        for name, (value, unit, mods) in _bindings(el, self.src, path or "system").items():
            self.values.append((scope, name, value, unit, mods, depth, path))

    def component(self, el, path: str, depth: int) -> None:
        file = self.file
        typ = el.get("type")
        if typ not in _FMU_TYPES:
            raise SSPError(file, f"component '{path}'", f"type {typ!r} is not supported by "
                           "this reader", expected="an FMU (application/x-fmu-sharedlibrary)")
        source = el.get("source")
        if not source:
            raise SSPError(file, f"component '{path}'", "no source", expected="the FMU's "
                           "file name")
        fmu = self.src.resolve(source)
        if not os.path.isfile(fmu):
            raise SSPError(file, f"component '{path}'", f"FMU {source} not found",
                           expected="an FMU inside the archive, beside the SSD, or at an "
                           "absolute path")
        impl = el.get("implementation")
        kind = {"CoSimulation": "CoSimulation", "ModelExchange": "ModelExchange"}.get(impl)
        conns = _connectors(el, file, path)
        self.components[path] = ComponentDef(path, fmu, conns, kind,
                                             _step_hint(el, file, path))
        for c in conns.values():
            self.nodes[("comp", path), c.name] = c
        self._bound(el, path, ("comp", path), depth)

    def _end(self, path, element, connector, c, side):
        if element is None:
            return ("sys", path), connector
        full = f"{path}/{element}" if path else element
        if full in self.components:
            return ("comp", full), connector
        if full in self._systems():
            return ("sys", full), connector
        raise SSPError(self.file, f"connection {self._name(c)}", f"{side} element "
                       f"'{element}' is unknown{_where(c)}", expected="a component or "
                       "system of this system")

    def _systems(self):
        return {n[0][1] for n in self.nodes if n[0][0] == "sys"}

    @staticmethod
    def _name(c) -> str:
        a = ".".join(x for x in (c.get("startElement"), c.get("startConnector")) if x)
        b = ".".join(x for x in (c.get("endElement"), c.get("endConnector")) if x)
        return f"'{a} -> {b}'"

    def connection(self, c, path: str) -> None:
        file = self.file
        element = f"connection {self._name(c)}"
        start = self._end(path, c.get("startElement"), c.get("startConnector"), c, "start")
        end = self._end(path, c.get("endElement"), c.get("endConnector"), c, "end")
        for node, side in ((start, "start"), (end, "end")):
            if node not in self.nodes:
                who = node[0][1] or "the system"
                raise SSPError(file, element, f"{side} connector '{node[1]}' is not a "
                               f"connector of '{who}'{_where(c)}", expected="a declared "
                               "connector")
        a, b = self.nodes[start], self.nodes[end]
        # direction: into a component's input/parameter, out of its output; a system's own
        # connector the other way round from inside
        def source_ok(node, conn):
            inner = node[0][1] == path and node[0][0] == "sys"
            return conn.kind in (("input", "parameter", "inout") if inner else
                                 ("output", "calculatedParameter", "inout"))

        def sink_ok(node, conn):
            inner = node[0][1] == path and node[0][0] == "sys"
            return conn.kind in (("output", "inout") if inner else
                                 ("input", "parameter", "inout"))
        if not source_ok(start, a) or not sink_ok(end, b):
            raise SSPError(file, element, f"connects {a.kind} '{a.name}' to {b.kind} "
                           f"'{b.name}'{_where(c)}", expected="an output (or a system's "
                           "input) to an input or parameter")
        mods = _transformation(c, file, element)
        mapped = any(isinstance(m, Mapping) for m in mods)
        if a.type and b.type and a.type != b.type and not mapped:
            raise SSPError(file, element, f"connects a {a.type} to a {b.type}{_where(c)}",
                           expected="connectors of one type")
        if c.get("suppressUnitConversion") not in ("true", "1"):
            conv = _unit_conversion(file, element, self.units, a.unit, b.unit)
            if conv is not None:
                mods.append(conv)
        if end in self.edges:
            raise SSPError(file, element, f"'{b.name}' is connected twice{_where(c)}",
                           expected="one connection into each input")
        self.edges[end] = (start, mods, element)

    def trace(self, node, element):
        """Follow a connector back to a component's output or a top-level connector:
        (source node, modifiers in order of application)."""
        mods, seen = [], set()
        while node in self.edges:
            if node in seen:
                raise SSPError(self.file, element, "the connections form a loop through "
                               "system connectors", expected="a source for every input")
            seen.add(node)
            node, m, _ = self.edges[node]
            mods = list(m) + mods
        return node, mods


def _experiment(root, file):
    start, stop, step, coupling, osp = 0.0, None, None, None, False
    de = _kid(root, "DefaultExperiment")
    if de is not None:
        if de.get("startTime") is not None:
            start = _float(file, "DefaultExperiment", de.get("startTime"), "startTime")
        if de.get("stopTime") is not None:
            stop = _float(file, "DefaultExperiment", de.get("stopTime"), "stopTime")
        block = _kid(de, "Annotations")
        for a in _kids(block, "Annotation") if block is not None else ():
            if a.get("type") == OSP_TYPE:
                alg = _kid(a, "Algorithm")
                fixed = _kid(alg, "FixedStepAlgorithm") if alg is not None else None
                if fixed is not None:
                    osp = True
                    step = _float(file, "osp:FixedStepAlgorithm",
                                  fixed.get("baseStepSize"), "baseStepSize")
            elif a.get("type") == OUR_TYPE:
                cp = _kid(a, "Coupling")
                if cp is not None:
                    coupling = cp.get("name")
    return start, stop, step, coupling, osp


def read_ssp(path) -> System:
    """Parse an ``.ssp`` archive, an ``.ssd`` file or a folder holding one.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    System
        The flattened system; ``system.tmp`` keeps an archive's extracted files for as
        long as the system lives.

    Raises
    ------
    SSPError
        For anything refused (the module's docstring), before any FMU is loaded.
    """
    src = _Source(str(path))
    file = src.file
    root = src.parse(src.ssd, SSD_NAME)
    _ssp_kind(root, file, "SystemStructureDescription")
    units = _units(root, file)
    top = _kid(root, "System")
    if top is None:
        raise SSPError(file, "System", "the SSD holds no system", expected="one ssd:System")
    r = _Reader(src, units)
    r.system(top, "", 0)
    start, stop, step, coupling, osp = _experiment(root, file)
    system = System(file, top.get("name") or "system", r.components, [],
                    {n: c for (scope, n), c in r.nodes.items() if scope == ("sys", "")},
                    start, stop, step, coupling, osp)
    system.tmp = src.tmp
    # every component input: one source
    for (scope, cname), conn in r.nodes.items():
        if scope[0] != "comp" or conn.kind not in ("input", "inout", "parameter"):
            continue
        node = (scope, cname)
        if node not in r.edges:
            continue
        element = r.edges[node][2]
        (s_scope, s_name), mods = r.trace(node, element)
        dst = f"{scope[1]}.{cname}"
        if s_scope[0] == "comp":
            if conn.kind == "parameter":
                raise SSPError(file, element, "a parameter fed by a component's output",
                               expected="parameters fed by system parameters only")
            system.links.append(Link(dst, f"{s_scope[1]}.{s_name}", mods, False, element))
        elif s_scope == ("sys", ""):
            if conn.kind == "parameter":
                system.top_parameters.setdefault(s_name, []).append((scope[1], cname, mods))
            else:
                system.links.append(Link(dst, s_name, mods, True, element))
        # an inner system's connector fed by nothing: the input keeps its start value
    for name, c in system.connectors.items():
        if c.kind == "output" and (("sys", ""), name) in r.edges:
            (s_scope, s_name), mods = r.trace((("sys", ""), name), f"connector '{name}'")
            if s_scope[0] == "comp":
                system.outputs[name] = (f"{s_scope[1]}.{s_name}", mods)
    # parameter values: inner bindings first, outer ones override them
    for scope, name, value, unit, mods, depth, path in sorted(r.values, key=lambda v: -v[5]):
        _assign(system, r, scope, name, value, unit, mods, path)
    return system


def _assign(system: System, r: _Reader, scope, name, value, unit, mods, path) -> None:
    """One bound value: onto a connector of its element, or (at a system) onto
    ``element.connector`` inside it."""
    file = system.file
    node = (scope, name)
    if node not in r.nodes and scope[0] == "sys":
        element, dot, rest = name.partition(".")
        inner = f"{path}/{element}" if path else element
        if dot and inner in r.components:
            scope, name, node = ("comp", inner), rest, (("comp", inner), rest)
        elif dot and inner in r._systems():
            return _assign(system, r, ("sys", inner), rest, value, unit, mods, inner)
    if node in r.nodes:
        conn = r.nodes[node]
        if conn.kind not in ("parameter", "input", "inout", "calculatedParameter"):
            raise SSPError(file, f"parameter '{name}'", f"binds {conn.kind} '{conn.name}'",
                           expected="a parameter or input connector")
        conv = _unit_conversion(file, f"parameter '{name}'", r.units, unit, conn.unit)
        mods = list(mods) + ([conv] if conv is not None else [])
    if isinstance(value, float):
        value = apply_chain(mods, value)
    if scope[0] == "comp":
        system.components[scope[1]].parameters[name] = value
    elif scope == ("sys", ""):
        system.top_values[name] = value
    else:  # an inner system's parameter connector: onto what it feeds
        for (s, c), (start, _, _) in r.edges.items():
            if start == node and s[0] == "comp":
                system.components[s[1]].parameters[c] = value
