"""An FMU in a child process, behind the same component protocol.

Third-party FMUs crash, hang and lie; in a child process a crash or a hang ends the run
with a SimulationError instead of ending the master's process. The master needs no
change: :class:`IsolatedFMU` is a component whose ``do_step`` sends the inputs and the
step to the child and waits for the outputs (one round trip per step, over two pipes,
see :mod:`cosim.core.pipe`; ``set_inputs`` and ``get_outputs`` stay local).

- the child dies (a signal, abort, exit) during a call: "the FMU process died with
  signal SIGSEGV during fmi2DoStep at t = ... s (FILE)", with the time of the step that
  failed; what the observers recorded up to the last completed step is kept;
- a call gets no answer within ``step_timeout`` seconds of wall time: "no answer from
  fmi2DoStep at t = ... s after 10 s (FILE)"; the child is killed.

Both hold for the set-up (instantiation, initialisation) too, at t = 0: the FMU failed,
not the user's input. Everything that is known from the file alone (ports, settings,
feedthrough) is checked here, in the master's process, before any child starts.

Transport: two pipes, lock-step, a blocking ``poll`` with the step timeout (no spinning).
Pipes and semaphores both need a wake-up of the other process per hand-over; what costs
is a wake-up across processors (tens of microseconds on a loaded machine), so while an
isolated FMU is set up the master's thread and its children share one processor
(:data:`PIN_TO_ONE_PROCESSOR`). ``benchmarks/performance/bench_isolation.py`` measures
the cost per step. The child is started with :mod:`subprocess`, not multiprocessing, so a
daemonic parent (a Dask worker) can isolate too.
"""

from __future__ import annotations

import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import time
import weakref
from pathlib import Path

from cosim.core.component import Component
from cosim.core.errors import SimulationError
from cosim.core.pipe import HEAD, Op, load_error, pack, recv_exactly, send
from cosim.fmi.instance import end_of_simulation

__all__ = ["IsolatedFMU", "ChildGroup"]

#: the outputs' operation byte as a number: the step compares it without a slice
_OUTPUTS = Op.OUTPUTS[0]

#: seconds allowed for the child's interpreter to start and import fmpy (not step time)
START_TIMEOUT = 60.0


def _current_cpu() -> int:
    """The processor this process runs on (Linux), else -1.

    Master and child run in lock-step, never at the same time; on one processor the
    hand-over is a direct switch, while across two each wake-up waits for the other
    processor (measured: 13 us a step against 50-100 us on a loaded two-core machine).
    """
    try:
        with open("/proc/self/stat") as fh:
            return int(fh.read().rsplit(")", 1)[1].split()[36])
    except (OSError, ValueError, IndexError):
        return -1


#: pin the master's thread and the children to one processor while an isolated FMU is set
#: up (see :func:`_pin_master`); threads started meanwhile inherit the pin, so a master
#: that also runs multi-threaded components may set this to False (and pay the wake-ups)
PIN_TO_ONE_PROCESSOR = True
_PIN = {"count": 0, "saved": None}


def _pin_master() -> int:
    """Pin the master's thread to the processor it runs on, for as long as an isolated
    FMU is set up (counted), so that master and children share one; the processor, or -1."""
    cpu = _current_cpu()
    if cpu < 0 or not PIN_TO_ONE_PROCESSOR or not hasattr(os, "sched_setaffinity"):
        return -1
    if _PIN["count"] == 0:
        try:
            _PIN["saved"] = os.sched_getaffinity(0)
            os.sched_setaffinity(0, {cpu})
        except OSError:
            return -1
    else:
        cpu = next(iter(os.sched_getaffinity(0)))
    _PIN["count"] += 1
    return cpu


def _unpin_master() -> None:
    if _PIN["count"] == 0:
        return
    _PIN["count"] -= 1
    if _PIN["count"] == 0 and _PIN["saved"] is not None:
        try:
            os.sched_setaffinity(0, _PIN["saved"])
        except OSError:
            pass
        _PIN["saved"] = None


def _reap(proc, fds):
    """Kill and wait for a child whose component was never terminated."""
    for fd in fds:
        try:
            os.close(fd)
        except OSError:
            pass
    if proc.poll() is None:
        proc.kill()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass


class IsolatedFMU(Component):
    """The in-process component ``local`` (built, not set up), run in a child process.

    Parameters
    ----------
    local : FMUInstance
        A :class:`~cosim.fmi.cosim_slave.CoSimulationFMU` or
        :class:`~cosim.fmi.model_exchange.ModelExchangeFMU`; its ports, feedthrough and
        start inputs are this component's; the child builds the same one.
    kw : dict
        The keywords ``local`` was made with (the child makes its own from them).
    step_timeout : float
        Seconds of wall time a call may take before the child is killed.
    """

    def __init__(self, local, kw: dict, step_timeout: float = 10.0, group=None):
        self.group = group
        self.slot = group.join(self) if group is not None else 0
        self._ended_at = None  # a grouped FMU's end, found in another's batch
        self.local = local
        self.name, self.path, self.file = local.name, local.path, local.file
        self.kind = local.kind
        self.inputs, self.outputs = local.inputs, local.outputs
        self.feedthrough = local.feedthrough
        self.feedthrough_outputs = local.feedthrough_outputs
        self.ports = local.ports
        self.w = list(local.w)
        self._y = list(local.get_outputs())
        self._kw = kw
        self.step_timeout = float(step_timeout)
        self.on_setup = None
        self.on_terminate = None
        self._proc = None
        self._pinned = False
        self._step_fn = self.file.standard.step_function
        if self.kind != "CoSimulation":
            self._step_fn = "the Model Exchange integration"

    @classmethod
    def gather(cls, members: list, periods: dict) -> None:
        """One child process for the isolated FMUs of a run that were given no group
        (the FMUs of a user's system, added one by one), so that the native tick loop
        can run there over all of them (:mod:`cosim.core.native`). Each still steps in a
        round trip of its own where Python steps the run (``ChildGroup(gathered=True)``):
        a crash, a hang or an error is named by its FMU as in a process of its own. Not
        gathered: what :attr:`may_gather` refuses (``fmu(..., group=ChildGroup())`` keeps
        an FMU apart). A group is kept for the next runs, joined by FMUs added since."""
        free = [m for m in members if m.group is None and m.may_gather]
        gathered = [m.group for m in members if m.group is not None and m.group.gathered]
        if not free or (len(free) < 2 and not gathered):
            return
        group = gathered[0] if gathered else ChildGroup(gathered=True)
        for m in free:
            m.group, m.slot = group, group.join(m)
        for m in group.members:
            group.set_period(m.name, periods.get(m.name, 1))

    @property
    def may_gather(self) -> bool:
        """Whether :meth:`gather` may put (or has put) this FMU in a child with others:
        no group of its own, no ``canBeInstantiatedOnlyOncePerProcess``."""
        return ((self.group is None or self.group.gathered)
                and not self.file.once_per_process(self.kind))

    # --- the child ---------------------------------------------------------------------
    def _start_child(self) -> None:
        r_child, w_parent = os.pipe()
        r_parent, w_child = os.pipe()
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[2])  # the folder cosim is importable from
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"]
                                    if env.get("PYTHONPATH") else "")
        cpu = _pin_master()
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "cosim.fmi.child", str(r_child), str(w_child),
                 str(cpu)],
                pass_fds=(r_child, w_child), stdin=subprocess.DEVNULL, env=env)
        except OSError as exc:
            if cpu >= 0:
                _unpin_master()
            for fd in (r_parent, w_parent):
                os.close(fd)
            raise SimulationError(self.name, f"cannot start the FMU process: {exc}",
                                  time=0.0, expected="a Python that can run cosim") from None
        finally:
            os.close(r_child)
            os.close(w_child)
        self._pinned = cpu >= 0
        self._rfd, self._wfd = r_parent, w_parent
        self._poll = select.poll()
        self._poll.register(r_parent, select.POLLIN)
        self._finalizer = weakref.finalize(self, _reap, self._proc, (r_parent, w_parent))

    def _wait(self, timeout: float, what: str, t: float):
        def wait():
            if not self._poll.poll(timeout * 1000.0):
                self._kill()
                raise SimulationError(self.name, f"no answer from {what} at t = {t:g} s "
                                      f"after {timeout:g} s ({self.path}); the FMU process "
                                      "was killed", time=t, expected="an FMU that answers")
        return wait

    def _died(self, what: str, t: float):
        try:
            rc = self._proc.wait(timeout=5)
        except subprocess.TimeoutExpired:  # the pipe closed but the process lingers
            self._kill()
            rc = self._proc.returncode
        if rc is not None and rc < 0:
            try:
                how = f"signal {signal.Signals(-rc).name}"
            except ValueError:
                how = f"signal {-rc}"
        else:
            how = f"exit status {rc}"
        self._close()
        return SimulationError(self.name, f"the FMU process died with {how} during {what} "
                               f"at t = {t:g} s ({self.path})", time=t,
                               expected="an FMU that does not crash")

    def _call(self, message: bytes, what: str, t: float, timeout: float | None = None):
        """Send one message, wait for the reply: (op, payload)."""
        if self._proc is None:
            raise SimulationError(self.name, f"{what} after the FMU process ended", time=t)
        wait = self._wait(self.step_timeout if timeout is None else timeout, what, t)
        try:
            if message:
                send(self._wfd, message)
            wait()
            data = recv_exactly(self._rfd, os.read(self._rfd, 1 << 16), wait)
        except (EOFError, BrokenPipeError, ConnectionResetError):
            raise self._died(what, t) from None
        return data[4:5], data[5:]

    def _answer(self, op, body, t: float):
        if op == Op.ERROR:
            raise load_error(body)
        if op == Op.ENDED:
            t_end, message, y = pickle.loads(body)
            self._y = y
            end_of_simulation(self, t_end, message)
        return body

    def _kill(self) -> None:
        if self._proc is not None and self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()
        self._close()

    def _close(self) -> None:
        if self._proc is not None:
            self._finalizer()
            self._proc = None
            if self._pinned:
                self._pinned = False
                _unpin_master()

    # --- the protocol ------------------------------------------------------------------
    def setup(self, h: float) -> None:
        if self._proc is not None:  # a second run: a fresh child
            self.terminate()
        self.events = []
        self.h = h
        self.w = list(self.local.w)
        host = self.group.host() if self.group is not None else None
        if host is None:
            self._start_child()
            op, body = self._call(b"", "the start of the FMU process", 0.0, START_TIMEOUT)
            if self.group is not None:
                self.group.hosted_by(self)
        else:  # the process of the system's other FMUs
            self._share(host)
        extra = dict(self.on_setup(h)) if self.on_setup is not None else {}
        # the flag as the master has set it for this run (the jacobi coupling clears it)
        kw = {**self._kw, "feedthrough": self.feedthrough}
        cfg = {"cls": type(self.local), "path": self.path, "name": self.name, "kw": kw,
               "h": h, "extra": extra, "t0": self.t0, "slot": self.slot,
               "clock": self.clock}
        if self.group is not None:
            self.group._joined(self)
        init = self.file.standard.instantiate_function(self.kind != "CoSimulation")
        op, body = self._call(pack(Op.SETUP, pickle.dumps(cfg)),
                              f"set-up ({init}, initialisation)", 0.0)
        try:
            self._answer(op, body, 0.0)
        except Exception:
            self._kill()
            raise
        self._head = struct.Struct(f"<Icqq{len(self.inputs)}d")
        self._len = self._head.size - 4
        self._out = struct.Struct(f"<{len(self.outputs)}d")
        self._reply_len = 5 + self._out.size
        self._timeout_ms = self.step_timeout * 1000.0
        self._y = list(self._out.unpack(body))

    def set_inputs(self, values) -> None:
        self.w = values

    def _share(self, host: "IsolatedFMU") -> None:
        """Use ``host``'s child process (one process for the FMUs of a group)."""
        self._proc, self._rfd, self._wfd, self._poll = (host._proc, host._rfd, host._wfd,
                                                        host._poll)
        self._pinned = False
        self._finalizer = host._finalizer

    def _choose(self) -> None:
        """A message for a grouped FMU's slot follows (not for the step: it names it)."""
        if self.group is not None:
            op, body = self._call(pack(Op.CHOOSE, struct.pack("<I", self.slot)),
                                  "a choice of FMU", 0.0)
            self._answer(op, body, 0.0)

    def do_step(self, tick: int, n: int) -> None:
        if self.group is not None:
            self.group.step(self, tick, n)
            return
        data = self._exchange(self._head.pack(self._len, Op.STEP, tick, n, *self.w), tick)
        if len(data) == self._reply_len and data[4] == _OUTPUTS:
            self._y = list(self._out.unpack_from(data, 5))
            return
        self._answer(data[4:5], data[5:], self.t0 + tick * self.h)

    def _exchange(self, msg: bytes, tick: int) -> bytes:
        """A step's round trip, the hot path: one write, one poll (the timeout), one
        read; the whole reply (a long one read on in parts)."""
        try:
            os.write(self._wfd, msg)
            ready = self._poll.poll(self._timeout_ms)
            data = os.read(self._rfd, 1 << 16) if ready else b""
        except (BrokenPipeError, ConnectionResetError):
            raise self._died(self._step_fn, self.t0 + tick * self.h) from None
        if len(data) >= 5 and len(data) >= 4 + HEAD.unpack_from(data)[0]:
            return data
        t = self.t0 + tick * self.h
        if not ready:
            self._wait(self.step_timeout, self._step_fn, t)()  # raises: no answer
        if not data:
            raise self._died(self._step_fn, t)
        try:
            return recv_exactly(self._rfd, data, self._wait(self.step_timeout,
                                                                 self._step_fn, t))
        except (EOFError, BrokenPipeError, ConnectionResetError):
            raise self._died(self._step_fn, t) from None

    def get_outputs(self):
        return self._y

    # --- the native tick loop in the child (cosim.core.native.RemoteEngine) ------------
    def native(self):
        """The step in C in the child: a Co-Simulation FMU's, run there over all the
        FMUs of its process (its group's)."""
        from cosim.core.component import Remote
        if self.kind != "CoSimulation" or self._proc is None:
            return None
        host = self.group.owner if self.group is not None else self
        return Remote(host=host, slot=self.slot)

    def native_outputs(self, y: list) -> None:
        self._y = y

    def native_replay(self, outcome) -> None:
        """The outcome of a call that failed in the child's native loop, as this
        component's step: the child's error raised, its end of the simulation, or the
        outputs it read."""
        if outcome[0] == "error":
            raise load_error(outcome[1])
        if outcome[0] == "ended":
            _, t, message, self._y = outcome
            end_of_simulation(self, t, message)
        self._y = outcome[1]

    def native_call(self, payload) -> bool:
        """The native loop's tables to the child (``NATIVE``): whether it runs them."""
        op, body = self._call(pack(Op.NATIVE, pickle.dumps(payload)),
                              "the native loop's set-up", self.t0)
        return bool(pickle.loads(self._answer(op, body, self.t0)))

    def native_stretch(self, payload, watch, members: dict) -> tuple:
        """A stretch of the native loop in the child (``STRETCH``), its reply. The child
        writes the tick, the component and the call into ``watch`` before every call:
        no reply while calls go on is a long stretch; no call for ``step_timeout`` is a
        hang, ended as one (the FMU named); a dead child is named by the call it died
        in."""
        send(self._wfd, pack(Op.STRETCH, pickle.dumps(payload)))
        # each FMU's own timeout counts for its calls (the FMUs of a process may differ)
        wait_ms = min(m.step_timeout for m in members.values()) * 1000.0
        seen, since = None, time.monotonic()
        while not self._poll.poll(wait_ms):
            now = time.monotonic()
            if int(watch[3]) != seen:
                seen, since = int(watch[3]), now
                continue
            c, what, t = _watched(watch, members)
            if now - since < c.step_timeout:
                continue
            self._kill()
            raise SimulationError(c.name, f"no answer from {what} at t = {t:g} s after "
                                  f"{c.step_timeout:g} s ({c.path}); the FMU process "
                                  "was killed", time=t, expected="an FMU that answers")
        try:
            data = recv_exactly(self._rfd, os.read(self._rfd, 1 << 16))
        except (EOFError, BrokenPipeError, ConnectionResetError):
            c, what, t = _watched(watch, members)
            raise c._died(what, t) from None
        op, body = data[4:5], data[5:]
        return pickle.loads(self._answer(op, body, self.t0))

    def settle(self) -> None:
        """The child's outputs for the inputs just set, at the start time."""
        self._choose()
        op, body = self._call(pack(Op.SETTLE, pickle.dumps(list(self.w))),
                              "the start values", self.t0)
        self._y = pickle.loads(self._answer(op, body, self.t0))

    def evaluate(self, tick: int) -> None:
        """The child's outputs for the inputs just set, at tick ``tick``, without a step
        (an algebraic loop's iteration)."""
        self._choose()
        t = self.t0 + tick * self.h
        op, body = self._call(pack(Op.EVALUATE, pickle.dumps((tick, list(self.w)))),
                              "the loop's iteration", t)
        self._y = pickle.loads(self._answer(op, body, t))

    def read(self, names) -> list[float]:
        """Values of FMU variables by name, read in the child."""
        self._choose()
        op, body = self._call(pack(Op.READ, pickle.dumps(list(names))), "a read", 0.0)
        return pickle.loads(self._answer(op, body, 0.0))

    def set_value(self, name: str, value) -> None:
        self._choose()
        op, body = self._call(pack(Op.WRITE, pickle.dumps((name, value))), "a set", 0.0)
        self._answer(op, body, 0.0)

    def terminate(self) -> None:
        if self._proc is None:
            return
        try:
            self._choose()
            # the events the FMU had (a Model Exchange FMU's), before the child ends
            op, body = self._call(pack(Op.EVENTS), "the list of events", 0.0)
            self.events = pickle.loads(self._answer(op, body, 0.0))
        except SimulationError:
            pass  # killed or died: its events went with it
        try:
            op, body = self._call(pack(Op.TERMINATE), "fmiTerminate", 0.0)
        except SimulationError:
            pass  # killed or died: nothing left to end
        if self.group is not None:
            if not self.group.release(self):
                self._proc = None  # the group's other FMUs still run in the process
                return
            # the last one closes the process (its reaper and pin are the host's)
            host = self.group.owner
            self._finalizer, self._pinned = host._finalizer, host._pinned
            host._pinned = False
        if self._proc is not None:
            try:
                self._proc.wait(timeout=self.step_timeout)
            except subprocess.TimeoutExpired:
                self._kill()
        self._close()


def _watched(watch, members: dict):
    """(component, call, time) of the call the child's native loop was in."""
    c = members[int(watch[1])]
    what = {1: "the set of its inputs", 2: "the get of its outputs"}.get(int(watch[2]),
                                                                       c._step_fn)
    return c, what, c.t0 + int(watch[0]) * c.h


class ChildGroup:
    """One child process for several isolated FMUs (the FMUs of an SSP system), and one
    round trip a tick for those due together.

    Every component without feedthrough that is due at a tick has its inputs delivered
    before the first of them steps (docs/semantics.md; under the jacobi coupling that is
    every component), so the first one's step sends a batch (``G``) with all of them and
    the others find their outputs there: one wake-up of the child instead of one per FMU.
    A component with feedthrough steps alone. A crash or a hang of any FMU of the group
    ends the run as for one FMU, named by the component whose step saw it. Each
    member's period in ticks is told with :meth:`set_period` (default 1).

    ``gathered`` (by :meth:`IsolatedFMU.gather`): every FMU steps alone, as in a process
    of its own, the group only the process the native loop runs in."""

    def __init__(self, gathered: bool = False):
        self.gathered = gathered
        self.members: list = []
        self.period: dict[str, int] = {}
        self.owner = None
        self._live: set = set()
        self._done_tick = None
        self._done: set = set()
        self._structs: dict = {}

    def join(self, member) -> int:
        self.members.append(member)
        return len(self.members) - 1

    def set_period(self, name: str, ticks: int) -> None:
        self.period[name] = int(ticks)

    def host(self):
        """The member whose child process the group uses, or None (start one)."""
        owner = self.owner
        if owner is not None and owner._proc is not None and owner._proc.poll() is None:
            return owner
        return None

    def hosted_by(self, member) -> None:
        self.owner = member
        self._live = set()

    def release(self, member) -> bool:
        """``member`` has ended its FMU; True if it was the last in the process."""
        self._live.discard(member.slot)
        return not self._live

    def _joined(self, member) -> None:
        self._live.add(member.slot)

    def step(self, member, tick: int, n: int) -> None:
        if self._done_tick == tick and member.slot in self._done:
            self._done.discard(member.slot)
            self._end_if_ended(member)
            return
        due = [m for m in self.members if m._proc is not None and not m.feedthrough
               and tick % self.period.get(m.name, 1) == 0] \
            if not (self.gathered or member.feedthrough) else [member]
        if member not in due:
            due = [member]
        key = tuple(m.slot for m in due)
        fmt = self._structs.get(key)
        if fmt is None:
            fmt = self._structs[key] = struct.Struct(
                "<Icq I" + "".join(f"Iq{len(m.inputs)}d" for m in due))
        args = []
        for m in due:
            args += [m.slot, self.period.get(m.name, 1) if m is not member else n, *m.w]
        msg = fmt.pack(fmt.size - 4, Op.BATCH, tick, len(due), *args)
        t = member.t0 + tick * member.h
        try:
            data = member._exchange(msg, tick)
        except SimulationError as exc:  # the process of several FMUs: say which stepped
            if len(due) == 1:
                raise
            names = ", ".join(m.name for m in due)
            raise SimulationError(member.name, f"{exc.detail}; the process stepped {names}",
                                  time=exc.time, expected=exc.expected) from None
        op, body = data[4:5], data[5:]
        if op == Op.BATCH_ENDED:  # an FMU of the batch ended the simulation
            slot, t_end, message, ys = pickle.loads(body)
        elif op == Op.OUTPUTS:
            slot, ys = None, struct.unpack_from(f"<{(len(data) - 5) // 8}d", data, 5)
        else:
            member._answer(op, body, t)  # raises the child's error
        at = 0
        self._done_tick, self._done = tick, set()
        for m in due:
            k = len(m.outputs)
            if at + k <= len(ys):
                m._y = list(ys[at:at + k])
            at += k
            if m is not member:
                self._done.add(m.slot)
            if slot is not None and m.slot == slot:
                m._ended_at = (t_end, message)
                break
        self._end_if_ended(member)

    @staticmethod
    def _end_if_ended(member) -> None:
        """The end of ``member``'s FMU that a batch found, raised from its own step."""
        if member._ended_at is not None:
            t, message, member._ended_at = *member._ended_at, None
            end_of_simulation(member, t, message)
