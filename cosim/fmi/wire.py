"""The messages between the master's process and an FMU's child process (two pipes).

A message is a 4-byte little-endian length, one operation byte and a payload. The step,
the hot path, is fixed binary (tick, n, the inputs; the reply the outputs, as doubles);
the rest (set-up, errors, reads) is pickled. The two sides step in lock-step, one message
in flight at a time, and a waiting side blocks in the kernel (``poll``/``read``), so an
idle side burns no processor time.

Operations, master -> child: ``S`` set-up, ``D`` step, ``R`` read variables, ``W`` set a
variable, ``T`` terminate. Child -> master: ``O`` outputs, ``V`` a value (pickled),
``X`` the FMU ended the simulation, ``E`` an error (its fields, pickled).
"""

from __future__ import annotations

import os
import pickle
import struct

__all__ = ["HEAD", "send", "recv_exactly", "pack", "error_fields", "error_from_fields"]

HEAD = struct.Struct("<Ic")


def pack(op: bytes, payload: bytes = b"") -> bytes:
    return HEAD.pack(len(payload) + 1, op) + payload


def send(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def recv_exactly(fd: int, data: bytes, wait=None) -> bytes:
    """Complete a message of which ``data`` is the start (reading more if needed);
    ``wait()`` is called before each further read and raises if nothing comes."""
    while len(data) < 4 or len(data) < 4 + HEAD.unpack_from(data)[0]:
        if wait is not None:
            wait()
        more = os.read(fd, 1 << 16)
        if not more:
            raise EOFError
        data += more
    return data


def error_fields(exc) -> bytes:
    """A CosimError as pickled fields (exceptions with keyword-only arguments do not
    survive pickle's default protocol)."""
    return pickle.dumps({"cls": type(exc).__name__, "component": exc.component,
                         "detail": exc.detail, "variable": exc.variable, "time": exc.time,
                         "expected": exc.expected, "message": getattr(exc, "message", None),
                         "path": getattr(exc, "path", "")})


def error_from_fields(data: bytes):
    from cosim.core import errors
    from cosim.fmi.instance import FMUEnded
    d = pickle.loads(data)
    if d["cls"] == "FMUEnded":
        return FMUEnded(d["component"], d["message"], time=d["time"], path=d["path"])
    cls = getattr(errors, d["cls"], None)
    if not (isinstance(cls, type) and issubclass(cls, errors.CosimError)):
        cls = errors.SimulationError
    return cls(d["component"], d["detail"], variable=d["variable"], time=d["time"],
               expected=d["expected"])
