"""C built on first use: the system compiler, a cache folder, a lock.

The FMUs of ``cosim.models.fmu.build``, the native tick loop
(:mod:`cosim.core.native`) and the compiled twins of the plants' Python arithmetic
(:func:`python_extension`: ``models/compiled.py``, ``models/exudyn/compiled.py``)
are compiled by the system C compiler (``$CC``, else ``cc``,
``gcc`` or ``clang``) when first needed, into a cache keyed by the hash of what they are
made from, under a lock so that parallel workers build once.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from cosim.core.errors import ConfigurationError

__all__ = ["compiler", "compiler_id", "lock", "shared_library", "python_extension",
           "cache_dir", "switched_on", "SHARED_EXTENSION"]

#: the extension of a shared library on this platform
SHARED_EXTENSION = {"win32": ".dll", "darwin": ".dylib"}.get(sys.platform, ".so")


def cache_dir(name: str, env: str) -> Path:
    """Where built ``name`` artefacts live: ``$env`` if set, else ``build/NAME`` of the
    checkout this package runs from, else ``$XDG_CACHE_HOME/ballplate-cosim/NAME``."""
    if os.environ.get(env):
        return Path(os.environ[env])
    root = Path(__file__).resolve().parents[2]
    if (root / "pyproject.toml").is_file() and (root / "cosim").is_dir():
        return root / "build" / name
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ballplate-cosim" / name


def switched_on(env: str) -> bool:
    """Whether the compiled path that ``$env`` switches may run: unless it is 0, no,
    false or off (``COSIM_NATIVE``, ``COSIM_COMPILED_RK4``, ``COSIM_COMPILED_ROWS``)."""
    return os.environ.get(env, "1") not in ("0", "no", "false", "off")


def compiler() -> str:
    """The C compiler: ``$CC``, else the first of cc, gcc and clang on PATH."""
    cc = os.environ.get("CC")
    cands = [cc] if cc else ["cc", "gcc", "clang"]
    for c in cands:
        path = shutil.which(c)
        if path:
            return path
    raise ConfigurationError("fmu-build", "no C compiler found", variable="CC",
                             expected="cc or gcc on PATH, or $CC naming one")


@functools.lru_cache(maxsize=None)
def compiler_id(cc: str) -> str:
    """The first line of the compiler's ``--version`` (part of every build's hash)."""
    try:
        r = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30)
        return r.stdout.splitlines()[0] if r.stdout else cc
    except (OSError, subprocess.SubprocessError):
        return cc


@contextlib.contextmanager
def lock(out_dir: Path):
    """An exclusive lock on ``out_dir`` (made if missing) over a block."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / ".build.lock", "w") as fh:
        try:
            import fcntl
            fcntl.flock(fh, fcntl.LOCK_EX)
        except ImportError:  # not POSIX: no lock
            pass
        yield


def shared_library(name: str, sources: list[Path], out_dir: Path, flags: list[str],
                   headers: tuple = ()) -> Path:
    """``out_dir/name-HASH.so`` compiled from ``sources`` with ``flags`` (reused while the
    sources, the ``headers`` they include, the flags and the compiler are the same);
    ConfigurationError if it does not compile."""
    cc = compiler()
    h = hashlib.sha256()
    for f in (*sources, *headers):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    h.update((compiler_id(cc) + "\0" + " ".join(flags)).encode())
    target = out_dir / f"{name}-{h.hexdigest()[:16]}{SHARED_EXTENSION}"
    if target.is_file():
        return target
    with lock(out_dir):
        if target.is_file():  # another process built it meanwhile
            return target
        fd, part = tempfile.mkstemp(dir=out_dir, prefix=f".{name}-", suffix=SHARED_EXTENSION)
        os.close(fd)
        try:
            r = subprocess.run([cc, *flags, *map(str, sources), "-o", part, "-lm"],
                               capture_output=True, text=True)
            if r.returncode != 0:
                first = next((ln for ln in r.stderr.splitlines() if "error" in ln),
                             r.stderr.strip())
                raise ConfigurationError(name, f"compiling {name} failed: {first}",
                                         variable=name, expected="sources that compile")
            os.replace(part, target)
        finally:
            if os.path.exists(part):
                os.unlink(part)
    return target


#: the same bits as Python's float arithmetic: no contraction to fused multiply-adds, and
#: no sin/cos builtins (gcc fuses the sine and cosine of one angle into one sincos call)
PYTHON_FLOAT_FLAGS = ["-O2", "-ffp-contract=off", "-fno-builtin-sin", "-fno-builtin-cos"]


def python_extension(name: str, sources: list[Path], out_dir: Path, flags: list[str]):
    """The CPython extension module ``name`` (its ``PyInit_<name>``) compiled from
    ``sources`` with ``flags`` and :data:`PYTHON_FLOAT_FLAGS` against this interpreter's
    headers and ``pyfloats.h`` beside this module (:func:`shared_library`: reused while they are the same), imported; a
    ConfigurationError where it cannot be (no compiler, no Python headers, an error)."""
    import importlib.machinery
    import importlib.util
    import sysconfig
    include = sysconfig.get_paths()["include"]
    if not (Path(include) / "Python.h").is_file():
        raise ConfigurationError(name, "no Python headers", variable="include",
                                 expected=f"Python.h in {include}")
    here = Path(__file__).parent   # pyfloats.h, the floats in and out
    path = shared_library(name, sources, out_dir,
                          ["-shared", "-fPIC", *PYTHON_FLOAT_FLAGS, *flags, "-I" + include,
                           "-I" + str(here)], headers=(here / "pyfloats.h",))
    loader = importlib.machinery.ExtensionFileLoader(name, str(path))
    spec = importlib.util.spec_from_file_location(name, str(path), loader=loader)
    module = importlib.util.module_from_spec(spec)
    try:
        loader.exec_module(module)
    except ImportError as exc:
        raise ConfigurationError(name, f"loading {name} failed: {exc}", variable=name,
                                 expected="an extension this interpreter loads") from exc
    return module
