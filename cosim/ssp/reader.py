"""Reading an SSP (System Structure and Parameterization 1.0) into a flat system.

An SSP is a zip holding ``SystemStructure.ssd`` (the system: components, connectors,
connections, units, the default experiment), the FMUs and ``.ssv``/``.ssm`` parameter
files; a bare ``.ssd`` file names its FMUs relative to itself. :func:`read_ssp` parses it
with lxml into a :class:`System`: every component of every nested system, named by its
path (``sub/comp``), every input fed by one :class:`Link` from a component's output or
from a top-level connector, the transformations and unit conversions along the way
folded into one modifier chain, and every parameter value resolved by the precedence of
SSP (outer bindings over inner ones). A value bound to a system's own connector (input
or parameter, at any level) is passed on to every component connector it feeds; every
system's connectors are named by :func:`spelled` (``root.u``, ``sub.in``).

Every file is validated against the SSP 1.0 schemas first (:mod:`cosim.ssp.schema`).
The SSP 2.0 namespaces are read where they differ (``.../SSP2/...``), and its typed
connectors (Float64, Int32, ...) as their SSP 1.0 kinds. Signal tables (``text/csv``)
are read by :mod:`cosim.ssp.table`. What this reader does not support (signal
dictionaries, enumeration mappings, components that are neither FMUs nor tables) is
refused by name; every refusal is one :class:`SSPError` that names the file, the element
and what was expected.
"""

from __future__ import annotations

import os
import zipfile

from cosim.core.connection import Mapping, apply_chain
from cosim.ssp.elements import (check_root, connectors, experiment, kid, kids, local, needed,
                                step_hint, transformation, unit_conversion, where)
from cosim.ssp.elements import units as read_units
from cosim.ssp.parameters import bindings
from cosim.ssp.schema import validate
from cosim.ssp.table import TABLE_TYPES
from cosim.ssp.structure import (OSP_NS, OSP_TYPE, OUR_NS, OUR_TYPE, SSD_NAME, ComponentDef,
                                 Connector, Link, SSPError, System, ssp_kind)

__all__ = ["SSPError", "System", "ComponentDef", "Link", "read_ssp", "spelled",
           "ssp_kind", "OSP_TYPE",
           "OUR_TYPE", "OUR_NS", "OSP_NS", "SSD_NAME"]

_FMU_TYPES = ("application/x-fmu-sharedlibrary", None)
#: connector types a connection may join (SSP 1.0 §5.3.2: an Enumeration is an Integer)
_INTEGERS = {"Integer", "Enumeration"}


class Source:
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
        """The root of the XML file ``path``, validated against its SSP schema."""
        from lxml import etree
        try:
            root = etree.parse(path).getroot()
            validate(root, self.file, os.path.basename(path))
            return root
        except OSError:
            raise SSPError(self.file, element, f"{os.path.relpath(path, self.root)}: no such "
                           "file", expected="a file inside the archive or beside the SSD")
        except etree.XMLSyntaxError as exc:
            raise SSPError(self.file, element, f"malformed XML in "
                           f"{os.path.basename(path)}: {exc}", expected="well-formed XML")


# --- the system ----------------------------------------------------------------------------
class _Reader:
    def __init__(self, src: Source, units: dict):
        self.src, self.file, self.units = src, src.file, units
        self.components: dict[str, ComponentDef] = {}
        self.nodes: dict[tuple, Connector] = {}   # (scope, connector) -> Connector
        self.edges: dict[tuple, tuple] = {}       # end node -> (start node, mods, element)
        self.values: list = []                    # (node, value, unit, mods, depth)

    def system(self, el, path: str, depth: int) -> None:
        file = self.file
        name = el.get("name") or "system"
        scope = ("sys", path)
        for c in connectors(el, file, path or name).values():
            self.nodes[scope, c.name] = c
        self._bound(el, path, scope, depth)
        elements = kid(el, "Elements")
        for child in kids(elements) if elements is not None else ():
            tag, cname = local(child), child.get("name")
            cpath = f"{path}/{cname}" if path else cname
            if not cname:
                raise SSPError(file, tag, f"an element without a name{where(child)}",
                               expected="a name")
            if tag == "Component":
                self.component(child, cpath, depth + 1)
            elif tag == "System":
                self.system(child, cpath, depth + 1)
            else:
                raise SSPError(file, f"{tag} '{cname}'", "this element is not supported "
                               "by this reader", expected="Component or System elements")
        for tag in ("SignalDictionaries",):
            if kid(el, tag) is not None:
                raise SSPError(file, f"{tag} of '{name}'", "signal dictionaries are not "
                               "supported by this reader", expected="direct connections")
        conns = kid(el, "Connections")
        for c in kids(conns, "Connection") if conns is not None else ():
            self.connection(c, path)

    def _bound(self, el, path, scope, depth):
        """The element's bindings, each a value for one of its connectors or, at a system,
        for ``element.connector`` inside it."""
        for name, (value, unit, mods) in bindings(el, self.src, path or "system").items():
            self.values.append((scope, name, value, unit, mods, depth, path))

    def component(self, el, path: str, depth: int) -> None:
        file = self.file
        typ = el.get("type")
        table = typ in TABLE_TYPES
        if typ not in _FMU_TYPES and not table:
            raise SSPError(file, f"component '{path}'", f"type {typ!r} is not supported by "
                           "this reader", expected="an FMU (application/x-fmu-sharedlibrary) "
                           "or a signal table (text/csv)")
        source = el.get("source")
        if not source:
            raise SSPError(file, f"component '{path}'", "no source", expected="the FMU's "
                           "file name")
        fmu = self.src.resolve(source)
        if not os.path.isfile(fmu):
            what = "table" if table else "FMU"
            raise SSPError(file, f"component '{path}'", f"{what} {source} not found",
                           expected=f"a{'' if table else 'n'} {what} inside the archive, "
                           "beside the SSD, or at an absolute path")
        impl = el.get("implementation")
        kind = {"CoSimulation": "CoSimulation", "ModelExchange": "ModelExchange"}.get(impl)
        conns = connectors(el, file, path)
        if table:
            kind = "table"
            for c in conns.values():
                if c.kind != "output":
                    raise SSPError(file, f"connector '{path}.{c.name}'", f"a {c.kind} "
                                   "connector of a signal table", expected="output "
                                   "connectors only (a table is a source)")
        self.components[path] = ComponentDef(path, fmu, conns, kind,
                                             step_hint(el, file, path))
        for c in conns.values():
            self.nodes[("comp", path), c.name] = c
        self._bound(el, path, ("comp", path), depth)

    def _end(self, path, element, connector, c, side):
        if not element:  # absent or empty: a connector of the enclosing system itself
            return ("sys", path), connector
        full = f"{path}/{element}" if path else element
        if full in self.components:
            return ("comp", full), connector
        if full in self._systems():
            return ("sys", full), connector
        raise SSPError(self.file, f"connection {self._name(c)}", f"{side} element "
                       f"'{element}' is unknown{where(c)}", expected="a component or "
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
        start = self._end(path, c.get("startElement"),
                          needed(c, "startConnector", file, element), c, "start")
        end = self._end(path, c.get("endElement"), needed(c, "endConnector", file, element),
                        c, "end")
        for node, side in ((start, "start"), (end, "end")):
            if node not in self.nodes:
                who = node[0][1] or "the system"
                raise SSPError(file, element, f"{side} connector '{node[1]}' is not a "
                               f"connector of '{who}'{where(c)}", expected="a declared "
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
        mods = transformation(c, file, element)
        if not source_ok(start, a) or not sink_ok(end, b):
            # written end first (some tools write an output into the system's output
            # connector so): taken the other way round where that is a valid direction
            # and nothing along it depends on the direction
            if source_ok(end, b) and sink_ok(start, a) and not mods:
                start, end, a, b = end, start, b, a
            else:
                raise SSPError(file, element, f"connects {a.kind} '{a.name}' to {b.kind} "
                               f"'{b.name}'{where(c)}", expected="an output (or a system's "
                               "input) to an input or parameter, in either order where no "
                               "transformation says which")
        mapped = any(isinstance(m, Mapping) for m in mods)
        if a.type and b.type and a.type != b.type and not mapped and \
                {a.type, b.type} != _INTEGERS:
            raise SSPError(file, element, f"connects a {a.type} to a {b.type}{where(c)}",
                           expected="connectors of one type")
        if c.get("suppressUnitConversion") not in ("true", "1"):
            conv = unit_conversion(file, element, self.units, a.unit, b.unit)
            if conv is not None:
                mods.append(conv)
        if end in self.edges:
            raise SSPError(file, element, f"'{b.name}' is connected twice{where(c)}",
                           expected="one connection into each input")
        self.edges[end] = (start, mods, element)

    def feeds(self, node) -> list:
        """Every component connector ``node`` (a system's connector) feeds, through
        any nesting: ``[(component, connector, modifiers in order)]``."""
        out, todo, seen = [], [(node, [])], {node}
        while todo:
            at, mods = todo.pop()
            for end, (start, m, _) in self.edges.items():
                if start == at and end not in seen:
                    seen.add(end)
                    if end[0][0] == "comp":
                        out.append((end[0][1], end[1], mods + list(m)))
                    else:
                        todo.append((end, mods + list(m)))
        return sorted(out, key=lambda f: (f[0], f[1]))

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
    src = Source(str(path))
    file = src.file
    root = src.parse(src.ssd, SSD_NAME)
    check_root(root, file, "SystemStructureDescription")
    units = read_units(root, file)
    top = kid(root, "System")
    if top is None:
        raise SSPError(file, "System", "the SSD holds no system", expected="one ssd:System")
    r = _Reader(src, units)
    r.system(top, "", 0)
    start, stop, step, coupling, osp, loops = experiment(root, file)
    system = System(file, top.get("name") or "system", r.components, [],
                    {n: c for (scope, n), c in r.nodes.items() if scope == ("sys", "")},
                    start, stop, step, coupling, osp)
    system.loops = loops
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
        elif s_scope == ("sys", "") and conn.kind != "parameter":
            system.links.append(Link(dst, s_name, mods, True, element))
        # a system connector fed by nothing: its value (a binding, a setting) or the
        # input's start value; :func:`_system_connectors` gives what each feeds
    for name, c in system.connectors.items():
        if c.kind == "output" and (("sys", ""), name) in r.edges:
            (s_scope, s_name), mods = r.trace((("sys", ""), name), f"connector '{name}'")
            if s_scope[0] == "comp":
                system.outputs[name] = (f"{s_scope[1]}.{s_name}", mods)
    _system_connectors(system, r)
    # parameter values: inner bindings first, outer ones override them
    for scope, name, value, unit, mods, depth, path in sorted(r.values, key=lambda v: -v[5]):
        _assign(system, r, scope, name, value, unit, mods, path)
    return system


def _system_connectors(system: System, r: _Reader) -> None:
    """Every system's connectors by their spelled names (:func:`spelled`): what each
    input or parameter feeds, and the component output behind each output."""
    signals = {f"{c}.{n}" for c, d in system.components.items() for n in d.connectors}
    for node, conn in r.nodes.items():
        (kind, path), name = node
        if kind != "sys":
            continue
        key = spelled(system, path, name)
        if key in signals:
            raise SSPError(system.file, f"connector '{key}'", "a system connector named as "
                           "a component's connector", expected="a system named unlike its "
                           "elements")
        system.system_connectors[key] = conn
        if conn.kind in ("input", "parameter", "inout"):
            system.feeds[key] = r.feeds(node)
        if conn.kind in ("output", "inout") and node in r.edges:
            (s_scope, s_name), mods = r.trace(node, f"connector '{key}'")
            if s_scope[0] == "comp":
                system.system_outputs[key] = (f"{s_scope[1]}.{s_name}", mods)


def spelled(system: System, path: str, connector: str) -> str:
    """A system connector's name in records and settings: the system's path and the
    connector, the top-level system by its name (``sys.x``, ``sub.x``, ``sub/in.x``)."""
    return f"{path or system.name}.{connector}"


def _assign(system: System, r: _Reader, scope, name, value, unit, mods, path) -> None:
    """One bound value: onto a connector of its element (a system's connector passes
    it on to every component connector it feeds), or (at a system) onto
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
        conv = unit_conversion(file, f"parameter '{name}'", r.units, unit, conn.unit)
        mods = list(mods) + ([conv] if conv is not None else [])
    if isinstance(value, float):
        value = apply_chain(mods, value)
    if scope[0] == "comp":
        system.components[scope[1]].parameters[name] = value
    elif node in r.nodes:
        system.set_connector(spelled(system, scope[1], name), value)
    else:
        raise SSPError(file, f"parameter '{name}'", f"binds no connector of "
                       f"'{spelled(system, scope[1], name).rpartition('.')[0]}'",
                       expected="a connector of the system or ELEMENT.CONNECTOR")
