"""A master whose components are all FMUs, written as an SSP 1.0 archive.

:func:`to_ssp` writes ``SystemStructure.ssd`` (one Component per FMU with its ports as
connectors, one Connection per connection), the FMUs under ``resources/`` and each
component's settings as ``resources/<component>.ssv``, bound by ParameterBinding. The
base step becomes ``osp:FixedStepAlgorithm``, each period ``osp:StepSizeHint`` (what
libcosim reads), the coupling an annotation of ours (:data:`~cosim.ssp.reader.OUR_TYPE`),
gains and offsets (:class:`~cosim.core.connection.Linear`) a LinearTransformation and
tables (:class:`~cosim.core.connection.Mapping`) a Boolean or Integer mapping.

What an SSP cannot hold is refused, naming it: a component that is not an FMU, a
connection with a delay, a modifier other than those two (noise, quantisation,
saturation), an array port of an FMI 3.0 FMU.
"""

from __future__ import annotations

import math
import os
import zipfile

from cosim.core.connection import Linear, Mapping
from cosim.core.errors import ConfigurationError
from cosim.core.settings import parse_bool
from cosim.ssp.reader import OSP_NS, OSP_TYPE, OUR_NS, OUR_TYPE, SSD_NAME, ssp_kind

__all__ = ["to_ssp", "fmu_of", "SSD_NS", "SSC_NS", "SSV_NS"]

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


def _ssp_type(var) -> str:
    """The SSP 1.0 type of an FMU variable's connector and parameter value."""
    return ssp_kind(var.type)


def fmu_of(c):
    """The in-process FMU component behind ``c`` (an isolated one's local twin), or None."""
    local = getattr(c, "local", c)
    return local if hasattr(local, "file") and hasattr(local, "ports") else None


def _text(value, typ: str) -> str:
    if typ == "Boolean":
        return "true" if parse_bool("value", value) else "false"
    if typ == "Real":
        v = float(value)
        if v in (math.inf, -math.inf):  # xs:double spells them INF and -INF
            return "INF" if v > 0 else "-INF"
        return repr(v)
    if typ in ("Integer", "Enumeration"):
        return str(int(value))
    if typ == "Binary":
        return bytes(value).hex() if not isinstance(value, str) else value
    return str(value)


def _is_start(var, value) -> bool:
    """Whether ``value`` is the variable's own start value (a Real or Boolean scalar)."""
    start = getattr(var, "start", None)
    if start is None or isinstance(value, (list, tuple, bytes)):
        return False
    try:
        if _ssp_type(var) == "Boolean":
            return parse_bool(var.name, start) == parse_bool(var.name, value)
        if _ssp_type(var) == "Real":
            return float(start) == float(value)
    except (TypeError, ValueError):  # parse_bool's ConfigurationError is a ValueError
        return False
    return False


def _modifiers(conn, name: str):
    """The SSP transformation of a connection's modifiers (one element or None)."""
    factor, offset, table = 1.0, 0.0, None
    for m in conn.modifiers:
        if type(m) is Linear:
            factor, offset = m.factor * factor, m.factor * offset + m.offset
        elif type(m) is Mapping and table is None and factor == 1.0 and offset == 0.0:
            table = m.table
        else:
            raise ConfigurationError(conn.dst.name, f"the connection {name} has a "
                                     f"{type(m).__name__} modifier, which SSP cannot hold",
                                     variable=name, expected="connections with gains, "
                                     "offsets or value tables only")
    return factor, offset, table


def to_ssp(master, path, *, stop_time: float | None = None, start_time: float = 0.0,
           name: str = "system") -> str:
    """Write ``master`` as an SSP archive at ``path``; return the path.

    Parameters
    ----------
    master : Master
        Every component an FMU (:func:`cosim.fmi.fmu`, in-process or isolated).
    path : str or path-like
        The ``.ssp`` file to write.
    stop_time, start_time : float, optional
        The DefaultExperiment (stop omitted when None).
    name : str
        The system's name.

    Returns
    -------
    str
        ``path``; ``load_ssp(path)`` runs to the same bits as ``master``.

    Raises
    ------
    ConfigurationError
        Naming the component or connection SSP cannot hold (see the module's docstring).
    """
    w = _Writer(master, name)
    for cname, c in master.components.items():
        w.component(cname, c)
    w.connections()
    w.experiment(start_time, stop_time)
    return w.archive(path)


class _Writer:
    """The SSD of one master, element by element, and the archive's other files."""

    def __init__(self, master, name: str):
        from lxml import etree
        self.etree, self.master, self.h = etree, master, master.h
        self.ssd, self.ssc, self.ssv = (f"{{{SSD_NS}}}", f"{{{SSC_NS}}}", f"{{{SSV_NS}}}")
        nsmap = {"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS, "osp": OSP_NS, "bpc": OUR_NS}
        self.root = etree.Element(self.ssd + "SystemStructureDescription", nsmap=nsmap,
                                  name=name, version="1.0", generationTool="ballplate-cosim")
        self.system = etree.SubElement(self.root, self.ssd + "System", name=name)
        self.elements = etree.SubElement(self.system, self.ssd + "Elements")
        self.files: dict[str, bytes] = {}
        self.sources: dict[str, str] = {}   # FMU path -> its name in the archive
        self.var_of = {}                    # (component, port) -> FMU variable
        # an Enumeration connector only where it is connected: libcosim (0.0.6) fails
        # to load an SSD with one, so the unconnected stay out
        conns = master.connections
        self.connected = {(cn.src.name, cn.src.outputs[cn.src_port]) for cn in conns}
        self.connected |= {(cn.dst.name, cn.dst.inputs[cn.dst_port]) for cn in conns}

    def _source(self, f) -> str:
        """The FMU's name in the archive (each file once)."""
        src = os.path.abspath(f.path)
        if src not in self.sources:
            base, n = os.path.basename(src), 1
            while f"resources/{base}" in self.files:
                n += 1
                base = f"{n}_{os.path.basename(src)}"
            with open(src, "rb") as fh:
                self.files[f"resources/{base}"] = fh.read()
            self.sources[src] = f"resources/{base}"
        return self.sources[src]

    def component(self, cname: str, c) -> None:
        etree, ssd, ssc = self.etree, self.ssd, self.ssc
        f = fmu_of(c)
        if f is None:
            raise ConfigurationError(cname, f"is a {type(c).__name__}, not an FMU: an SSP "
                                     "holds FMUs only", variable="component",
                                     expected="every component an FMU (cosim.fmu)")
        ports = f.ports
        for port, var in list(zip(f.inputs, ports.in_vars)) + list(zip(f.outputs,
                                                                       ports.out_vars)):
            if hasattr(var, "index"):
                raise ConfigurationError(cname, f"port '{port}' is an element of the array "
                                         f"'{var.name}', which SSP 1.0 cannot connect",
                                         variable=port, expected="scalar ports")
            self.var_of[cname, port] = var
        kw = {"name": cname, "type": "application/x-fmu-sharedlibrary",
              "source": self._source(f)}
        if f.kind == "ModelExchange":
            kw["implementation"] = "ModelExchange"
        comp = etree.SubElement(self.elements, ssd + "Component", **kw)
        conns = etree.SubElement(comp, ssd + "Connectors")
        settings = list(f._settings)
        extra = f.on_setup(self.h) if f.on_setup is not None else {}
        values = [(var, val) for var, val in settings if var.name not in extra]
        values += [(f.file.variables[n], v) for n, v in extra.items()]
        # a value the FMU starts with anyway stays out: libcosim (0.0.6) cannot read the
        # INF of an open limit, and the archive says only what differs
        values = [(var, val) for var, val in values if not _is_start(var, val)]
        declared = [(var, kind) for kind, vars_, names in (
            ("input", ports.in_vars, f.inputs), ("output", ports.out_vars, f.outputs))
            for var, port in zip(vars_, names)
            if _ssp_type(var) != "Enumeration" or (cname, port) in self.connected]
        declared += [(var, "parameter") for var, _ in values
                     if var.causality in ("parameter", "structuralParameter")]
        for var, kind in declared:
            el = etree.SubElement(conns, ssd + "Connector", name=var.name, kind=kind)
            typ = etree.SubElement(el, ssc + _ssp_type(var))
            if _ssp_type(var) == "Enumeration":  # SSP names the enumeration type
                typ.set("name", getattr(var.declaredType, "name", None) or var.name)
        if values:
            self._parameters(comp, cname, values)
        if self.master.period[cname] != 1:
            ann = etree.SubElement(etree.SubElement(comp, ssd + "Annotations"),
                                   ssc + "Annotation", type=OSP_TYPE)
            etree.SubElement(ann, f"{{{OSP_NS}}}StepSizeHint",
                             value=repr(self.master.period[cname] * self.h))

    def _parameters(self, comp, cname: str, values) -> None:
        """The component's settings as an .ssv file, bound to it."""
        etree, ssv = self.etree, self.ssv
        ssv_name = f"resources/{cname.replace('/', '_')}.ssv"
        pset = etree.Element(ssv + "ParameterSet", nsmap={"ssv": SSV_NS}, version="1.0",
                             name=cname)
        params = etree.SubElement(pset, ssv + "Parameters")
        for var, val in values:
            typ = _ssp_type(var)
            p = etree.SubElement(params, ssv + "Parameter", name=var.name)
            etree.SubElement(p, ssv + typ, value=_text(val, typ))
        self.files[ssv_name] = etree.tostring(pset, xml_declaration=True, encoding="UTF-8",
                                              pretty_print=True)
        pb = etree.SubElement(etree.SubElement(comp, self.ssd + "ParameterBindings"),
                              self.ssd + "ParameterBinding", source=ssv_name)
        pb.set("type", "application/x-ssp-parameter-set")

    def connections(self) -> None:
        etree, ssd, ssc = self.etree, self.ssd, self.ssc
        connections = etree.SubElement(self.system, ssd + "Connections")
        for conn in self.master.connections:
            s, d = conn.src.name, conn.dst.name
            sp, dp = conn.src.outputs[conn.src_port], conn.dst.inputs[conn.dst_port]
            label = f"{s}.{sp} -> {d}.{dp}"
            if conn.delay:
                raise ConfigurationError(d, f"the connection {label} has a delay of "
                                         f"{conn.delay * self.h:g} s, which SSP cannot hold",
                                         variable=label, expected="connections without delay")
            sv, dv = self.var_of[s, sp], self.var_of[d, dp]
            factor, offset, table = _modifiers(conn, label)
            el = etree.SubElement(connections, ssd + "Connection", startElement=s,
                                  startConnector=sv.name, endElement=d, endConnector=dv.name)
            if factor != 1.0 or offset != 0.0:
                etree.SubElement(el, ssc + "LinearTransformation", factor=repr(factor),
                                 offset=repr(offset))
            elif table is not None:
                typ = _ssp_type(dv)
                kind = "Boolean" if typ == "Boolean" else "Integer"
                t = etree.SubElement(el, ssc + f"{kind}MappingTransformation")
                for a, b in table.items():
                    etree.SubElement(t, ssc + "MapEntry", source=_text(a, kind),
                                     target=_text(b, kind))
        if not len(connections):
            self.system.remove(connections)

    def experiment(self, start_time: float, stop_time: float | None) -> None:
        """The DefaultExperiment, with the OSP base step and our coupling."""
        etree, ssd, ssc = self.etree, self.ssd, self.ssc
        exp = etree.SubElement(self.root, ssd + "DefaultExperiment",
                               startTime=repr(float(start_time)))
        if stop_time is not None:
            exp.set("stopTime", repr(float(stop_time)))
        anns = etree.SubElement(exp, ssd + "Annotations")
        osp = etree.SubElement(anns, ssc + "Annotation", type=OSP_TYPE)
        alg = etree.SubElement(osp, f"{{{OSP_NS}}}Algorithm")
        etree.SubElement(alg, f"{{{OSP_NS}}}FixedStepAlgorithm", baseStepSize=repr(self.h))
        ours = etree.SubElement(anns, ssc + "Annotation", type=OUR_TYPE)
        cp = etree.SubElement(ours, f"{{{OUR_NS}}}Coupling", name=self.master.coupling.name)
        if self.master.loops:
            cp.set("loops", self.master.loops)

    def archive(self, path) -> str:
        """The SSD and the files as one zip, the same bytes each time; returns the path."""
        files = dict(self.files)
        files[SSD_NAME] = self.etree.tostring(self.root, xml_declaration=True,
                                              encoding="UTF-8", pretty_print=True)
        path = str(path)
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        tmp = path + ".part"
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            for n in sorted(files, key=lambda n: (n != SSD_NAME, n)):
                info = zipfile.ZipInfo(n, date_time=(1980, 1, 1, 0, 0, 0))  # same bytes
                info.compress_type = zipfile.ZIP_DEFLATED
                zf.writestr(info, files[n])
        os.replace(tmp, path)
        return path
