"""Modules imported where they are first used (importlib's ``LazyLoader``).

python-control pulls in scipy.signal and matplotlib.pyplot on import: 2.6 s on the
2-core machine, paid before anything else by every process that imports the controller
designs, also those that only run plants (a compare-models worker on an open-loop
experiment, or the process that plans the runs). A lazy module is a module object whose
code runs at the first attribute read, so ``control.lqr(...)`` costs the import once,
where it is needed.
"""

from __future__ import annotations

import importlib.util
import sys
from types import ModuleType

__all__ = ["lazy"]


def lazy(name: str) -> ModuleType:
    """The module ``name``, loaded at its first attribute read (already imported: as it is).

    It is put in ``sys.modules`` at once, so any other import of ``name`` gets the same
    module and loads it by using it.
    """
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    if spec is None or spec.loader is None:
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    spec.loader = importlib.util.LazyLoader(spec.loader)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
