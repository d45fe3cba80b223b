"""A cache of compare-models' runs: a run is reused when everything it depends on is the
same -- the project's code (every source file of the package, the FMUs' C sources and
model descriptions among them), the versions of the libraries that compute it, the job
itself (scenario as data, model, settings, seed, mapping, stop time, base step, loop
solving, a replay's recorded motion) and the hash of a user's FMU file. A run's outcome
is kept, a simulation's own failure too (the ball leaving the plate is a result); a
failure that depends on the machine (a child process that died or did not answer, an
interruption) and refused input are not. A changed file anywhere in the package is a
new key.

The files live in ``$COSIM_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/ballplate-cosim/
runs`` (``~/.cache/ballplate-cosim/runs``): one pickle a run, written atomically; the
default suite keeps about 90 MB there. A scenario's files (its trajectories' CSV and its
figure) are kept too, under ``files/``, keyed by the code and the runs they are drawn
from (:class:`cosim.studies.cases.CachedFiles`), and copied from there when those are
the same. Delete the folder to empty it.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
import pickle
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["default_dir", "code_digest", "job_key", "digest", "kept", "Cached"]

#: the source files whose change changes a run
_SOURCES = (".py", ".c", ".h", ".json")
#: failures that depend on the machine, not on the run: never kept
_MACHINE = ("no answer from", "process died", "died on", "interrupted by the user")


def kept(case) -> bool:
    """Whether a case is kept: a run's own outcome, not refused input or the machine's
    failure."""
    if case.exit_code == 2:
        return False
    return case.error is None or not any(m in case.error for m in _MACHINE)


def default_dir() -> str:
    """Where the cache lives (see the module's docstring)."""
    if os.environ.get("COSIM_CACHE_DIR"):
        return os.environ["COSIM_CACHE_DIR"]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "ballplate-cosim", "runs")


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """sha256 of the package's source files (by path and content, in sorted order) and
    of the versions a summary's provenance records (Python's and the libraries')."""
    import cosim
    from cosim.core.artifacts import versions
    root = os.path.dirname(os.path.abspath(cosim.__file__))
    h = hashlib.sha256(repr(sorted(versions().items())).encode())
    files = []
    for d, dirs, names in os.walk(root, followlinks=True):
        dirs[:] = sorted(x for x in dirs if x != "__pycache__")
        files += [os.path.join(d, n) for n in names if n.endswith(_SOURCES)]
    for f in sorted(files):
        h.update(os.path.relpath(f, root).encode())
        with open(f, "rb") as fh:
            h.update(fh.read())
    return h.hexdigest()


def _feed(h, value) -> None:
    """Hash a job's field: arrays by their bytes, dataclasses and dicts field by field,
    a user's FMU file by its content."""
    if isinstance(value, np.ndarray):
        h.update(value.dtype.str.encode() + str(value.shape).encode() + value.tobytes())
    elif dataclasses.is_dataclass(value):
        h.update(type(value).__name__.encode())
        for f in dataclasses.fields(value):
            h.update(f.name.encode())
            _feed(h, getattr(value, f.name))
    elif isinstance(value, dict):
        for k in sorted(value, key=repr):
            h.update(repr(k).encode())
            _feed(h, value[k])
    elif isinstance(value, (list, tuple)):
        h.update(type(value).__name__.encode())
        for v in value:
            _feed(h, v)
    elif isinstance(value, str) and value.endswith(".fmu") and os.path.isfile(value):
        from cosim.core.artifacts import file_sha256
        h.update(b"fmu:" + file_sha256(value).encode())
    else:
        h.update(repr(value).encode())


def job_key(job) -> str:
    """The cache key of a job: everything its run depends on."""
    return digest(job)


def digest(value) -> str:
    """sha256 of the code (:func:`code_digest`) and ``value`` (arrays by their bytes,
    dataclasses and dicts field by field, a user's FMU file by its content)."""
    h = hashlib.sha256(code_digest().encode())
    _feed(h, value)
    return h.hexdigest()


@dataclass(frozen=True)
class Cached:
    """A job whose case is read from ``path`` when it is there, else run and, where it
    is :func:`kept`, written there."""
    job: Any
    path: str

    @classmethod
    def of(cls, job, folder: str) -> "Cached":
        return cls(job, os.path.join(folder, job_key(job)[:40] + ".pickle"))

    def __getattr__(self, name):  # the job's fields (the scheduler's cost reads them)
        if name.startswith("__") or name in ("job", "path"):  # pickling, unpickling
            raise AttributeError(name)
        return getattr(self.job, name)

    def run(self):
        try:
            with open(self.path, "rb") as fh:
                case = pickle.load(fh)
            return dataclasses.replace(case, cached=True)
        except (OSError, EOFError, pickle.UnpicklingError, AttributeError, TypeError):
            pass  # not there, or unreadable: run it
        case = self.job.run()
        if kept(case):
            os.makedirs(os.path.dirname(self.path), exist_ok=True)
            tmp = f"{self.path}.{os.getpid()}.tmp"
            with open(tmp, "wb") as fh:
                pickle.dump(case, fh, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, self.path)
        return case
