"""Hand-written SSP files for the tests: an SSD from a few parts, written as text (not by
the project's own exporter, so that the reader is checked against the standard's
format, not against its twin), and libcosim's run of one."""

from __future__ import annotations

import os
import shutil
import zipfile
from pathlib import Path

import numpy as np

REF = Path(__file__).resolve().parents[1].parent / "shared" / "reference-fmus"

NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
      'xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" '
      'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"')


def connector(name, kind, typ="Real", unit=None):
    u = f' unit="{unit}"' if unit else ""
    return f'<ssd:Connector name="{name}" kind="{kind}"><ssc:{typ}{u}/></ssd:Connector>'


def params(values: dict) -> str:
    """An inline ssv:ParameterSet of ``{name: value}`` (float Real, bool Boolean, int
    Integer)."""
    rows = []
    for k, v in values.items():
        t = ("Boolean" if isinstance(v, bool) else "Integer" if isinstance(v, int)
             else "Real")
        text = str(v).lower() if isinstance(v, bool) else repr(v)
        rows.append(f'<ssv:Parameter name="{k}"><ssv:{t} value="{text}"/></ssv:Parameter>')
    return (f'<ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>{"".join(rows)}'
            '</ssv:Parameters></ssv:ParameterSet>')


def component(name, source, connectors=(), inline=None, ssv=None, prefix=None, hint=None,
              ssm=None):
    binds = []
    if inline:
        binds.append(f'<ssd:ParameterBinding><ssd:ParameterValues>{params(inline)}'
                     '</ssd:ParameterValues></ssd:ParameterBinding>')
    if ssv:
        pre = f' prefix="{prefix}"' if prefix else ""
        mapping = f'<ssd:ParameterMapping source="{ssm}"/>' if ssm else ""
        binds.append(f'<ssd:ParameterBinding source="{ssv}"{pre}>{mapping}'
                     '</ssd:ParameterBinding>')
    ann = ""
    if hint:
        ann = ('<ssd:Annotations><ssc:Annotation type="com.opensimulationplatform">'
               f'<osp:StepSizeHint value="{hint}"/></ssc:Annotation></ssd:Annotations>')
    b = f'<ssd:ParameterBindings>{"".join(binds)}</ssd:ParameterBindings>' if binds else ""
    # the schema wants at least one Connector in a Connectors block
    c = f'<ssd:Connectors>{"".join(connectors)}</ssd:Connectors>' if connectors else ""
    return f'<ssd:Component name="{name}" source="{source}">{c}{b}{ann}</ssd:Component>'



def connection(a, b, factor=None, offset=None, extra="", system_start=False,
               system_end=False):
    """``a`` -> ``b`` as "element.connector" (split at the first dot), or a connector of
    the system itself (no dot, or ``system_start``/``system_end`` for a name with dots)."""
    ae, _, ac = ("", "", a) if system_start else a.partition(".")
    be, _, bc = ("", "", b) if system_end else b.partition(".")
    if not ac:
        ae, ac = "", ae
    if not bc:
        be, bc = "", be
    start = f'startElement="{ae}" startConnector="{ac}"' if ae else f'startConnector="{ac}"'
    end = f'endElement="{be}" endConnector="{bc}"' if be else f'endConnector="{bc}"'
    t = ""
    if factor is not None or offset is not None:
        t = (f'<ssc:LinearTransformation factor="{factor if factor is not None else 1.0}" '
             f'offset="{offset if offset is not None else 0.0}"/>')
    return f'<ssd:Connection {start} {end}>{t}{extra}</ssd:Connection>'


def system(name, elements, connections=(), connectors=(), bindings=""):
    c = f'<ssd:Connectors>{"".join(connectors)}</ssd:Connectors>' if connectors else ""
    conns = (f'<ssd:Connections>{"".join(connections)}</ssd:Connections>'
             if connections else "")
    return (f'<ssd:System name="{name}">{c}{bindings}<ssd:Elements>{"".join(elements)}'
            f'</ssd:Elements>{conns}</ssd:System>')


def ssd(top, stop=1.0, base_step=None, units="", start=0.0):
    ann = ""
    if base_step is not None:
        ann = ('<ssd:Annotations><ssc:Annotation type="com.opensimulationplatform">'
               f'<osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{base_step}"/>'
               '</osp:Algorithm></ssc:Annotation></ssd:Annotations>')
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription {NS} '
            f'name="test" version="1.0">{top}{units}'
            f'<ssd:DefaultExperiment startTime="{start}" stopTime="{stop}">{ann}'
            '</ssd:DefaultExperiment></ssd:SystemStructureDescription>')


def ssv_file(values: dict) -> str:
    body = params(values).replace('<ssv:ParameterSet version="1.0" name="p">', "")
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet version="1.0" '
            'name="p" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"'
            f'>{body}')


def ssm_file(entries) -> str:
    rows = []
    for src, dst, factor in entries:
        t = (f'<ssc:LinearTransformation factor="{factor}" offset="0"/>'
             if factor is not None else "")
        rows.append(f'<ssm:MappingEntry source="{src}" target="{dst}">{t}</ssm:MappingEntry>')
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<ssm:ParameterMapping version="1.0" '
            'xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" '
            'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">'
            f'{"".join(rows)}</ssm:ParameterMapping>')


def write(folder: Path, text: str, fmus=(), files=None) -> Path:
    """A folder with SystemStructure.ssd, the FMUs (copied by their base names) and the
    extra ``files`` ``{name: text}``; returns the SSD's path."""
    folder.mkdir(parents=True, exist_ok=True)
    for f in fmus:
        shutil.copy(f, folder / os.path.basename(f))
    for name, body in (files or {}).items():
        (folder / name).write_text(body)
    p = folder / "SystemStructure.ssd"
    p.write_text(text)
    return p


def archive(folder: Path, out: Path) -> Path:
    with zipfile.ZipFile(out, "w") as zf:
        for f in sorted(folder.iterdir()):
            zf.write(f, f.name)
    return out


def libcosim_run(ssd_folder, signals, steps: int):
    """libcosim's run of an SSD folder: ``{"comp.var": values after each of the
    ``steps`` steps}`` (its last-value observer, read after every step)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(ssd_folder))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    index = {i.name.decode(): i.index for i in ex.slave_infos()}
    vrs = {n: {v.name.decode(): v.reference for v in ex.slave_variables(i)}
           for n, i in index.items()}
    where = [(index[s.split(".", 1)[0]], vrs[s.split(".", 1)[0]][s.split(".", 1)[1]])
             for s in signals]
    rows = []
    for _ in range(steps):
        assert ex.step(1)
        rows.append([obs.last_real_values(i, [vr])[0] for i, vr in where])
    del ex
    a = np.array(rows)
    return {s: a[:, j] for j, s in enumerate(signals)}


def libcosim_usable() -> tuple[bool, str]:
    try:
        from libcosimpy.CosimExecution import CosimExecution  # noqa: F401
        return True, ""
    except Exception as exc:  # not installed, or its native library does not load
        return False, f"libcosimpy is not usable here ({type(exc).__name__}: {exc})"
