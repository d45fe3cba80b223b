"""The Exudyn plants' arithmetic between two solver steps, compiled (``rows.c`` beside
this module): the contact rows, the accelerations after a force jump, the ball relative
to the plate, and Ker's contact force (``ker_forces.c``: the ker-full FMU's own
``models/fmu/ker_full/model.c``, with the header its ``model.json`` generates).

It is a CPython extension built on first use by the system C compiler
(:mod:`cosim.core.cbuild`, cached under ``build/exudyn`` of the checkout or
``$COSIM_EXUDYN_DIR``). Its functions are the Python ones of ``kinematics.py`` and
``builder.py``, expression for expression, so a plant gives the same bits with it or
without it (``tests/unit/exudyn/test_rows.py``); where it cannot be built (no compiler,
no Python headers) or ``COSIM_COMPILED_ROWS=0`` is set, the Python runs. A float
operation in Python costs about a hundred instructions, and this arithmetic was a third
of a tick of the force-driven plant (``benchmarks/README.md``).
"""

from __future__ import annotations

import functools
import hashlib
import importlib.machinery
import importlib.util
import logging
import os
import sysconfig
from pathlib import Path

from cosim.core.errors import ConfigurationError

__all__ = ["rows", "enabled", "ker_parameters"]

log = logging.getLogger("cosim.models.exudyn")

#: the same bits as Python's float arithmetic: no contraction to fused multiply-adds, and
#: no sin/cos builtins (gcc fuses the sine and cosine of one angle into sincos)
FLAGS = ["-shared", "-fPIC", "-O2", "-ffp-contract=off", "-fno-builtin-sin",
         "-fno-builtin-cos", "-Wall", "-Wextra", "-Wno-missing-field-initializers"]


def enabled() -> bool:
    """Whether the compiled rows may be used (``COSIM_COMPILED_ROWS=0`` refuses them)."""
    return os.environ.get("COSIM_COMPILED_ROWS", "1") not in ("0", "no", "false", "off")


def _sources(out_dir: Path) -> tuple[list[Path], list[str]]:
    """The C files and the include flags: ker-full's variables.h generated into
    ``out_dir`` (named by its hash, which the flags carry into the library's hash with
    that of the FMU sources' shared header)."""
    from cosim.models.fmu import build
    here = Path(__file__).parent
    header = build.gen_header(build.load_spec("ker_full"), "exudyn-ker")
    common = build.source_dir() / "common"
    digest = hashlib.sha256(header.encode()
                            + (common / "model.h").read_bytes()).hexdigest()[:16]
    gen = out_dir / f"ker_full-{digest}"
    if not (gen / "variables.h").is_file():
        gen.mkdir(parents=True, exist_ok=True)
        part = gen / f".variables.h.{os.getpid()}"
        part.write_text(header)
        os.replace(part, gen / "variables.h")
    sources = [here / "rows.c", here / "ker_forces.c",
               build.source_dir() / "ker_full" / "model.c"]
    return sources, [f"-DKER_FULL_HEADERS={digest}", "-I" + str(gen), "-I" + str(common)]


@functools.lru_cache(maxsize=None)
def _load():
    from cosim.core.cbuild import cache_dir, shared_library
    include = sysconfig.get_paths()["include"]
    try:
        if not (Path(include) / "Python.h").is_file():
            raise ConfigurationError("exudyn-rows", "no Python headers", variable="include",
                                     expected=f"Python.h in {include}")
        out_dir = cache_dir("exudyn", "COSIM_EXUDYN_DIR")
        sources, flags = _sources(out_dir)
        path = shared_library("rows", sources, out_dir, [*FLAGS, *flags, "-I" + include])
        loader = importlib.machinery.ExtensionFileLoader("_rows", str(path))
        spec = importlib.util.spec_from_file_location("_rows", str(path), loader=loader)
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
    except (ConfigurationError, OSError, ImportError) as exc:
        log.info("the compiled contact rows are not available (%s): Python computes them", exc)
        return None
    return module


@functools.lru_cache(maxsize=None)
def _ker_full_refs() -> dict:
    from cosim.models.fmu import build
    return {v["name"]: v["vr"] for v in build.variables(build.load_spec("ker_full"))}


def ker_parameters(model) -> list:
    """The variables ``ker_forces`` reads, by the ker-full FMU's value references, from a
    :class:`~cosim.models.ker_full.KerFull` (the ball's own c, not the FMU's
    recomputation of it)."""
    refs = _ker_full_refs()
    p = [0.0] * len(refs)
    pl = model.plate
    for name, value in (("ball.m", model.ball.m), ("ball.r", model.ball.r), ("g", model.g),
                        ("c", model.ball.c), ("plate.J_px", pl.J_px), ("plate.J_py", pl.J_py),
                        ("plate.J_pz", model.J_pz), ("actuator.a1", pl.a1),
                        ("actuator.b1", pl.b1), ("actuator.a2", pl.a2),
                        ("actuator.b2", pl.b2)):
        p[refs[name]] = float(value)
    return p


def rows():
    """The compiled module (``rows.c``), or None where it is refused or cannot be built."""
    return _load() if enabled() else None
