"""Builds the misbehaving probe FMU (probe.c) for the fault tests: one compile per session,
then one archive per case, with the case's model description and resources/fault.txt."""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from cosim.models.fmu import build as fmu_build

HERE = Path(__file__).resolve().parent

#: the probe's variables: name, type, value reference, causality, variability, extras
VARIABLES = [
    ("x", "Real", 0, "input", "continuous", {"start": "0"}),
    ("y", "Real", 1, "output", "continuous", {}),
    ("k", "Real", 2, "parameter", "tunable", {"start": "1"}),
    ("der(y)", "Real", 4, "local", "continuous", {"derivative": "2"}),
    ("n", "Integer", 0, "input", "discrete", {"start": "0"}),
    ("count", "Integer", 1, "output", "discrete", {}),
    ("on", "Boolean", 0, "input", "discrete", {"start": "false"}),
    ("flag", "Boolean", 1, "output", "discrete", {}),
]


def compile_probe(out_dir: Path) -> Path:
    lib = Path(out_dir) / "probe.so"
    subprocess.run([fmu_build.compiler(), "-shared", "-fPIC", "-O1", "-std=c99",
                    "-D_POSIX_C_SOURCE=200809L", "-I", str(fmu_build.fmi_header_dir()),
                    str(HERE / "probe.c"), "-o", str(lib)], check=True)
    return lib


def model_description(variables=VARIABLES, version="2.0", cs=True, me=True,
                      dependencies: dict | None = None) -> str:
    """The XML; ``dependencies`` maps an output's name to the names it depends on, or to
    None for no attribute (the standard's default); outputs not named depend on nothing."""
    deps = {v[0]: [] for v in variables if v[3] == "output"}
    deps.update(dependencies or {})
    index = {v[0]: i + 1 for i, v in enumerate(variables)}
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<fmiModelDescription fmiVersion="{version}" modelName="probe" '
             'guid="{6b7e0c1a-probe}" numberOfEventIndicators="0">']
    if me:
        lines.append('  <ModelExchange modelIdentifier="probe"/>')
    if cs:
        lines.append('  <CoSimulation modelIdentifier="probe" '
                     'canHandleVariableCommunicationStepSize="true"/>')
    lines.append("  <ModelVariables>")
    for name, typ, vr, caus, var, extra in variables:
        attrs = " ".join(f'{k}="{v}"' for k, v in extra.items())
        lines.append(f'    <ScalarVariable name={quoteattr(name)} valueReference="{vr}" '
                     f'causality="{caus}" variability="{var}">')
        lines.append(f"      <{typ} {attrs}/>")
        lines.append("    </ScalarVariable>")
    lines.append("  </ModelVariables>")
    lines.append("  <ModelStructure>")
    lines.append("    <Outputs>")
    for name, d in deps.items():
        attr = "" if d is None else f' dependencies="{" ".join(str(index[x]) for x in d)}"'
        lines.append(f'      <Unknown index="{index[name]}"{attr}/>')
    lines.append("    </Outputs>")
    ders = [v for v in variables if "derivative" in v[5]]
    if ders:
        lines.append("    <Derivatives>")
        lines += [f'      <Unknown index="{index[v[0]]}"/>' for v in ders]
        lines.append("    </Derivatives>")
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


def probe_fmu(path: Path, lib: Path, fault: str | None = None, xml: str | None = None) -> str:
    """An archive ``path`` with the compiled probe, ``xml`` (default: the plain probe)
    and, for a ``fault`` such as ``"segv_step 0.5"``, its resources/fault.txt."""
    import fmpy
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", xml or model_description())
        zf.write(lib, f"binaries/{fmpy.platform}/probe{fmpy.sharedLibraryExtension}")
        if fault:
            zf.writestr("resources/fault.txt", fault + "\n")
    return str(path)


# --- the event FMU (events.c): Model Exchange events the Reference-FMUs do not show -------

EVENT_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="events" guid="{6b7e0c1a-events}"
                     numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="events"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous"
                    initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1" causality="local"
                    variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="count" valueReference="0" causality="output"
                    variability="discrete"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies=""/><Unknown index="3" dependencies=""/></Outputs>
    <Derivatives><Unknown index="2" dependencies=""/></Derivatives>
    <InitialUnknowns><Unknown index="3" dependencies=""/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def compile_events(out_dir: Path) -> Path:
    lib = Path(out_dir) / "events.so"
    subprocess.run([fmu_build.compiler(), "-shared", "-fPIC", "-O1", "-std=c99",
                    "-D_POSIX_C_SOURCE=200809L", "-I", str(fmu_build.fmi_header_dir()),
                    str(HERE / "events.c"), "-o", str(lib)], check=True)
    return lib


def events_fmu(path: Path, lib: Path, mode: str | None = None) -> str:
    """An archive ``path`` with the compiled event FMU and, for a ``mode`` such as
    ``"time 0.0125"``, its resources/mode.txt."""
    import fmpy
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", EVENT_XML)
        zf.write(lib, f"binaries/{fmpy.platform}/events{fmpy.sharedLibraryExtension}")
        if mode:
            zf.writestr("resources/mode.txt", mode + "\n")
    return str(path)
