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
    kind: str | None = None       # CoSimulation, ModelExchange (SSP "implementation"),
    #                               or "table" for a signal table (type text/csv)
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
    loops: str | None = None            # our annotation: how algebraic loops are solved
    # top-level output connector -> ("component.connector" feeding it, modifiers)
    outputs: dict = field(default_factory=dict)
    # every system's connectors by spelled name ("sys.x", "sub.x", "sub/inner.x"):
    # the connector, what an input or parameter feeds [(component, connector,
    # modifiers)], the component output behind an output, the values bound to them
    system_connectors: dict = field(default_factory=dict)
    feeds: dict = field(default_factory=dict)
    system_outputs: dict = field(default_factory=dict)
    values: dict = field(default_factory=dict)

    def set_connector(self, key: str, value) -> None:
        """A value for the system connector ``key`` (spelled): onto every component
        connector it feeds, through the modifiers along the way, as a start value."""
        from cosim.core.connection import apply_chain
        self.values[key] = value
        for comp, conn, mods in self.feeds.get(key, ()):
            v = value
            if mods and isinstance(v, (int, float)) and not isinstance(v, bool):
                v = apply_chain(mods, float(v))
            self.components[comp].parameters[conn] = v

    def connector_key(self, name: str) -> str | None:
        """The spelled name of a system connector a user names: spelled already, or a
        top-level connector by its bare name; None for none."""
        if name in self.system_connectors:
            return name
        key = f"{self.name}.{name}"
        return key if key in self.system_connectors else None
