"""The system structure an SSD describes, flattened: its components, connectors and
links (what :func:`cosim.ssp.reader.read_ssp` returns), the names of the SSP files and
annotations, and :class:`SSPError`, the refusal of an SSP."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from cosim.core.errors import ConfigurationError

__all__ = ["SSPError", "System", "ComponentDef", "Connector", "Link", "ssp_kind",
           "SSD_NAME", "OSP_TYPE", "OSP_NS", "OUR_TYPE", "OUR_NS", "CONNECTOR_TYPES"]

SSD_NAME = "SystemStructure.ssd"
#: the annotation libcosim reads (base step, step size hints)
OSP_TYPE = "com.opensimulationplatform"
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
#: our own annotation: the coupling a system was exported with
OUR_TYPE = "org.ballplate-cosim"
OUR_NS = "urn:ballplate-cosim:ssp:1"

#: connector types of SSP 2.0 that are one SSP 1.0 kind here
CONNECTOR_TYPES = {"Real": "Real", "Float64": "Real", "Float32": "Real", "Integer": "Integer",
          "Int8": "Integer", "Int16": "Integer", "Int32": "Integer", "Int64": "Integer",
          "UInt8": "Integer", "UInt16": "Integer", "UInt32": "Integer",
          "UInt64": "Integer", "Boolean": "Boolean", "String": "String",
          "Enumeration": "Enumeration", "Binary": "Binary"}


def ssp_kind(fmi_type: str) -> str:
    """The SSP 1.0 connector kind of an FMU variable's type (FMI 2 or 3 names)."""
    return CONNECTOR_TYPES.get(fmi_type, "Integer" if "Int" in fmi_type else fmi_type)


class SSPError(ConfigurationError):
    """An SSP refused before any step: names the file and the element."""

    def __init__(self, file: str, element: str, message: str, expected: str | None = None):
        super().__init__(os.path.basename(str(file)) or str(file), message,
                         variable=element, expected=expected)
        self.file, self.element = file, element
        text = f"SSP '{file}', {element}: {message}"
        self.args = (text + (f" (expected {expected})" if expected else ""),)

    def __str__(self) -> str:
        return self.args[0]


@dataclass
class Connector:
    name: str
    kind: str            # input, output, parameter, calculatedParameter, inout
    type: str | None     # Real, Integer, Boolean, String, Enumeration, Binary; None: the FMU's
    unit: str | None = None


@dataclass
class ComponentDef:
    """One FMU of the system, by its path in the hierarchy."""
    name: str                     # "comp" or "sub/comp"
    source: str                   # the FMU's file on disk
    connectors: dict[str, Connector]
    kind: str | None = None       # CoSimulation or ModelExchange (SSP "implementation")
    step_hint: float | None = None  # osp:StepSizeHint
    parameters: dict = field(default_factory=dict)  # connector/variable -> value


@dataclass
class Link:
    """What feeds one input: a component's output (``src`` "comp.connector"), or a
    top-level connector (``src`` its name, ``external`` True); the modifiers are the
    transformations and unit conversions along the way, in order."""
    dst: str
    src: str
    modifiers: list
    external: bool = False
    element: str = ""  # the connection, for messages


@dataclass
class System:
    """A flattened SSP system, as :func:`read_ssp` returns it."""
    file: str
    name: str
    components: dict[str, ComponentDef]
    links: list[Link]
    connectors: dict[str, Connector]   # the top-level system's own
    start: float = 0.0
    stop: float | None = None
    base_step: float | None = None      # osp:FixedStepAlgorithm baseStepSize
    coupling: str | None = None         # our own annotation
    osp: bool = False                   # the OSP algorithm annotation is present
    top_values: dict = field(default_factory=dict)  # top-level parameter connector -> value
    # top-level parameter connector -> [(component, connector, modifiers)] it feeds
    top_parameters: dict = field(default_factory=dict)
    # top-level output connector -> ("component.connector" feeding it, modifiers)
    outputs: dict = field(default_factory=dict)
