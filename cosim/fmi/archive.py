"""An FMU file, opened and checked once.

:class:`FMUFile` refuses, each with one ConfigurationError that names the file, what is
wrong and what exists instead: a file that is not an FMU, an FMI version other than 2.0
or 3.x (FMI 1.0 included), a model description fmpy cannot read, one that declares a
variable name twice, an FMU with neither interface, a kind it lacks and a missing binary
for this platform. Nothing is loaded: these checks read the archive and its XML only, so
they run in the master's process even for an FMU that will run in a child process.
"""

from __future__ import annotations

import io
import os
import xml.etree.ElementTree as ET
import zipfile

from cosim.core.errors import ConfigurationError
from cosim.fmi.standards import standard_of

__all__ = ["FMUFile", "CS", "ME"]

CS, ME = "CoSimulation", "ModelExchange"

#: the generationTool (modelDescription.xml) of this project's own FMUs
#: (``cosim.models.fmu.build``), which run in this process by default
OWN_GENERATOR = "ballplate-cosim"


def _fmi_version(xml: bytes) -> str | None:
    """The fmiVersion attribute of a model description, read before parsing the rest
    (fmpy parses FMI 1.0 too; we want to refuse it by its version, not by its shape)."""
    try:
        for _, el in ET.iterparse(io.BytesIO(xml), events=("start",)):
            return el.get("fmiVersion", "")
    except ET.ParseError:
        return None  # unreadable: reported when the whole file is parsed
    return None


def _supported(version: str | None) -> bool:
    return version == "2.0" or (version or "").startswith("3.")


class FMUFile:
    """An FMU file: its model description (fmpy's), kinds, platform and variables.

    Parameters
    ----------
    path : str or path-like
        The ``.fmu`` archive.
    component : str
        The component's name, used in error messages.

    Raises
    ------
    ConfigurationError
        For anything that makes the file unusable (see the module doc).
    """

    def __init__(self, path, component: str = "fmu"):
        self.path = p = str(path)
        self.component = component
        if not os.path.isfile(p):
            raise ConfigurationError(component, f"{p}: no such file", variable="path",
                                     expected="an existing .fmu file")
        if not zipfile.is_zipfile(p):
            raise ConfigurationError(component, f"{p} is not an FMU (not a zip archive)",
                                     variable="path", expected="an .fmu archive")
        with zipfile.ZipFile(p) as zf:
            names = zf.namelist()
            xml = zf.read("modelDescription.xml") if "modelDescription.xml" in names else None
        if xml is None:
            raise ConfigurationError(component, f"{p} is not an FMU (no modelDescription.xml)",
                                     variable="modelDescription.xml",
                                     expected="an .fmu archive with a modelDescription.xml")
        version = _fmi_version(xml)
        if version is not None and not _supported(version):
            raise ConfigurationError(component, f"{p}: FMI version {version or '(none)'} is "
                                     "not supported", variable="fmiVersion",
                                     expected="FMI 2.0 or 3.0")
        import fmpy
        try:
            md = fmpy.read_model_description(p, validate=False)
        except Exception as exc:  # a broken XML file: fmpy's first line says where
            raise ConfigurationError(component, f"{p}: unreadable modelDescription.xml: "
                                     f"{str(exc).splitlines()[0] if str(exc) else exc!r}",
                                     variable="modelDescription.xml",
                                     expected="a valid FMI 2.0 or 3.0 model description") from None
        if not _supported(md.fmiVersion):
            raise ConfigurationError(component, f"{p}: FMI version {md.fmiVersion} is not "
                                     "supported", variable="fmiVersion",
                                     expected="FMI 2.0 or 3.0")
        self.md = md
        self.version = md.fmiVersion
        #: FMI 2.0 or 3.0, as the adapter that speaks it (cosim.fmi.standards)
        self.standard = standard_of(self.version)
        self.kinds = tuple(k for k, el in ((CS, md.coSimulation), (ME, md.modelExchange))
                           if el is not None)
        if not self.kinds:
            raise ConfigurationError(component, f"{p} supports neither Co-Simulation nor "
                                     "Model Exchange", variable="kind",
                                     expected="an FMU with a CoSimulation or ModelExchange "
                                     "interface")
        self.platform = self.standard.platform()
        self._names = names
        self.variables = {}
        for v in md.modelVariables:
            if v.name in self.variables:
                raise ConfigurationError(component, f"{p}: the model description declares "
                                         f"the variable '{v.name}' twice", variable=v.name,
                                         expected="unique variable names")
            self.variables[v.name] = v
        self.units = {u.name: u for u in md.unitDefinitions}

    @property
    def in_process_by_default(self) -> bool:
        """Whether the FMU runs in this process unless told otherwise (``fmu(...,
        isolate=None)``), as it declares itself: made by this project's generator
        (:data:`OWN_GENERATOR` begins its ``generationTool``) and with its build's stamp
        beside it (``FILE.fmu.sha256``). Any other FMU runs in a child process."""
        tool = self.md.generationTool or ""
        return (tool.startswith(OWN_GENERATOR + " ")
                and os.path.isfile(self.path + ".sha256"))

    def default_kind(self) -> str:
        """Co-Simulation where the FMU has it, else Model Exchange."""
        return CS if CS in self.kinds else ME

    def check_kind(self, kind: str) -> None:
        """Refuse a kind the FMU lacks, or one whose binary is not in the archive."""
        if kind not in (CS, ME):
            raise ConfigurationError(self.component, f"{self.path}: unknown FMU kind '{kind}'",
                                     variable="kind", expected=f"{CS} or {ME}")
        if kind not in self.kinds:
            raise ConfigurationError(self.component, f"{self.path} has no {kind} interface",
                                     variable="kind",
                                     expected="one of the kinds it has: " + ", ".join(self.kinds))
        import fmpy
        lib = f"binaries/{self.platform}/{self.model_identifier(kind)}{fmpy.sharedLibraryExtension}"
        if lib not in self._names:
            have = sorted({n.split("/")[1] for n in self._names
                           if n.startswith("binaries/") and n.count("/") >= 2 and n.split("/")[1]})
            raise ConfigurationError(self.component, f"{self.path} has no binary for this "
                                     f"platform ({lib})", variable=self.platform,
                                     expected="a binary for " + self.platform + "; it has: "
                                     + (", ".join(have) if have else "no binaries"))

    def once_per_process(self, kind: str) -> bool:
        """Whether the FMU declares that it can be instantiated only once per process
        (FMI's ``canBeInstantiatedOnlyOncePerProcess``): it then needs a process of its
        own."""
        el = self.md.coSimulation if kind == CS else self.md.modelExchange
        return bool(el is not None and el.canBeInstantiatedOnlyOncePerProcess)

    def model_identifier(self, kind: str) -> str:
        el = self.md.coSimulation if kind == CS else self.md.modelExchange
        return el.modelIdentifier

    def unit_of(self, var) -> str | None:
        """The unit a variable declares, itself or through its declared type."""
        u = var.unit
        if u is None and var.declaredType is not None:
            u = getattr(var.declaredType, "unit", None)
        return u
