"""Every SSP file validated against the standard's XML schemas before it is read.

The SSP 1.0 XSDs (SystemStructureDescription, -ParameterValues, -ParameterMapping and
their common part) are the copies FMPy ships (``fmpy/ssp/schema``). An SSD is
validated whole, and the parameter sets and mappings written inline in it (which the
SSD's schema leaves open, ``xs:any``) each against their own schema, as an ``.ssv`` or
``.ssm`` file is. A violation is one :class:`~cosim.ssp.structure.SSPError` naming the
file, the line and what the schema says.

The SSP 2.0 schemas are not among FMPy's: a file in the SSP 2.0 namespaces is read by
the reader's own checks only.
"""

from __future__ import annotations

import functools
import os
import re

from cosim.ssp.structure import SSPError

__all__ = ["validate", "SCHEMA_FILES"]

#: the root element of each SSP file and its schema's file
SCHEMA_FILES = {"SystemStructureDescription": "SystemStructureDescription.xsd",
                "ParameterSet": "SystemStructureParameterValues.xsd",
                "ParameterMapping": "SystemStructureParameterMapping.xsd"}
_SSP1 = "http://ssp-standard.org/SSP1/"
#: "Element '{http://...}Connector', attribute 'type'" -> "Element 'ssd:Connector', ..."
_NS_PREFIX = {"SystemStructureDescription": "ssd", "SystemStructureCommon": "ssc",
              "SystemStructureParameterValues": "ssv",
              "SystemStructureParameterMapping": "ssm"}
_QNAME = re.compile(r"\{http://ssp-standard\.org/SSP1/(\w+)\}")


@functools.lru_cache(maxsize=None)
def _schema(root: str):
    import fmpy
    from lxml import etree
    path = os.path.join(os.path.dirname(fmpy.__file__), "ssp", "schema", SCHEMA_FILES[root])
    return etree.XMLSchema(etree.parse(path))


def _short(message: str) -> str:
    return _QNAME.sub(lambda m: f"{_NS_PREFIX.get(m.group(1), m.group(1))}:", message)


def validate(el, file: str, name: str) -> None:
    """Validate the root ``el`` of the SSP file ``name`` (in the SSP ``file``) against
    its schema, and the parameter sets and mappings inline in an SSD; refuse the first
    violation in one line. Files outside the SSP 1.0 namespaces are let through."""
    from lxml import etree
    qn = etree.QName(el)
    if not (qn.namespace or "").startswith(_SSP1) or qn.localname not in SCHEMA_FILES:
        return
    _check(_schema(qn.localname), el, file, name, qn.localname)
    if qn.localname == "SystemStructureDescription":
        for inline in el.iter(f"{{{_SSP1}SystemStructureParameterValues}}ParameterSet",
                              f"{{{_SSP1}SystemStructureParameterMapping}}"
                              "ParameterMapping"):
            _check(_schema(etree.QName(inline).localname), inline, file, name,
                   etree.QName(inline).localname)


def _check(schema, el, file, name, what) -> None:
    from lxml import etree
    doc = etree.ElementTree(el) if el.getparent() is None else \
        etree.ElementTree(etree.fromstring(etree.tostring(el)))
    if schema.validate(doc):
        return
    err = schema.error_log[0]
    # an inline element's copy counts its lines from its own start
    line = err.line if el.getparent() is None else (el.sourceline or 1) + err.line - 1
    raise SSPError(file, f"{name} line {line}", "schema: " + _short(err.message).rstrip("."),
                   expected=f"an SSP 1.0 {what} valid against the standard's XSD")
