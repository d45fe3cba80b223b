"""The Exudyn plants' arithmetic between two solver steps, compiled (``rows.c`` beside
this module): the contact rows, the accelerations after a force jump, the ball relative
to the plate, and Ker's contact force (the ker-full FMU's own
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
import logging
from pathlib import Path

from cosim.core.cbuild import switched_on
from cosim.core.errors import ConfigurationError

__all__ = ["rows", "enabled"]

log = logging.getLogger("cosim.models.exudyn")


def enabled() -> bool:
    """Whether the compiled rows may be used (``COSIM_COMPILED_ROWS=0`` refuses them)."""
    return switched_on("COSIM_COMPILED_ROWS")


@functools.lru_cache(maxsize=None)
def _load():
    from cosim.core.cbuild import cache_dir, python_extension
    from cosim.models.fmu.build import equations
    here = Path(__file__).parent
    try:
        out_dir = cache_dir("exudyn", "COSIM_EXUDYN_DIR")
        sources, flags = equations("ker_full", out_dir)
        return python_extension("_rows", [here / "rows.c", *sources],
                                out_dir, ["-Wall", "-Wextra", *flags])
    except (ConfigurationError, OSError) as exc:
        log.info("the compiled contact rows are not available (%s): Python computes them", exc)
        return None


def rows():
    """The compiled module (``rows.c``), or None where it is refused or cannot be built."""
    return _load() if enabled() else None
