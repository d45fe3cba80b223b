"""Artifacts: the files every study writes, written one way.

:class:`Artifacts` writes into one folder: a run's record as CSV (:meth:`Artifacts.csv`),
JSON that other tools read -- strict, without NaN or Infinity (:func:`strict`: a value
that is not finite becomes ``null``) --, PNG figures, and ``summary.json`` with the
run's :func:`provenance`: the package versions, the commit of the checkout, the seeds,
the coupling and the SHA-256 of every FMU it ran. ``run``, ``simulate``,
``compare-models``, ``validity-map``, ``identify``, ``sweep`` and ``ssp run`` all write
through it, and each returns an :class:`Outcome`: its summary (a dict) that writes its
files with ``write(out_dir)`` (the command line calls it; a failed run's error carries
its outcome as ``exc.outcome``, so what was recorded is written too).
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import subprocess
import sys
from importlib import metadata

__all__ = ["Artifacts", "Outcome", "strict", "dumps", "write_json", "provenance",
           "versions", "commit", "file_sha256", "fmu_files", "PACKAGES"]

#: the distributions whose versions a summary records
PACKAGES = ("ballplate-cosim", "numpy", "scipy", "control", "fmpy", "exudyn", "dask",
            "distributed", "pyarrow", "matplotlib")


def strict(obj):
    """``obj`` as JSON can hold it: non-finite floats ``None``, numpy scalars and arrays
    Python numbers and lists, complex numbers ``[re, im]``, tuples lists, keys strings,
    paths strings."""
    if isinstance(obj, bool) or obj is None or isinstance(obj, (str, int)):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict(v) for v in obj]
    if isinstance(obj, complex):
        return [strict(obj.real), strict(obj.imag)]
    if hasattr(obj, "tolist"):  # a numpy scalar or array
        return strict(obj.tolist())
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return obj


def dumps(obj, indent: int | None = 2) -> str:
    """Strict JSON text of ``obj`` (:func:`strict`); refuses what JSON cannot hold."""
    return json.dumps(strict(obj), indent=indent, allow_nan=False)


def write_json(path, obj) -> str:
    """Write ``obj`` as strict JSON to ``path``; returns the path."""
    with open(path, "w") as fh:
        fh.write(dumps(obj))
        fh.write("\n")
    return str(path)


def file_sha256(path) -> str:
    """SHA-256 of a file (an FMU's identity in a summary), read in 1 MiB blocks."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def versions() -> dict:
    """Python's version and those of :data:`PACKAGES` (None where not installed)."""
    out = {"python": sys.version.split()[0]}
    for dist in PACKAGES:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


def commit() -> dict:
    """The project's git commit (None outside a git checkout) and whether tracked files
    differ from it."""
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        # this very file tracked there: not a copy in site-packages under some other checkout
        mine = subprocess.run(["git", "-C", here, "ls-files", "--error-unmatch", "--",
                               os.path.basename(__file__)], capture_output=True, timeout=10)
        head = subprocess.run(["git", "-C", here, "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10)
        if mine.returncode != 0 or head.returncode != 0:
            return {"commit": None, "dirty": None}
        dirty = subprocess.run(["git", "-C", here, "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=10)
        return {"commit": head.stdout.strip(),
                "dirty": bool(dirty.stdout.strip()) if dirty.returncode == 0 else None}
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}


def fmu_files(components) -> dict:
    """``{component name: FMU file}`` of the components that run an FMU (the
    ``path`` of an FMU component, :mod:`cosim.fmi`)."""
    out = {}
    for c in components:
        path = getattr(c, "path", None)
        if isinstance(path, str) and path.endswith(".fmu") and os.path.isfile(path):
            out[c.name] = path
    return out


def provenance(*, seeds=None, coupling=None, fmus=None) -> dict:
    """Where a result came from: the versions, the commit, the seeds, the coupling and
    ``fmus`` (name -> the path of each FMU file run, hashed here, or ``{"path",
    "sha256"}`` where the caller hashed it already)."""
    out = {"versions": versions(), **commit(), "seeds": seeds, "coupling": coupling,
           "fmus": {}}
    for name, path in (fmus or {}).items():
        out["fmus"][name] = dict(path) if isinstance(path, dict) else \
            {"path": str(path), "sha256": file_sha256(path)}
    return out


class Artifacts:
    """The files of one study in ``out_dir`` (made where missing); :attr:`written`
    lists what was written, in order."""

    def __init__(self, out_dir):
        self.out_dir = os.fspath(out_dir)
        os.makedirs(self.out_dir, exist_ok=True)
        self.written: list[str] = []

    def path(self, name: str) -> str:
        """``out_dir/name``, its folder made."""
        p = os.path.join(self.out_dir, name)
        os.makedirs(os.path.dirname(p), exist_ok=True)
        return p

    def _wrote(self, p: str) -> str:
        self.written.append(p)
        return p

    def csv(self, name: str, result) -> str:
        """A :class:`~cosim.core.result.Result` as CSV (time and every signal)."""
        p = self.path(name)
        result.to_csv(p)
        return self._wrote(p)

    def table(self, name: str, rows: list, columns=None) -> str:
        """Rows (dicts) as CSV, one column per key (``columns``: their order; default
        the first row's keys)."""
        p = self.path(name)
        columns = list(columns if columns is not None else (rows[0] if rows else []))
        with open(p, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=columns)
            w.writeheader()
            w.writerows(rows)
        return self._wrote(p)

    def json(self, name: str, obj) -> str:
        """``obj`` as strict JSON."""
        return self._wrote(write_json(self.path(name), obj))

    def figure(self, name: str, draw) -> str | None:
        """A PNG drawn by ``draw(path)`` (which saves it); None where it drew nothing."""
        p = self.path(name)
        draw(p)
        return self._wrote(p) if os.path.isfile(p) else None

    def summary(self, summary: dict, *, seeds=None, coupling=None, fmus=None,
                name: str = "summary.json") -> str:
        """``summary`` with its ``provenance`` (:func:`provenance`) as strict JSON."""
        return self.json(name, {**summary, "provenance": provenance(
            seeds=seeds, coupling=coupling, fmus=fmus)})


class Outcome(dict):
    """What a study returns: its summary (this dict, as ``summary.json`` holds it) and
    the files it writes, with their provenance, on :meth:`write`.

    Parameters
    ----------
    summary : dict
        The summary.
    files : sequence of callable, optional
        Each ``files[i](artifacts)`` writes some of the study's files through an
        :class:`Artifacts` (a record as CSV, a figure, ...).
    seeds, coupling, fmus
        The :func:`provenance` of the summary.
    data : object, optional
        What the study computed beyond the summary (a run's
        :class:`~cosim.core.result.Result`), for Python callers.
    """

    def __init__(self, summary: dict, files=(), *, seeds=None, coupling=None, fmus=None,
                 data=None):
        super().__init__(summary)
        self.files = list(files)
        self.data = data
        self._provenance = {"seeds": seeds, "coupling": coupling, "fmus": fmus}

    def finish(self, out_dir=None, error: BaseException | None = None) -> "Outcome":
        """The end of a study: written into ``out_dir`` where it is given; ``error``
        (the run's failure) raised carrying this outcome as ``error.outcome``, where
        there is one; else this outcome returned."""
        if out_dir is not None:
            self.write(out_dir)
        if error is not None:
            error.outcome = self
            raise error
        return self

    def write(self, out_dir) -> list[str]:
        """Write the files and ``summary.json`` into ``out_dir``; returns their paths."""
        art = Artifacts(out_dir)
        for write in self.files:
            write(art)
        art.summary(dict(self), **self._provenance)
        return art.written
