"""The native tick loop: the stretches of a run where no Python is due, stepped in C.

:class:`cosim.core.coupling.FixedStep` steps a tick in Python. Where the components
due over a stretch of ticks all have a step in C (:meth:`Component.native
<cosim.core.component.Component.native>`: the Co-Simulation FMUs, FMI 2.0 and 3.0, the
project's C blocks among them), their connections are copies or gains (SSP's
LinearTransformation) and the observers are recorders, ``native_loop.c`` (beside this
module, compiled on first use) steps the stretch: the same calls with the same doubles
in the same order as the Python loop, so the same bits. Python is entered at the ticks
where a Python component, a manipulation or another observer is due, at the end of the
run, and at every event of a call (a refused step, an FMU that ends the simulation, an
output that is not finite), which is then raised or carried on by the Python step's own
code (:meth:`FixedStep.stepper <cosim.core.coupling.FixedStep.stepper>`).

The Python loop stays the reference and the fallback: without a C compiler, with
``COSIM_NATIVE=0`` in the environment or ``FixedStep(native=False)`` every tick is
Python's. A live run (a pacer) and a held run (``Master.stepping``) are Python's too.
"""

from __future__ import annotations

import ctypes
import functools
import logging
import os
from pathlib import Path

import numpy as np

from cosim.core.connection import Linear
from cosim.core.errors import ConfigurationError
from cosim.core.observers import Recorder
from cosim.core.ticks import NanosecondClock

__all__ = ["enabled", "library", "NativeLoop"]

log = logging.getLogger("cosim.native")

_I64, _D = ctypes.c_int64, ctypes.c_double
#: the longest stretch between two entries into Python (a Ctrl-C waits for its end)
MAX_STRETCH = 1 << 16
#: the recorder's rows kept in C before Python takes them
ROWS = 4096
_EVENTS = {1: "set", 2: "get", 3: "step", 4: "terminate", 5: "nonfinite", 6: "rows",
           7: "convert", 8: "python"}
_KINDS = {"Real": 0, "Integer": 1, "Boolean": 2}
FLAGS = ["-shared", "-fPIC", "-O2", "-std=c99", "-ffp-contract=off", "-Wall", "-Wextra"]


class _Group(ctypes.Structure):
    _fields_ = [("kind", _I64), ("fn", ctypes.c_void_p), ("vr", ctypes.c_void_p),
                ("nvr", _I64), ("nv", _I64), ("n", _I64), ("ports", ctypes.c_void_p),
                ("pos", ctypes.c_void_p), ("identity", _I64), ("lo", _D), ("hi", _D)]


class _Comp(ctypes.Structure):
    _fields_ = [("fmi", ctypes.c_int), ("feedthrough", ctypes.c_int),
                ("clock", ctypes.c_int), ("period", _I64), ("instance", ctypes.c_void_p),
                ("step", ctypes.c_void_p), ("in0", _I64), ("nin", _I64), ("out0", _I64),
                ("nout", _I64), ("t0", _D), ("h", _D),
                ("t0_ns", _I64), ("h_ns", _I64), ("out", _I64), ("in_", _I64),
                ("y", _I64), ("n_ports_out", _I64), ("conn0", _I64), ("nconn", _I64),
                ("terminate", ctypes.c_void_p), ("pending", _I64), ("python", _I64)]


class _Conn(ctypes.Structure):
    _fields_ = [("dst", _I64), ("src", _I64), ("mod0", _I64), ("nmod", _I64)]


class _Loop(ctypes.Structure):
    _fields_ = [("v", ctypes.c_void_p), ("comps", ctypes.c_void_p),
                ("conns", ctypes.c_void_p), ("mods", ctypes.c_void_p),
                ("groups", ctypes.c_void_p), ("dbuf", ctypes.c_void_p),
                ("ibuf", ctypes.c_void_p),
                ("ft", ctypes.c_void_p), ("nft", _I64), ("pl", ctypes.c_void_p),
                ("npl", _I64), ("cols", ctypes.c_void_p), ("ncols", _I64),
                ("decimation", _I64), ("rows", ctypes.c_void_p),
                ("row_ticks", ctypes.c_void_p), ("nrows", _I64), ("max_rows", _I64)]


class _Event(ctypes.Structure):
    _fields_ = [("code", _I64), ("tick", _I64), ("phase", _I64), ("comp", _I64),
                ("status", _I64), ("port", _I64)]


def enabled() -> bool:
    """Whether the native loop may run (``COSIM_NATIVE=0`` refuses it)."""
    return os.environ.get("COSIM_NATIVE", "1") not in ("0", "no", "false", "off")


def _cache_dir() -> Path:
    env = os.environ.get("COSIM_NATIVE_DIR")
    if env:
        return Path(env)
    root = Path(__file__).resolve().parent.parent.parent
    if (root / "pyproject.toml").is_file() and (root / "cosim").is_dir():
        return root / "build" / "native"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ballplate-cosim" / "native"


@functools.lru_cache(maxsize=None)
def library():
    """The compiled loop (built on first use; None where it cannot be, said once)."""
    from cosim.core.cbuild import shared_library
    try:
        path = shared_library("native_loop", [Path(__file__).with_name("native_loop.c")],
                              _cache_dir(), FLAGS)
        lib = ctypes.CDLL(str(path))
    except (ConfigurationError, OSError) as exc:
        log.info("the native tick loop is not available (%s): every tick in Python", exc)
        return None
    f = lib.cosim_native_run
    f.argtypes = [ctypes.POINTER(_Loop), _I64, _I64, _I64, ctypes.POINTER(_Event)]
    f.restype = _I64
    return lib


def _gains(conn) -> list | None:
    """The (factor, offset) chain of a connection the loop can carry (no delay, gains
    only), else None."""
    if conn.delay or not all(type(m) is Linear for m in conn.modifiers):
        return None
    return [(m.factor, m.offset) for m in conn.modifiers]


class NativeLoop:
    """The tables of one run for ``native_loop.c`` and the stretches it steps; built by
    :meth:`plan`, which says None where the run has nothing for it."""

    @classmethod
    def plan(cls, run, ft_sched, pl_sched, observers, conns_out, step, deliver, stop,
             pending):
        if not (enabled() and getattr(run, "native", False)):
            return None
        manips = run.manipulators_due
        if manips is None or not all(hasattr(m, "next_due") for m in manips):
            return None
        recs = [ob for ob in observers if type(ob) is Recorder]
        if len(recs) != len(observers) or len(recs) > 1:
            return None  # another observer sees every tick
        if any(e[-1] is not None for e in ft_sched):
            return None  # a timing or an algebraic loop
        comps = list(run.components.values())
        native = {}
        for c in comps:
            d = c.native()
            if d is None or conns_out[c.name] or not (
                    c.clock is None or type(c.clock) is NanosecondClock):
                continue
            if all(_gains(conn) is not None for conn in run.connections if conn.dst is c):
                native[c.name] = d
        python = [c for c in comps if c.name not in native]
        if not native or any(run.period[c.name] == 1 for c in python):
            return None
        if library() is None:
            return None
        loop = cls(run, ft_sched, pl_sched, native, python, recs[0] if recs else None,
                   manips, step, stop, pending)
        loop.deliver = deliver
        if recs:  # the run's recorder sees its rows through the loop's (the same values)
            observers[observers.index(recs[0])] = _Recording(loop, recs[0])
        return loop

    def __init__(self, run, ft_sched, pl_sched, native, python, rec, manips, step, stop,
                 pending):
        self.run, self.rec, self.manips, self.step, self.stop = run, rec, manips, step, stop
        self.pending = pending
        self.lib = library()
        comps = list(run.components.values())
        self.index = {c.name: i for i, c in enumerate(comps)}
        # Python is due at its plants' ticks; its components with feedthrough are
        # entered from C at their place in the tick
        self.python_periods = sorted({run.period[c.name] for c in python
                                      if not c.feedthrough})
        # the value table: per component its outputs, inputs and the outputs it read
        self.offset, n = {}, 0
        for c in comps:
            no, ni = len(c.outputs), len(c.inputs)
            self.offset[c.name] = (n, n + no, n + no + ni)
            n += 2 * no + ni
        self.v = (_D * max(n, 1))()
        self.comps = [c for c in comps if c.name in native]
        self._descriptors = native
        self._c = (_Comp * len(comps))()
        conns, mods = self._wire(comps)
        self._conns = (_Conn * max(len(conns), 1))(*conns)
        self._mods = (_D * max(2 * len(mods), 1))(*[x for ab in mods for x in ab])
        ft = [self.index[e[2]] for e in ft_sched]
        pl = [self.index[e[2]] for e in pl_sched if e[2] in native]
        self._ft, self._pl = (_I64 * max(len(ft), 1))(*ft), (_I64 * max(len(pl), 1))(*pl)
        self.pl_names = [comps[i].name for i in pl]
        self.entries = {e[2]: e for e in list(ft_sched) + list(pl_sched)}
        # per component Python steps from C: its schedule entry and the native sources
        # of its inputs (name, offset of their outputs, count)
        self.python_entries = {self.index[e[2]]: e for e in ft_sched if e[2] not in native}
        self.sources = {i: sorted({(conn.src.name, self.offset[conn.src.name][0],
                                    len(conn.src.outputs))
                                   for conn in run.connections
                                   if conn.dst is e[0] and conn.src.name in native})
                        for i, e in self.python_entries.items()}
        self.L = _Loop(v=ctypes.addressof(self.v), comps=ctypes.addressof(self._c),
                       conns=ctypes.addressof(self._conns), mods=ctypes.addressof(self._mods),
                       ft=ctypes.addressof(self._ft), nft=len(ft),
                       pl=ctypes.addressof(self._pl), npl=len(pl))
        self.functions: list[str] = []
        self._fill(comps, native)
        self._record(rec)
        self.ev = _Event()

    def _wire(self, comps):
        conns, mods = [], []
        for c in comps:
            if c.name not in self._descriptors:
                continue
            _, i_in, _ = self.offset[c.name]
            start = len(conns)
            for conn in self.run.connections:
                if conn.dst is not c:
                    continue
                src = self.offset[conn.src.name][0] + conn.src_port
                g = _gains(conn)
                conns.append(_Conn(i_in + conn.dst_port, src, len(mods), len(g)))
                mods.extend(g)
            self._c[self.index[c.name]].conn0 = start
            self._c[self.index[c.name]].nconn = len(conns) - start
        return conns, mods

    def _fill(self, comps, native) -> None:
        run, groups, keep = self.run, [], []

        def add(g, identity):
            ports = (_I64 * max(len(g.ports), 1))(*g.ports)
            pos = (_I64 * max(len(g.pos), 1))(*g.pos) if g.pos is not None else None
            keep.extend([ports, pos, g.vr])
            groups.append(_Group(_KINDS[g.kind], g.address, ctypes.addressof(g.vr), g.nvr,
                                 g.nv, len(g.ports), ctypes.addressof(ports),
                                 ctypes.addressof(pos) if pos is not None else None,
                                 int(identity), g.lo, g.hi))
            self.functions.append(g.function)

        def plain(g, n_ports):
            return (g.kind == "Real" and g.nv == n_ports and g.ports == list(range(n_ports))
                    and (g.pos is None or g.pos == list(range(n_ports))))
        for c in comps:
            d = native.get(c.name)
            s = self._c[self.index[c.name]]
            s.period, s.python = run.period[c.name], int(d is None)
            if d is None:
                continue
            o_out, o_in, o_y = self.offset[c.name]
            s.fmi, s.feedthrough, s.period = d.fmi, int(c.feedthrough), run.period[c.name]
            s.instance, s.step = d.instance, d.step
            s.in0, s.nin = len(groups), len(d.inputs)
            for g in d.inputs:
                add(g, plain(g, len(c.inputs)))
            s.out0, s.nout = len(groups), len(d.outputs)
            for g in d.outputs:
                add(g, plain(g, len(c.outputs)))
            s.t0, s.h = run.t0, run.h
            if type(c.clock) is NanosecondClock:
                s.clock, s.t0_ns, s.h_ns = 2, c.clock.t0_ns, c.clock.h_ns
            else:
                s.clock = 0 if run.t0 == 0.0 else 1
            s.out, s.in_, s.y, s.n_ports_out = o_out, o_in, o_y, len(c.outputs)
            s.terminate = ctypes.addressof(d.terminate) if d.terminate is not None else None
        self._groups = (_Group * max(len(groups), 1))(*groups)
        self._keep = keep
        width = max([g.nv for g in groups] + [1])
        self._dbuf, self._ibuf = (_D * width)(), (ctypes.c_int32 * width)()
        L = self.L
        L.groups, L.dbuf, L.ibuf = (ctypes.addressof(self._groups),
                                    ctypes.addressof(self._dbuf), ctypes.addressof(self._ibuf))

    def _record(self, rec) -> None:
        if rec is None:
            return
        cols = []
        for kind, name, i in rec.columns(self.run):
            o_out, o_in, _ = self.offset[name]
            cols.append((o_out if kind == "out" else o_in) + i)
        self._cols = (_I64 * max(len(cols), 1))(*cols)
        self._rows = np.zeros((ROWS, max(len(cols), 1)))
        self._row_ticks = np.zeros(ROWS, dtype=np.int64)
        L = self.L
        L.cols, L.ncols, L.decimation = ctypes.addressof(self._cols), len(cols), rec.decimation
        L.rows, L.row_ticks = self._rows.ctypes.data, self._row_ticks.ctypes.data
        L.max_rows = ROWS

    # --- a stretch -------------------------------------------------------------------
    #: the first tick the loop looks for a stretch at again
    next_at = 0

    def advance(self, k: int, progress, n_end) -> int:
        """From tick ``k`` the ticks up to the next one Python is due at stepped in C
        (none where it is due at ``k``); returns that tick (``progress`` told)."""
        end = self.until(k)
        if end > k:
            k = self.run.tick = self.stretch(k, end)
            if progress is not None:
                progress(k, n_end)
        self.next_at = k + 1
        return k

    def until(self, k: int) -> int:
        """The first tick from ``k`` at which Python is due (``k`` itself if it is)."""
        end = min(self.stop[0], k + MAX_STRETCH)
        for p in self.python_periods:
            end = min(end, -(-k // p) * p)
        for m in self.manips:
            end = min(end, m.next_due(k))
        return int(end)

    def stretch(self, k: int, end: int) -> int:
        """Ticks ``k`` to ``end - 1`` stepped in C; returns the tick reached (``end``, or
        less where a component ended the run)."""
        run, ev, L = self.run, self.ev, self.L
        out, inb = run.output_values, run.input_values
        self._load(out, inb)
        phase, start = 0, k
        while True:
            self.lib.cosim_native_run(ctypes.byref(L), k, end, phase, ctypes.byref(ev))
            if ev.code == 0:
                break
            k, phase = ev.tick, ev.phase
            if ev.code == 8:  # a component Python steps, at its place in the tick
                run.tick = k
                try:
                    self._python(k, ev.comp)
                except BaseException:
                    run.native_ticks += k - start
                    raise
                end = min(end, self.stop[0])
                phase += 1
                continue
            if _EVENTS[ev.code] == "rows":
                self._take_rows()
                continue
            self._unload(out, inb)
            run.tick, run.native_ticks, start = k, run.native_ticks + k - start, k
            self._event(k)  # raises, or a component ended the run: the tick goes on
            end = min(end, self.stop[0])
            self._load(out, inb)
            phase += 1
        self._unload(out, inb)
        run.native_ticks += end - start
        return end

    def _python(self, k: int, i: int) -> None:
        """Component ``i`` (Python's, with feedthrough) delivered and stepped at tick
        ``k`` as the Python loop does it, the native outputs it reads brought to Python
        before and its outputs and inputs to C after."""
        v, out = self.v, self.run.output_values
        c, p, name, buf, pl, ot, pub, _ = self.python_entries[i]
        for src, o, n in self.sources[i]:
            out[src] = v[o:o + n]
        self.deliver(c, buf, pl, ot, k)
        out[name] = y = self.step(c, k, p, pub)
        o_out, o_in, _ = self.offset[name]
        v[o_out:o_out + len(y)] = y
        v[o_in:o_in + len(buf)] = buf

    def _event(self, k: int) -> None:
        """The event of ``self.ev`` at tick ``k``, raised or carried on by the Python
        step (:meth:`FixedStep.stepper`), the component's own error where it has one."""
        ev, run = self.ev, self.run
        what = _EVENTS[ev.code]
        c = list(run.components.values())[ev.comp]
        p = run.period[c.name]
        if what == "convert":  # a value its type does not hold: the component's own
            c.set_inputs(run.input_values[c.name])  # conversion says so, and raises
        if what in ("set", "convert"):
            c.native_failed("set", self.functions[ev.port], ev.status, k, p)
        o_y = self.offset[c.name][2]
        y = self.v[o_y:o_y + len(c.outputs)]

        def replay(tick, n):  # the call's outcome, for the Python step to go on from
            if what == "nonfinite":
                c.native_outputs(y)
            else:
                c.native_failed(what, self.functions[ev.port] if what == "get" else "",
                                ev.status, tick, n)
        c.do_step = replay
        try:
            e = self.entries[c.name]
            y = self.step(c, k, p, e[6])
        finally:
            del c.do_step
        if c.feedthrough:
            run.output_values[c.name] = y
        else:
            self.pending[c.name] = y

    def _load(self, out, inb) -> None:
        v, pending = self.v, self.pending
        for name, (o_out, o_in, o_y) in self.offset.items():
            y = out[name]
            v[o_out:o_out + len(y)] = y
            w = inb[name]
            v[o_in:o_in + len(w)] = w
        for name in self.pl_names:
            y = pending.pop(name, None)
            s = self._c[self.index[name]]
            s.pending = y is not None
            if y is not None:
                v[s.y:s.y + len(y)] = y

    def _unload(self, out, inb) -> None:
        v, pending = self.v, self.pending
        for c in self.comps:
            o_out, o_in, o_y = self.offset[c.name]
            no = len(c.outputs)
            out[c.name] = v[o_out:o_out + no]
            inb[c.name][:] = v[o_in:o_in + len(c.inputs)]
            y = v[o_y:o_y + no]
            c.native_outputs(y)
            if self._c[self.index[c.name]].pending:
                pending[c.name] = list(y)

    def _take_rows(self) -> None:
        L = self.L
        if self.rec is not None and L.nrows:
            n = L.nrows
            self.rec.add_rows(self._row_ticks[:n].copy(), self._rows[:n, :L.ncols].copy())
            L.nrows = 0


class _Recording:
    """The recorder of a run with a native loop, in the run's observers: the rows of
    the ticks Python steps are written where C writes its own, in tick order, and the
    recorder takes them a block at a time (:meth:`Recorder.add_rows`), at the latest in
    :meth:`finish`."""

    def __init__(self, loop: NativeLoop, rec: Recorder):
        self.loop, self.rec = loop, rec
        self.decimation = rec.decimation
        self.getters = [(loop.run.output_values if kind == "out" else loop.run.input_values,
                         name, i) for kind, name, i in rec.columns(loop.run)]

    def start(self, run, n_end) -> None:  # the recorder was started before the loop
        pass

    def observe(self, tick: int) -> None:
        if tick % self.decimation:
            return
        loop = self.loop
        L = loop.L
        if L.nrows == L.max_rows:
            loop._take_rows()
        n = L.nrows
        if self.getters:
            loop._rows[n, :L.ncols] = [table[name][i] for table, name, i in self.getters]
        loop._row_ticks[n] = tick
        L.nrows = n + 1

    def finish(self, tick: int) -> None:
        self.loop._take_rows()
        self.rec.finish(tick)