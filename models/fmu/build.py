"""Build the lightweight plants into FMUs (FMI 2.0 and 3.0, Co-Simulation and Model Exchange).

The C sources are in the repository folder ``models/fmu/``, beside this module (installed
as the package data of ``cosim.models.fmu``): a shared FMI wrapper in ``common/`` and one folder per model with
``model.json`` (its variables: the one description both ``modelDescription.xml`` files and
the generated C tables ``variables.h`` / ``variables.c`` are made from) and ``model.c``
(the model callbacks); what the FMUs share beyond that -- their log categories, the event
indicator of each plate axis a model.json's ``"plate"`` names -- is in
``common/plate.json``, so this generator holds no knowledge of the plate. Each FMU is
built with the system C compiler (``$CC``, else ``cc`` or ``gcc``) on first use, into a
cache folder (``build/fmu/`` of the checkout, else
``~/.cache/ballplate-cosim/fmu``; ``$COSIM_FMU_DIR`` overrides), and rebuilt when the
hash of its sources, this generator, the FMI headers or the compiler changes.
An archive holds ``modelDescription.xml``, ``binaries/<platform>/<id>.so`` and
``sources/`` (everything needed to rebuild it with one compiler call, FMI headers
included; FMI 3 also ``sources/buildDescription.xml``).
The FMI headers are fmpy's (``fmpy/c-code``), not copies kept in this repository.
"""

from __future__ import annotations

__all__ = ["BLOCKS", "build", "build_all", "BuiltFMU", "source_dir", "default_out_dir",
           "compiler", "MODELS", "VERSIONS", "KINDS", "equations", "value_references"]

import functools
import hashlib
import json
import os
import re
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

from cosim.core.cbuild import cache_dir, compiler, compiler_id as _compiler_id, lock as _lock
from cosim.core.errors import ConfigurationError

#: the analytic plants (cosim/models) in C: each the twin of its Python form
MODELS = ("reduced", "linear", "ker", "full", "beam", "ker_full")
#: the seeds' discrete blocks (servo, references, state feedback) as Co-Simulation FMUs,
#: built by the same core: their loops can leave as SSP (cosim.ssp)
BLOCKS = ("servo", "state_feedback", "ref_step", "ref_sine", "ref_circle")
VERSIONS = ("2.0", "3.0")
KINDS = ("CoSimulation", "ModelExchange")
#: the generationTool of every FMU built here (cosim.fmi.archive.OWN_GENERATOR begins it)
GENERATOR = "ballplate-cosim fmu_build 1"

_UNITS = {  # name -> base-unit exponents
    "s": {"s": 1}, "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2},
    "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1}, "rad/s2": {"rad": 1, "s": -2},
    "kg": {"kg": 1}, "kg.m2": {"kg": 1, "m": 2}, "N": {"kg": 1, "m": 1, "s": -2},
    "Hz": {"s": -1},
}
_DISPLAY = {"rad": [("deg", 57.29577951308232)], "rad/s": [("deg/s", 57.29577951308232)]}
_DER_UNIT = {"m": "m/s", "m/s": "m/s2", "rad": "rad/s", "rad/s": "rad/s2"}
SUBSTEP = "rk4.h_max"


def source_dir() -> Path:
    """The folder with the C sources (``models/fmu`` of the checkout): this module's."""
    return Path(__file__).resolve().parent


def default_out_dir() -> Path:
    return cache_dir("fmu", "COSIM_FMU_DIR")


def fmi_header_dir() -> Path:
    import fmpy
    d = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (d / "fmi2Functions.h").is_file() or not (d / "fmi3Functions.h").is_file():
        raise ConfigurationError("fmu-build", f"no FMI headers in {d}", variable="fmpy",
                                 expected="fmpy with its c-code folder (fmi2/fmi3 headers)")
    return d


def platform_dir(fmi_version: str) -> str:
    import fmpy
    return fmpy.platform if fmi_version.startswith("2") else fmpy.platform_tuple


@dataclass(frozen=True)
class BuiltFMU:
    name: str
    fmi_version: str
    path: Path
    model_identifier: str
    kinds: tuple[str, ...] = KINDS

    def as_dict(self) -> dict:
        return {"name": self.name, "path": str(self.path), "fmi_version": self.fmi_version,
                "kinds": list(self.kinds), "model_identifier": self.model_identifier}


# --- the model description --------------------------------------------------------------

def load_spec(model: str, src: Path | None = None) -> dict:
    src = source_dir() if src is None else src
    path = src / model / "model.json"
    if model not in MODELS + BLOCKS or not path.is_file():
        raise ConfigurationError("fmu-build", f"unknown FMU model '{model}'", variable="model",
                                 expected="one of: " + ", ".join(MODELS + BLOCKS))
    with open(path) as fh:
        spec = json.load(fh)
    spec["_shared"] = _shared(str(src))
    return spec


@functools.lru_cache(maxsize=None)
def _shared(src: str) -> dict:
    """``common/plate.json`` of the sources: the log categories, the plate axes'
    event indicators."""
    with open(Path(src) / "common" / "plate.json") as fh:
        return json.load(fh)


def indicator_name(spec: dict, position: str) -> str:
    """The event indicator of the plate axis ``position`` (common/plate.json)."""
    return spec["_shared"]["indicator"]["name"].format(position=position)


def variables(spec: dict) -> list[dict]:
    """All variables in value-reference order: time, the listed ones, der(state) for each
    state, and an event indicator per plate axis. Adds vr, index (1-based), c_name, initial."""
    out = [{"name": "time", "causality": "independent", "variability": "continuous",
            "unit": "s", "description": "simulation time"}]
    out += [dict(v) for v in spec["variables"]]
    by_name = {v["name"]: v for v in out}
    for state, start in spec["states"]:
        sv = by_name[state]
        sv["state_start"] = start
        if spec.get("discrete"):  # a discrete block's state has no derivative
            continue
        out.append({"name": f"der({state})", "causality": "local", "variability": "continuous",
                    "unit": _DER_UNIT.get(sv.get("unit")), "derivative": state,
                    "description": f"time derivative of {state}"})
    pos, half = (spec["plate"]["position"], spec["plate"]["half"]) if "plate" in spec \
        else ((), ())
    ind = spec["_shared"]["indicator"]
    for p, hname in zip(pos, half):
        out.append({"name": indicator_name(spec, p), "causality": "local",
                    "variability": "continuous", "indicator": True,
                    "description": ind["description"].format(position=p, half=hname)})
    seen = set()
    for i, v in enumerate(out):
        v.setdefault("type", "Real")
        v.setdefault("variability", "continuous")
        v["vr"] = i
        v["index"] = i + 1
        v["c_name"] = re.sub(r"\W+", "_", v["name"]).strip("_")
        if v["c_name"] in seen:
            raise ConfigurationError("fmu-build", f"two variables map to C name {v['c_name']}",
                                     variable=v["name"], expected="distinct names")
        seen.add(v["c_name"])
        cz = v["causality"]
        v["initial"] = {"parameter": "exact", "input": None, "independent": None}.get(
            cz, "calculated")
        if cz in ("parameter", "input") and "start" not in v:
            raise ConfigurationError("fmu-build", "parameter or input without start value",
                                     variable=v["name"], expected="a start value")
    return out


def _start_text(v) -> str:
    s = v["start"]
    if v["type"] == "Boolean":
        return "true" if s else "false"
    if isinstance(s, str):
        return s  # "INF"
    return repr(float(s))


def _c_start(v) -> str:
    if "start" not in v:
        return "0.0"
    s = v["start"]
    if v["type"] == "Boolean":
        return "1.0" if s else "0.0"
    if isinstance(s, str):
        return {"INF": "INFINITY", "-INF": "(-INFINITY)"}[s]
    return repr(float(s))


def gen_header(spec: dict, token: str) -> str:
    vs = variables(spec)
    lines = [
        f"/* generated by {GENERATOR} from {spec['name']}/model.json; do not edit */",
        "#ifndef BALLPLATE_VARIABLES_H", "#define BALLPLATE_VARIABLES_H", "",
        f"#define MODEL_IDENTIFIER {spec['model_identifier']}",
        f'#define INSTANTIATION_TOKEN "{token}"',
        f"#define N_VARS {len(vs)}",
        f"#define N_STATES {len(spec['states'])}",
        f"#define N_INPUTS {sum(v['causality'] == 'input' for v in vs)}",
        f"#define KINEMATIC_INPUTS {1 if spec.get('kinematic_inputs') else 0}",
        f"#define DISCRETE_MODEL {1 if spec.get('discrete') else 0}",
        f"#define HAS_PLATE {1 if 'plate' in spec else 0}",
        f"#define N_POSITIONS {len(spec['plate']['position']) if 'plate' in spec else 0}",
        f"#define MODEL_INITIALIZE {1 if spec.get('initialize') else 0}", "",
        "enum {",
    ]
    lines += [f"    VR_{v['c_name']} = {v['vr']}," for v in vs]
    lines += ["};", ""]
    if any(v["name"] == SUBSTEP for v in vs):
        lines += [f"#define VR_SUBSTEP VR_{SUBSTEP.replace('.', '_')}"]
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def gen_tables(spec: dict) -> str:
    vs = variables(spec)
    by = {v["name"]: v for v in vs}
    cz = {"independent": "C_INDEPENDENT", "parameter": "C_PARAMETER",
          "calculatedParameter": "C_CALCULATED_PARAMETER", "input": "C_INPUT",
          "output": "C_OUTPUT", "local": "C_LOCAL"}
    var = {"constant": "V_CONSTANT", "fixed": "V_FIXED", "tunable": "V_TUNABLE",
           "discrete": "V_DISCRETE", "continuous": "V_CONTINUOUS"}

    def refs(names):
        return ", ".join(f"VR_{by[n]['c_name']}" for n in names)

    states = [s for s, _ in spec["states"]]
    lines = [f"/* generated by {GENERATOR} from {spec['name']}/model.json; do not edit */",
             "#include <math.h>", '#include "model.h"', "",
             "const VarInfo VARS[N_VARS] = {"]
    for v in vs:
        t = "T_BOOL" if v["type"] == "Boolean" else "T_REAL"
        lines.append(f'    {{"{v["name"]}", {t}, {cz[v["causality"]]}, '
                     f'{var[v["variability"]]}, {_c_start(v)}}},')
    # a table with no entries gets one unused 0, as C99 has no empty initialiser
    lines += ["};", "",
              f"const unsigned STATE_VR[N_STATES + 1] = {{{refs(states) or 0}}};",
              f"const unsigned STATE_START_VR[N_STATES + 1] = "
              f"{{{refs(s for _, s in spec['states']) or 0}}};",
              f"const unsigned INPUT_VR[N_INPUTS + 1] = "
              f"{{{refs(v['name'] for v in vs if v['causality'] == 'input') or 0}}};"]
    if not spec.get("discrete"):
        lines += [f"const unsigned DERIV_VR[N_STATES + 1] = "
                  f"{{{refs(f'der({s})' for s in states)}}};"]
    if "plate" in spec:
        lines += [f"const unsigned POSITION_VR[N_POSITIONS] = "
                  f"{{{refs(spec['plate']['position'])}}};",
                  f"const unsigned HALF_VR[N_POSITIONS] = {{{refs(spec['plate']['half'])}}};",
                  f"const unsigned INDICATOR_VR[N_POSITIONS] = "
                  f"{{{refs(indicator_name(spec, p) for p in spec['plate']['position'])}}};"]
    lines.append("")
    return "\n".join(lines)


ME_KIND = "ModelExchange"


def spec_kinds(spec: dict) -> tuple[str, ...]:
    """The interfaces a model's FMU has: both for the plants, Co-Simulation only for the
    discrete blocks (``"kinds"`` in model.json)."""
    return tuple(spec.get("kinds", KINDS))


def _units_xml(vs, indent="  ") -> list[str]:
    used = sorted({v["unit"] for v in vs if v.get("unit")})
    out = [f"{indent}<UnitDefinitions>"]
    for u in used:
        base = " ".join(f'{k}="{e}"' for k, e in _UNITS[u].items())
        disp = _DISPLAY.get(u, [])
        if not disp:
            out.append(f'{indent}  <Unit name="{u}"><BaseUnit {base}/></Unit>')
            continue
        out.append(f'{indent}  <Unit name="{u}">')
        out.append(f"{indent}    <BaseUnit {base}/>")
        for name, factor in disp:
            out.append(f'{indent}    <DisplayUnit name="{name}" factor="{factor!r}"/>')
        out.append(f"{indent}  </Unit>")
    out.append(f"{indent}</UnitDefinitions>")
    return out


def _log_xml(spec: dict) -> list[str]:
    out = ["  <LogCategories>"]
    for name, desc in spec["_shared"]["log_categories"]:
        tag = "Category"
        out.append(f'    <{tag} name="{name}" description={quoteattr(desc)}/>')
    out.append("  </LogCategories>")
    return out


def model_description(spec: dict, version: str, token: str, c_files: list[str]) -> str:
    vs = variables(spec)
    if version == "2.0":
        # FMI 2.0 makes the independent variable optional, and FMI Library (libcosim's
        # importer) refuses it without a start value: leave time out, renumber the indices
        vs = [dict(v, index=i + 1) for i, v in
              enumerate(v for v in vs if v["causality"] != "independent")]
    by = {v["name"]: v for v in vs}
    ident = spec["model_identifier"]
    me = ME_KIND in spec_kinds(spec)
    n_ind = sum(1 for v in vs if v.get("indicator"))
    head = ['<?xml version="1.0" encoding="UTF-8"?>']
    common = (f'modelName="{ident}" description={quoteattr(spec["description"])} '
              f'generationTool="{GENERATOR}" variableNamingConvention="structured"')
    caps = ('needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" '
            'canGetAndSet{S}="true" canSerialize{S}="true"')
    if version == "2.0":
        caps = caps.format(S="FMUstate")
        files = "".join(f'<File name="{f}"/>' for f in c_files)
        head.append(f'<fmiModelDescription fmiVersion="2.0" {common} guid="{token}" '
                    f'numberOfEventIndicators="{n_ind}">')
        if me:
            head.append(f'  <ModelExchange modelIdentifier="{ident}" {caps} '
                        'canNotUseMemoryManagementFunctions="false" '
                        'completedIntegratorStepNotNeeded="false" '
                        'providesDirectionalDerivative="false">')
            head.append(f"    <SourceFiles>{files}</SourceFiles>")
            head.append("  </ModelExchange>")
        head.append(f'  <CoSimulation modelIdentifier="{ident}" {caps} '
                    'canNotUseMemoryManagementFunctions="false" '
                    'canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" '
                    'maxOutputDerivativeOrder="0" canRunAsynchronuously="false" '
                    'providesDirectionalDerivative="false">')
        head.append(f"    <SourceFiles>{files}</SourceFiles>")
        head.append("  </CoSimulation>")
    else:
        caps = caps.format(S="FMUState")
        head.append(f'<fmiModelDescription fmiVersion="3.0" {common} '
                    f'instantiationToken="{token}">')
        if me:
            head.append(f'  <ModelExchange modelIdentifier="{ident}" {caps} '
                        'providesDirectionalDerivatives="false" '
                        'providesAdjointDerivatives="false" '
                        'needsCompletedIntegratorStep="true" '
                        'providesEvaluateDiscreteStates="false"/>')
        head.append(f'  <CoSimulation modelIdentifier="{ident}" {caps} '
                    'providesDirectionalDerivatives="false" providesAdjointDerivatives="false" '
                    'canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" '
                    'providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" '
                    'canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" '
                    'providesEvaluateDiscreteStates="false"/>')
    body = _units_xml(vs) + _log_xml(spec)
    body.append('  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>')
    body.append("  <ModelVariables>")
    for v in vs:
        attrs = (f'name="{v["name"]}" valueReference="{v["vr"]}" '
                 f'description={quoteattr(v["description"])} causality="{v["causality"]}" '
                 f'variability="{v["variability"]}"')
        if v["causality"] in ("output",):
            attrs += f' initial="{v["initial"]}"'
        tattrs = ""
        if v.get("unit"):
            tattrs += f' unit="{v["unit"]}"'
        if v.get("display_unit"):
            tattrs += f' displayUnit="{v["display_unit"]}"'
        if "start" in v:
            tattrs += f' start="{_start_text(v)}"'
        if v.get("derivative"):
            st = by[v["derivative"]]
            tattrs += f' derivative="{st["index"] if version == "2.0" else st["vr"]}"'
        if version == "2.0":
            body.append(f"    <ScalarVariable {attrs}>")
            body.append(f'      <{v["type"]}{tattrs}/>')
            body.append("    </ScalarVariable>")
        else:
            t = "Boolean" if v["type"] == "Boolean" else "Float64"
            body.append(f"    <{t} {attrs}{tattrs}/>")
    body.append("  </ModelVariables>")
    outputs = [v for v in vs if v["causality"] == "output"]
    ders = [by[f"der({s})"] for s, _ in spec["states"] if not spec.get("discrete")]
    inputs = [v for v in vs if v["causality"] == "input"]
    # a state that is not an output (ker_full's spin) is an initial unknown all the same
    state_names = {s for s, _ in spec["states"]}
    initial = sorted([v for v in vs if v["causality"] in ("output", "calculatedParameter")
                      or (v["causality"] == "local" and v["name"] in state_names
                          and not spec.get("discrete"))]
                     + ders, key=lambda v: v["vr"])
    inds = [v for v in vs if v.get("indicator")]
    body.append("  <ModelStructure>")
    key = "index" if version == "2.0" else "vr"

    def deps(v) -> str:
        """The inputs an output depends on at the same instant: model.json's "depends"
        of the output ("inputs": all of them; a list: those), all of a block with
        "feedthrough"; an explicit empty list otherwise (a state depends on no input;
        without a list the standard's default would be "on all inputs")."""
        d = v.get("depends", "inputs" if spec.get("feedthrough") else [])
        names = [i["name"] for i in inputs] if d == "inputs" else d
        return " ".join(str(by[n][key]) for n in names)

    if version == "2.0":
        for group, items in (("Outputs", outputs), ("Derivatives", ders),
                             ("InitialUnknowns", initial)):
            if not items:
                continue
            body.append(f"    <{group}>")
            for v in items:
                dep = f' dependencies="{deps(v)}"' if group == "Outputs" else ""
                body.append(f'      <Unknown index="{v["index"]}"{dep}/>')
            body.append(f"    </{group}>")
    else:
        for tag, items in (("Output", outputs), ("ContinuousStateDerivative", ders),
                           ("InitialUnknown", initial), ("EventIndicator", inds)):
            for v in items:
                dep = f' dependencies="{deps(v)}"' if tag == "Output" else ""
                body.append(f'    <{tag} valueReference="{v["vr"]}"{dep}/>')
    body.append("  </ModelStructure>")
    body.append("</fmiModelDescription>")
    return "\n".join(head + body) + "\n"


def build_description(spec: dict, c_files: list[str]) -> str:
    files = "\n".join(f'      <SourceFile name="{f}"/>' for f in c_files)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
            f'  <BuildConfiguration modelIdentifier="{spec["model_identifier"]}">\n'
            '    <SourceFileSet language="C99" compilerOptions="-O2 -ffp-contract=off">\n'
            f"{files}\n    </SourceFileSet>\n"
            '    <Library name="m" external="true" description="the C maths library"/>\n'
            "  </BuildConfiguration>\n</fmiBuildDescription>\n")


# --- building ----------------------------------------------------------------------------

def _headers(version: str) -> list[str]:
    if version == "2.0":
        return ["fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"]
    return ["fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"]


def _wrapper(version: str) -> str:
    return "fmi2Functions.c" if version == "2.0" else "fmi3Functions.c"


CFLAGS = ["-shared", "-fPIC", "-O2", "-std=c99", "-ffp-contract=off", "-fvisibility=hidden",
          "-Wall", "-Wextra", "-Wno-unused-parameter"]


def source_hash(model: str, version: str, src: Path | None = None, cc: str | None = None) -> str:
    """Hash of everything an FMU is made from."""
    src = source_dir() if src is None else src
    h = hashlib.sha256()
    h.update(f"{GENERATOR}\0{model}\0{version}\0{platform_dir(version)}\0".encode())
    h.update(Path(__file__).read_bytes())
    files = sorted((src / "common").glob("*")) + sorted((src / model).glob("*"))
    hdr = fmi_header_dir()
    files += [hdr / f for f in _headers(version)]
    for f in files:
        if f.is_file() and f.suffix in (".c", ".h", ".json"):
            h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    h.update(_compiler_id(cc or compiler()).encode())
    h.update(" ".join(CFLAGS).encode())
    return h.hexdigest()


def _fmu_path(out_dir: Path, model: str, version: str, spec: dict) -> Path:
    return out_dir / f"fmi{version[0]}" / f"{spec['model_identifier']}.fmu"


def _build_one(model: str, version: str, out_dir: Path, src: Path, cc: str, digest: str) -> Path:
    spec = load_spec(model, src)
    token = "{" + str(uuid.UUID(hex=digest[:32])) + "}"
    target = _fmu_path(out_dir, model, version, spec)
    target.parent.mkdir(parents=True, exist_ok=True)
    c_files = ["fmu_core.c", _wrapper(version), "model.c", "variables.c"]
    with tempfile.TemporaryDirectory(dir=target.parent, prefix=".build-") as tmp:
        tmp = Path(tmp)
        srcs = tmp / "sources"
        srcs.mkdir()
        for f in ("model.h", "fmu_core.h", "fmu_core.c", _wrapper(version)):
            shutil.copy2(src / "common" / f, srcs / f)
        shutil.copy2(src / model / "model.c", srcs / "model.c")
        shutil.copy2(src / model / "model.json", srcs / "model.json")
        for f in _headers(version):
            shutil.copy2(fmi_header_dir() / f, srcs / f)
        (srcs / "variables.h").write_text(gen_header(spec, token))
        (srcs / "variables.c").write_text(gen_tables(spec))
        if version == "3.0":
            (srcs / "buildDescription.xml").write_text(build_description(spec, c_files))
        bindir = tmp / "binaries" / platform_dir(version)
        bindir.mkdir(parents=True)
        import fmpy
        lib = bindir / f"{spec['model_identifier']}{fmpy.sharedLibraryExtension}"
        cmd = [cc, *CFLAGS, "-I", str(srcs), *[str(srcs / f) for f in c_files], "-o", str(lib),
               "-lm"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            first = next((ln for ln in r.stderr.splitlines() if "error" in ln), r.stderr.strip())
            raise ConfigurationError("fmu-build", f"compiling {model} (FMI {version}) failed: "
                                     f"{first}", variable=model, expected="sources that compile")
        (tmp / "modelDescription.xml").write_text(model_description(spec, version, token,
                                                                    c_files))
        part = target.with_name(target.name + ".part")
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.write(tmp / "modelDescription.xml", "modelDescription.xml")
            zf.write(lib, f"binaries/{platform_dir(version)}/{lib.name}")
            for f in sorted(srcs.iterdir()):
                zf.write(f, f"sources/{f.name}")
        os.replace(part, target)
    target.with_name(target.name + ".sha256").write_text(digest + "\n")
    return target


def build(model: str, version: str = "2.0", out_dir: str | Path | None = None,
          force: bool = False, src: str | Path | None = None) -> BuiltFMU:
    """Build (or reuse the cached) FMU of ``model`` for FMI ``version``."""
    if version not in VERSIONS:
        raise ConfigurationError("fmu-build", f"FMI version {version!r}", variable="fmi_version",
                                 expected="one of: " + ", ".join(VERSIONS))
    out = Path(out_dir) if out_dir is not None else default_out_dir()
    src = Path(src) if src is not None else source_dir()
    spec = load_spec(model, src)
    cc = compiler()
    digest = source_hash(model, version, src, cc)
    target = _fmu_path(out, model, version, spec)
    stamp = target.with_name(target.name + ".sha256")

    def fresh():
        return (target.is_file() and stamp.is_file()
                and stamp.read_text().strip() == digest)

    if force or not fresh():
        with _lock(out):
            if force or not fresh():  # another process may have built it meanwhile
                _build_one(model, version, out, src, cc, digest)
    return BuiltFMU(model, version, target.resolve(), spec["model_identifier"],
                    spec_kinds(spec))


def build_all(out_dir: str | Path | None = None, force: bool = False) -> list[BuiltFMU]:
    """Every FMU of ``models/fmu``: the plants (both interfaces) and the discrete
    blocks (Co-Simulation), for FMI 2.0 and 3.0."""
    return [build(m, v, out_dir, force) for v in VERSIONS for m in MODELS + BLOCKS]


def equations(model: str, out_dir: Path) -> tuple[list[Path], list[str]]:
    """A model's C equations for a build other than its FMU (the compiled twins of the
    Python plants): its ``model.c`` and the compiler flags that find ``model.h`` and the
    ``variables.h`` its model.json generates (written into ``out_dir``, in a folder named
    by the hash of the headers: the include flag carries it into the build's own hash)."""
    spec = load_spec(model)
    header = gen_header(spec, f"{model}-equations")
    common = source_dir() / "common"
    digest = hashlib.sha256(header.encode() + (common / "model.h").read_bytes()).hexdigest()[:16]
    gen = Path(out_dir) / f"{model}-{digest}"
    if not (gen / "variables.h").is_file():
        gen.mkdir(parents=True, exist_ok=True)
        part = gen / f".variables.h.{os.getpid()}"
        part.write_text(header)
        os.replace(part, gen / "variables.h")
    return ([source_dir() / model / "model.c"],
            ["-I" + str(gen), "-I" + str(common)])


@functools.lru_cache(maxsize=None)
def value_references(model: str) -> dict[str, int]:
    """The value reference of each of a model's variables, by name."""
    return {v["name"]: v["vr"] for v in variables(load_spec(model))}
