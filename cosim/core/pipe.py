"""The one pipe to a child process: framing, operation codes, and errors that cross it.

Two kinds of children speak it: an FMU's (:mod:`cosim.fmi.child`, for
:class:`cosim.fmi.isolated.IsolatedFMU`) and a study's crash isolation
(:class:`cosim.studies.engine.Isolator`). A message is a 4-byte little-endian length
(of what follows it), one operation byte (:class:`Op`) and a payload. A hot path may
pack its payload as fixed binary (an FMU's step: tick, n and the inputs as doubles; the
reply its outputs); the rest is pickled. The two sides take turns, one message in
flight at a time, and a waiting side blocks in the kernel (``poll``/``read``), so an
idle side burns no processor time.

An error crosses as itself, pickled (:func:`dump_error`, :func:`load_error`): every
:class:`~cosim.core.errors.CosimError` pickles with its component, variable, time,
expectation and message; another exception that does not pickle arrives as a
:class:`RemoteError` with its type's name and text.
"""

from __future__ import annotations

import os
import pickle
import struct

from cosim.core.errors import SimulationError

__all__ = ["Op", "HEAD", "pack", "send", "recv_exactly", "write_message", "read_message",
           "dump_error", "load_error", "portable", "restore", "RemoteError"]

#: the head of every message: the length of the operation byte and the payload, the
#: operation byte
HEAD = struct.Struct("<Ic")


class Op:
    """The operation bytes. Master -> an FMU's child: ``SETUP`` (pickled configuration;
    answered by ``OUTPUTS``), ``STEP`` (tick, n, inputs; answered by ``OUTPUTS`` or
    ``ENDED``), ``BATCH`` (a step of several FMUs of one child: tick, count, then per FMU
    slot, n and inputs; answered by ``OUTPUTS`` of all or ``BATCH_ENDED``), ``CHOOSE``
    (the slot the next messages are for), ``SETTLE`` (inputs, outputs again before the
    first step), ``EVALUATE`` (tick and inputs, the outputs for them without a step: an
    algebraic loop's iteration), ``EVENTS`` (the events so far), ``READ`` and ``WRITE`` (variables),
    ``TERMINATE``, ``NATIVE`` and ``STRETCH`` (the native loop's, below). Child -> master: ``OUTPUTS`` (doubles), ``VALUE`` (pickled), ``ENDED``
    (the FMU ended the simulation: time, message, outputs), ``BATCH_ENDED`` (slot, time,
    message, outputs so far), ``ERROR`` (:func:`dump_error`). A study's isolation:
    ``CALL`` (a pickled function and its arguments) and ``ANSWER`` (pickled ``(ok,
    value)``)."""

    SETUP = b"S"
    STEP = b"D"
    BATCH = b"G"
    CHOOSE = b"C"
    SETTLE = b"P"
    EVALUATE = b"U"
    EVENTS = b"L"
    READ = b"R"
    WRITE = b"W"
    TERMINATE = b"T"
    OUTPUTS = b"O"
    VALUE = b"V"
    ENDED = b"X"
    BATCH_ENDED = b"Y"
    ERROR = b"E"
    CALL = b"Q"
    ANSWER = b"A"
    #: the native tick loop in the child (cosim.core.native): its tables (pickled;
    #: answered by a pickled True or False) and a stretch (pickled tick, end, phase, the
    #: value table and the plants' pending flags; answered by ``VALUE``: the event, the
    #: value table, the flags, the rows and, for a failed call, its outcome)
    NATIVE = b"N"
    STRETCH = b"Z"


def pack(op: bytes, payload: bytes = b"") -> bytes:
    """One message: head and payload."""
    return HEAD.pack(len(payload) + 1, op) + payload


# --- on file descriptors (an FMU's child: its hot path reads and writes them raw) --------
def send(fd: int, data: bytes) -> None:
    """Write all of ``data`` to ``fd``."""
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


# --- on buffered streams (a study's child: its stdin and stdout) ------------------------
def write_message(stream, op: bytes, payload: bytes) -> None:
    """Write one message to a buffered binary stream and flush it."""
    stream.write(pack(op, payload))
    stream.flush()


def read_message(stream) -> tuple[bytes, bytes] | None:
    """``(op, payload)`` of the next message on a buffered binary stream; None where
    the stream ends first (the other side closed it or died)."""
    head = stream.read(HEAD.size)
    if len(head) < HEAD.size:
        return None
    n, op = HEAD.unpack(head)
    payload = stream.read(n - 1)
    return (op, payload) if len(payload) == n - 1 else None


# --- errors -----------------------------------------------------------------------------
class RemoteError(SimulationError):
    """An exception of the other side that could not cross as itself: its type's name
    and text."""


def portable(exc: BaseException):
    """``exc`` in a form that unpickles on the other side: itself where it pickles and
    unpickles, else its type's name and text."""
    try:
        pickle.loads(pickle.dumps(exc))
        return ("exc", exc)
    except Exception:
        return ("text", type(exc).__name__, str(exc))


def restore(packed) -> BaseException:
    """The exception :func:`portable` packed."""
    if packed[0] == "exc":
        return packed[1]
    return RemoteError("worker", f"{packed[1]}: {packed[2]}")


def dump_error(exc: BaseException) -> bytes:
    """``exc`` as the payload of an ``ERROR`` message."""
    return pickle.dumps(portable(exc))


def load_error(payload: bytes) -> BaseException:
    """The exception of an ``ERROR`` message."""
    return restore(pickle.loads(payload))
