"""The elements of SSP files as values: XML helpers, units and their conversions,
connectors, typed values, connection transformations, annotations and the default
experiment (SSP 1.0 and the SSP 2.0 forms :mod:`cosim.ssp.reader` reads). Each refusal
is one :class:`~cosim.ssp.structure.SSPError` naming the file and the element."""

from __future__ import annotations

import math
import re

from cosim.core.connection import Linear, Mapping
from cosim.ssp.structure import CONNECTOR_TYPES, OSP_TYPE, OUR_TYPE, Connector, SSPError

__all__ = ["local", "kids", "kid", "where", "needed", "check_root", "float_", "units", "unit_conversion",
           "connectors", "value", "step_hint", "transformation", "experiment", "BASE_UNITS"]

_SSP_NS = re.compile(r"^http://ssp-standard\.org/SSP[12]/(SystemStructure\w+)$")


# --- XML helpers ---------------------------------------------------------------------------
def local(el) -> str:
    from lxml import etree
    return etree.QName(el).localname if isinstance(el.tag, str) else ""


def kids(el, name: str | None = None):
    return [c for c in el if isinstance(c.tag, str) and (name is None or local(c) == name)]


def kid(el, name: str):
    found = kids(el, name)
    return found[0] if found else None


def needed(el, name: str, file, element: str) -> str:
    """The attribute ``name`` of ``el``, refused where it is missing or empty (the
    schema's ``use="required"``, for files no schema checks)."""
    v = el.get(name)
    if not v:
        raise SSPError(file, element, f"{local(el)} without {name}{where(el)}",
                       expected=f"a {local(el)} with its {name}")
    return v


def where(el) -> str:
    line = getattr(el, "sourceline", None)
    return f" (line {line})" if line else ""


def check_root(el, file: str, want: str) -> None:
    """Refuse a root element that is not SSP's ``want`` (e.g. SystemStructureDescription)."""
    from lxml import etree
    ns = etree.QName(el).namespace or ""
    m = _SSP_NS.match(ns)
    if local(el) != want or not m:
        raise SSPError(file, local(el) or "root", f"root element {{{ns}}}{local(el)}",
                       expected=f"an SSP {want} (namespace http://ssp-standard.org/SSP1/...)")


def float_(file, element: str, text, what: str) -> float:
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise SSPError(file, element, f"{what} {text!r} is not a number",
                       expected="a number") from None
    if not math.isfinite(v):
        raise SSPError(file, element, f"{what} {text!r}", expected="a finite number")
    return v


# --- units ---------------------------------------------------------------------------------
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def units(root, file) -> dict:
    out = {}
    units = kid(root, "Units")
    for u in kids(units, "Unit") if units is not None else ():
        b = kid(u, "BaseUnit")
        name = needed(u, "name", file, "Units")
        attrs = b.attrib if b is not None else {}
        try:
            exps = tuple(int(attrs.get(k, 0)) for k in BASE_UNITS)
        except ValueError:
            raise SSPError(file, f"unit '{name}'", f"base unit exponents {dict(attrs)}",
                           expected="integer exponents") from None
        out[name] = (exps, float_(file, f"unit '{name}'", attrs.get("factor", 1.0), "factor"),
                     float_(file, f"unit '{name}'", attrs.get("offset", 0.0), "offset"))
    return out


def unit_conversion(file, element: str, units: dict, a: str | None, b: str | None):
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
def connectors(el, file, owner: str) -> dict[str, Connector]:
    out = {}
    block = kid(el, "Connectors")
    for c in kids(block, "Connector") if block is not None else ():
        name, kind = c.get("name"), c.get("kind")
        element = f"connector '{owner}.{name}'"
        if not name or kind not in ("input", "output", "parameter", "calculatedParameter",
                                    "inout"):
            raise SSPError(file, element, f"kind {kind!r}{where(c)}", expected="input, "
                           "output, parameter or calculatedParameter")
        typ, unit = None, None
        for t in kids(c):
            tag = local(t)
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


def value(p, file, element):
    for t in kids(p):
        tag = local(t)
        if tag not in CONNECTOR_TYPES:
            continue
        kind, text = CONNECTOR_TYPES[tag], t.get("value")
        if kind == "Real":
            if text in ("INF", "-INF"):  # xs:double's infinities (a limit left open)
                return float(text.lower()), t.get("unit")
            return float_(file, element, text, "value"), t.get("unit")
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


def step_hint(el, file, owner) -> float | None:
    block = kid(el, "Annotations")
    for a in kids(block, "Annotation") if block is not None else ():
        if a.get("type") == OSP_TYPE:
            hint = kid(a, "StepSizeHint")
            if hint is not None:
                return float_(file, f"component '{owner}'", hint.get("value"),
                              "osp:StepSizeHint")
    return None


def transformation(c, file, element):
    mods = []
    for t in kids(c):
        tag = local(t)
        if tag in ("Annotations", "ConnectionGeometry"):
            continue
        if tag == "LinearTransformation":
            mods.append(Linear(float_(file, element, t.get("factor", 1.0), "factor"),
                               float_(file, element, t.get("offset", 0.0), "offset")))
        elif tag in ("BooleanMappingTransformation", "IntegerMappingTransformation"):
            table = {}
            for e in kids(t, "MapEntry"):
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



def experiment(root, file):
    """(start, stop, base step, coupling, OSP annotation present, loops) of the SSD's
    DefaultExperiment and its annotations (ours: ``<Coupling name=... loops=...>``)."""
    start, stop, step, coupling, osp, loops = 0.0, None, None, None, False, None
    de = kid(root, "DefaultExperiment")
    if de is not None:
        if de.get("startTime") is not None:
            start = float_(file, "DefaultExperiment", de.get("startTime"), "startTime")
        if de.get("stopTime") is not None:
            stop = float_(file, "DefaultExperiment", de.get("stopTime"), "stopTime")
        block = kid(de, "Annotations")
        for a in kids(block, "Annotation") if block is not None else ():
            if a.get("type") == OSP_TYPE:
                alg = kid(a, "Algorithm")
                fixed = kid(alg, "FixedStepAlgorithm") if alg is not None else None
                if fixed is not None:
                    osp = True
                    step = float_(file, "osp:FixedStepAlgorithm",
                                  fixed.get("baseStepSize"), "baseStepSize")
            elif a.get("type") == OUR_TYPE:
                cp = kid(a, "Coupling")
                if cp is not None:
                    coupling, loops = cp.get("name"), cp.get("loops")
    return start, stop, step, coupling, osp, loops


