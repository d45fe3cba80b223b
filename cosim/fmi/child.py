"""The child process that runs FMUs for :class:`cosim.fmi.isolated.IsolatedFMU`.

Started as ``python -m cosim.fmi.child READ_FD WRITE_FD [CPU]`` (a plain subprocess, so
that it also works under a daemonic parent such as a Dask worker). It builds the same
in-process component the master would, and answers the messages of
:mod:`cosim.core.pipe` (:class:`~cosim.core.pipe.Op`) until it is told to terminate its
last FMU or its input pipe closes (the master's process has gone).

A child may run several FMUs of one system (:class:`cosim.fmi.isolated.ChildGroup`),
each in a slot: ``CHOOSE`` picks the slot the next messages are for, ``BATCH`` steps
several slots in one round trip.
"""

from __future__ import annotations

import os
import pickle
import struct
import sys

import fmpy  # noqa: F401  (imported before "ready", so start-up is not step time)
import scipy.integrate  # noqa: F401

from cosim.core.errors import CosimError, SimulationError
from cosim.core.pipe import Op, dump_error, pack, recv_exactly, send
from cosim.fmi.instance import FMUEnded

__all__ = ["serve", "Child"]

_BATCH = struct.Struct("<qI")   # tick, count
_MEMBER = struct.Struct("<Iq")  # slot, n


def _stepped(comp, tick: int, n: int) -> None:
    """``comp.do_step`` with a failure named as the master would name it."""
    try:
        comp.do_step(tick, n)
    except CosimError:
        raise
    except Exception as exc:
        raise SimulationError(comp.name, f"step failed: {exc}",
                              time=comp.t0 + tick * comp.h) from exc


def _named(exc: Exception, comp) -> CosimError:
    """``exc`` as the master names it: a CosimError as it is, anything else (a read of
    a variable that is not there, ...) a SimulationError of ``comp``."""
    if isinstance(exc, CosimError):
        return exc
    return SimulationError(comp.name if comp is not None else "fmu",
                           f"{type(exc).__name__}: {exc}")


class Child:
    """The FMUs of one child process and the answers to the master's messages."""

    def __init__(self, wfd: int):
        self.wfd = wfd
        self.comp = None        # the FMU the next message is for
        self.slots: dict = {}   # slot -> (component, struct of its inputs)
        self.step = self.out = None
        self.out_len = 0
        self.step_len = -1      # the length of a step message of ``comp``
        self.handlers = {Op.BATCH: self.batch, Op.CHOOSE: self.choose,
                         Op.SETUP: self.setup, Op.SETTLE: self.settle,
                         Op.EVALUATE: self.evaluate,
                         Op.EVENTS: self.events, Op.READ: self.read, Op.WRITE: self.write,
                         Op.TERMINATE: self.terminate, Op.NATIVE: self.native,
                         Op.STRETCH: self.stretch}
        self.engine = None      # the native loop over this process's FMUs

    def reply(self, op: bytes, payload: bytes = b"") -> None:
        send(self.wfd, pack(op, payload))

    def value(self, obj) -> None:
        self.reply(Op.VALUE, pickle.dumps(obj))

    def outputs(self) -> None:
        send(self.wfd, self.out.pack(self.out_len, Op.OUTPUTS, *self.comp.get_outputs()))

    # --- the operations (each returns True where the child is done) ------------------
    def do_step(self, data: bytes) -> None:
        """``STEP``: the hot path, fixed binary both ways."""
        comp = self.comp
        tick, n, *w = self.step.unpack_from(data, 5)
        comp.set_inputs(w)
        try:
            _stepped(comp, tick, n)
        except FMUEnded as exc:
            self.reply(Op.ENDED, pickle.dumps((exc.time, exc.message,
                                               list(comp.get_outputs()))))
            return
        self.outputs()

    def batch(self, data: bytes) -> None:
        """``BATCH``: the due FMUs of a group, each on its inputs; all outputs back."""
        tick, count = _BATCH.unpack_from(data, 5)
        at, ys = 5 + _BATCH.size, []
        for _ in range(count):
            slot, n = _MEMBER.unpack_from(data, at)
            c, ins = self.slots[slot]
            at += _MEMBER.size
            c.set_inputs(list(ins.unpack_from(data, at)))
            at += ins.size
            try:
                _stepped(c, tick, n)
            except FMUEnded as exc:
                ys += list(c.get_outputs())
                self.reply(Op.BATCH_ENDED, pickle.dumps((slot, exc.time, exc.message, ys)))
                return
            ys += c.get_outputs()
        send(self.wfd, struct.pack(f"<Ic{len(ys)}d", 1 + 8 * len(ys), Op.OUTPUTS, *ys))

    def choose(self, data: bytes) -> None:
        self.comp = self.slots[struct.unpack_from("<I", data, 5)[0]][0]
        self.value(None)

    def setup(self, data: bytes) -> None:
        cfg = pickle.loads(data[5:])
        comp = self.comp = cfg["cls"](cfg["path"], cfg["name"], **cfg["kw"])
        extra = cfg["extra"]
        comp.on_setup = lambda h: extra
        comp.t0 = cfg.get("t0", 0.0)
        comp.clock = cfg.get("clock")
        comp.setup(cfg["h"])
        self.slots[cfg.get("slot", 0)] = (comp, struct.Struct(f"<{len(comp.inputs)}d"))
        self.step = struct.Struct(f"<qq{len(comp.inputs)}d")
        self.step_len = 5 + self.step.size
        self.out = struct.Struct(f"<Ic{len(comp.outputs)}d")
        self.out_len = self.out.size - 4
        self.outputs()

    def settle(self, data: bytes) -> None:
        self.comp.set_inputs(pickle.loads(data[5:]))
        self.comp.settle()
        self.value(list(self.comp.get_outputs()))

    def evaluate(self, data: bytes) -> None:
        tick, w = pickle.loads(data[5:])
        self.comp.set_inputs(w)
        self.comp.evaluate(tick)
        self.value(list(self.comp.get_outputs()))

    def events(self, data: bytes) -> None:
        self.value(list(self.comp.events))

    def read(self, data: bytes) -> None:
        self.value(self.comp.read(pickle.loads(data[5:])))

    def write(self, data: bytes) -> None:
        name, value = pickle.loads(data[5:])
        self.comp.set_value(name, value)
        self.value(None)

    def native(self, data: bytes) -> None:
        """``NATIVE``: the native loop's tables over this process's FMUs (True), or
        False where one of them has no step in C."""
        import mmap
        from cosim.core.native_engine import Engine, page_size
        plan, slots, watch = pickle.loads(data[5:])
        comps = {i: self.slots[slot][0] for i, slot in slots.items()}
        native = {i: c.native() for i, c in comps.items()}
        if any(d is None for d in native.values()):
            self.value(False)
            return
        fd = os.open(watch, os.O_RDWR)
        self._page = mmap.mmap(fd, page_size(plan))
        os.close(fd)
        self.engine, self.engine_comps = Engine(plan, native, page=self._page), comps
        self.value(True)

    def stretch(self, data: bytes) -> None:
        """``STRETCH``: the native loop from a tick and phase to an end or an event; a
        failed call's outcome as this process's step of the FMU would have it."""
        import ctypes
        e = self.engine
        k, end, phase, v, pending = pickle.loads(data[5:])
        ctypes.memmove(e.v, v, len(v))
        for i, flag in pending.items():
            e.set_pending(i, flag)
        ev = e.run(k, end, phase)  # the rows are in the page the master reads
        e.L.nrows = 0
        fields = (ev.code, ev.tick, ev.phase, ev.comp, ev.status, ev.port)
        result = self.outcome(ev, self.engine_comps.get(ev.comp)) if ev.code else None
        self.value((fields, bytes(e.v), {i: e.pending(i) for i in pending}, result))

    def outcome(self, ev, c):
        """What this process's step of ``c`` (``STEP``, ``BATCH``) makes of the native
        loop's event ``ev``: ``("error", payload)``, ``("ended", time, message,
        outputs)`` or ``("outputs", outputs)``; None for an event that is no call's."""
        from cosim.core.native_engine import EVENTS
        e, what = self.engine, EVENTS.get(ev.code)
        if c is None or what in ("python", "rows"):
            return None
        entry = e.plan["comps"][ev.comp]
        y = e.v[entry["y"]:entry["y"] + entry["n_out"]]
        if what == "nonfinite":  # the master's step says so, as for its own outputs
            return ("outputs", y)
        function = e.functions[ev.port] if what in ("set", "get", "convert") else ""
        try:
            if what in ("set", "convert"):  # set before the step, outside it
                if what == "convert":  # the component's own conversion says what is wrong
                    c.set_inputs(e.v[entry["in"]:entry["y"]])
                c.native_failed("set", function, ev.status, ev.tick, entry["period"])
            c.do_step = lambda tick, n: c.native_failed(what, function, ev.status, tick, n)
            try:
                _stepped(c, ev.tick, entry["period"])
            finally:
                del c.do_step
        except FMUEnded as exc:
            return ("ended", exc.time, exc.message, list(c.get_outputs()))
        except Exception as exc:
            return ("error", dump_error(_named(exc, c)))
        return ("error", dump_error(SimulationError(c.name, f"{what} failed")))

    def terminate(self, data: bytes) -> bool:
        comp = self.comp
        if comp is not None:
            comp.terminate()
        for slot, (c, _) in list(self.slots.items()):
            if c is comp:
                del self.slots[slot]
        self.value(None)
        self.comp = None
        return not self.slots  # the last FMU of the process

    def fail(self, exc: Exception) -> None:
        """An error back to the master, named as the master would name it."""
        self.reply(Op.ERROR, dump_error(_named(exc, self.comp)))


def serve(rfd: int, wfd: int) -> None:
    """Answer the master's messages on ``rfd`` on ``wfd`` until done."""
    child = Child(wfd)
    child.value("ready")
    read, handlers = os.read, child.handlers
    while True:
        try:
            data = read(rfd, 1 << 16)
            if len(data) != child.step_len:  # not a whole step message: the general path
                data = recv_exactly(rfd, data)
        except (EOFError, OSError):
            break  # the master's process is gone
        op = data[4:5]
        try:
            if op == Op.STEP:
                child.do_step(data)
            elif handlers[op](data):
                break
        except Exception as exc:
            child.fail(exc)


def _die_with_parent() -> None:
    """Linux: be killed when the master's thread ends, so that an FMU stuck in a call
    does not outlive a master that was itself killed (its pipes cannot tell it then)."""
    try:
        import ctypes
        import signal
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


if __name__ == "__main__":
    _die_with_parent()
    if len(sys.argv) > 3 and int(sys.argv[3]) >= 0:
        try:  # the master's processor: the two take turns (see cosim.fmi.isolated)
            os.sched_setaffinity(0, {int(sys.argv[3])})
        except (AttributeError, OSError):
            pass
    serve(int(sys.argv[1]), int(sys.argv[2]))
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)  # no interpreter teardown: the master waits for this exit at terminate
