"""The C side of the native tick loop (:mod:`cosim.core.native`): the run's tables as
plain data (:func:`tables`), the loop over them in this process (:class:`Engine`, the
components' C steps called through ``native_loop.c``) or in an isolated FMU's child
(:class:`RemoteEngine`, a stretch a round trip, the rows and the call in progress on a
shared page), and the library, compiled on first use.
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
from cosim.core.ticks import NanosecondClock

__all__ = ["library", "tables", "Engine", "RemoteEngine", "page_size", "page_views",
           "EVENTS", "ROWS"]

log = logging.getLogger("cosim.native")

_I64, _D = ctypes.c_int64, ctypes.c_double
#: the recorder's rows kept in C before Python takes them
ROWS = 4096
#: the events that end a call of the loop before its end (native_loop.c's EV_*)
EVENTS = {1: "set", 2: "get", 3: "step", 4: "terminate", 5: "nonfinite", 6: "rows",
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
                ("terminate", ctypes.c_void_p), ("pending", _I64), ("python", _I64),
                ("set_at_step", _I64)]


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
                ("row_ticks", ctypes.c_void_p), ("nrows", _I64), ("max_rows", _I64),
                ("watch", ctypes.c_void_p)]


class _Event(ctypes.Structure):
    _fields_ = [("code", _I64), ("tick", _I64), ("phase", _I64), ("comp", _I64),
                ("status", _I64), ("port", _I64)]


@functools.lru_cache(maxsize=None)
def library():
    """The compiled loop (built on first use; None where it cannot be, said once)."""
    from cosim.core.cbuild import cache_dir, shared_library
    try:
        path = shared_library("native_loop", [Path(__file__).with_name("native_loop.c")],
                              cache_dir("native", "COSIM_NATIVE_DIR"), FLAGS)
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


def tables(run, ft_sched, pl_sched, native, rec) -> dict:
    """The run's tables for the C loop as plain data (picklable, for a child process):
    the value table's offsets per component, periods, clocks, connections and gains, the
    order of the components with feedthrough and of the native plants, the recorder's
    columns."""
    comps = list(run.components.values())
    index = {c.name: i for i, c in enumerate(comps)}
    out, n, conns, mods = [], 0, [], []
    offset = {}
    for c in comps:
        no, ni = len(c.outputs), len(c.inputs)
        offset[c.name] = (n, n + no, n + no + ni)
        n += 2 * no + ni
    for c in comps:
        o_out, o_in, o_y = offset[c.name]
        clock = c.clock
        entry = {"name": c.name, "out": o_out, "in": o_in, "y": o_y, "n_out": len(c.outputs),
                 "period": run.period[c.name], "python": c.name not in native,
                 "feedthrough": bool(c.feedthrough), "t0": run.t0, "h": run.h,
                 "clock": 2 if type(clock) is NanosecondClock else (0 if run.t0 == 0.0 else 1),
                 "ns": (clock.t0_ns, clock.h_ns) if type(clock) is NanosecondClock else (0, 0),
                 "conn0": len(conns)}
        if c.name in native:
            for conn in run.connections:
                if conn.dst is c:
                    g = _gains(conn)
                    conns.append((o_in + conn.dst_port, offset[conn.src.name][0] + conn.src_port,
                                  len(mods), len(g)))
                    mods.extend(g)
        entry["nconn"] = len(conns) - entry["conn0"]
        out.append(entry)
    cols = []
    if rec is not None:
        for kind, name, i in rec.columns(run):
            cols.append(offset[name][0 if kind == "out" else 1] + i)
    return {"n": n, "comps": out, "conns": conns, "mods": mods,
            "ft": [index[e[2]] for e in ft_sched],
            "pl": [index[e[2]] for e in pl_sched if e[2] in native],
            "cols": cols, "decimation": rec.decimation if rec is not None else 1,
            "record": rec is not None}


class Engine:
    """The C loop of a run's :func:`tables`, with the components' C steps
    (index -> :class:`~cosim.core.component.Native`), in the process that holds them;
    ``page`` (:func:`page_size` bytes, shared with the master) holds the rows and the
    watch where it says which call it is in, else a buffer of its own does."""

    def __init__(self, plan: dict, native: dict, page=None):
        self.lib, self.plan = library(), plan
        self.v = (_D * max(plan["n"], 1))()
        self._c = (_Comp * len(plan["comps"]))()
        self._conns = (_Conn * max(len(plan["conns"]), 1))(*[_Conn(*c) for c in plan["conns"]])
        self._mods = (_D * max(2 * len(plan["mods"]), 1))(*[x for ab in plan["mods"]
                                                          for x in ab])
        ft, pl = plan["ft"], plan["pl"]
        self._ft, self._pl = (_I64 * max(len(ft), 1))(*ft), (_I64 * max(len(pl), 1))(*pl)
        self.L = _Loop(v=ctypes.addressof(self.v), comps=ctypes.addressof(self._c),
                       conns=ctypes.addressof(self._conns), mods=ctypes.addressof(self._mods),
                       ft=ctypes.addressof(self._ft), nft=len(ft),
                       pl=ctypes.addressof(self._pl), npl=len(pl))
        self.functions: list[str] = []
        self._fill(plan, native)
        self._record(plan, page)
        self.ev = _Event()

    def _fill(self, plan, native) -> None:
        groups, keep = [], []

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
        for i, e in enumerate(plan["comps"]):
            s = self._c[i]
            s.period, s.python, s.conn0, s.nconn = e["period"], int(e["python"]), \
                e["conn0"], e["nconn"]
            s.set_at_step = int(e.get("set_at_step", False))
            d = native.get(i)
            if d is None:
                continue
            n_in = e["y"] - e["in"]
            s.fmi, s.feedthrough = d.fmi, int(e["feedthrough"])
            s.instance, s.step = d.instance, d.step
            s.in0, s.nin = len(groups), len(d.inputs)
            for g in d.inputs:
                add(g, plain(g, n_in))
            s.out0, s.nout = len(groups), len(d.outputs)
            for g in d.outputs:
                add(g, plain(g, e["n_out"]))
            s.t0, s.h, s.clock = e["t0"], e["h"], e["clock"]
            s.t0_ns, s.h_ns = e["ns"]
            s.out, s.in_, s.y, s.n_ports_out = e["out"], e["in"], e["y"], e["n_out"]
            s.terminate = ctypes.addressof(d.terminate) if d.terminate is not None else None
        self._groups = (_Group * max(len(groups), 1))(*groups)
        self._keep = keep
        width = max([g.nv for g in groups] + [1])
        self._dbuf, self._ibuf = (_D * width)(), (ctypes.c_int32 * width)()
        L = self.L
        L.groups, L.dbuf, L.ibuf = (ctypes.addressof(self._groups),
                                    ctypes.addressof(self._dbuf), ctypes.addressof(self._ibuf))

    def _record(self, plan, page) -> None:
        """The rows' buffers and the watch: in ``page`` (a writable buffer of
        :func:`page_size`, shared with the master) or of this process."""
        cols = plan["cols"]
        self._cols = (_I64 * max(len(cols), 1))(*cols)
        self.watch, self.row_ticks, self.rows = page_views(
            page if page is not None else bytearray(page_size(plan)), plan)
        L = self.L
        L.watch = self.watch.ctypes.data
        L.cols, L.ncols, L.decimation = ctypes.addressof(self._cols), len(cols), \
            plan["decimation"]
        L.rows, L.row_ticks = self.rows.ctypes.data, self.row_ticks.ctypes.data
        L.max_rows = ROWS if plan["record"] else 0  # 0: no recorder, no rows

    def run(self, k: int, end: int, phase: int):
        """Ticks ``k`` (from ``phase``) to ``end - 1``, up to the first event."""
        self.lib.cosim_native_run(ctypes.byref(self.L), k, end, phase, ctypes.byref(self.ev))
        return self.ev

    def pending(self, i: int) -> bool:
        return bool(self._c[i].pending)

    def set_pending(self, i: int, flag: bool) -> None:
        self._c[i].pending = int(flag)

    def take_rows(self):
        """``(ticks, block)`` of the rows so far (copies), emptied; None if there are
        none."""
        n = self.L.nrows
        if not n:
            return None
        self.L.nrows = 0
        self.watch[4] = 0
        return self.row_ticks[:n].copy(), self.rows[:n, :self.L.ncols].copy()


def page_size(plan: dict) -> int:
    """Bytes of a loop's page: the watch (5 int64), the rows' ticks and values."""
    return 8 * (5 + ROWS + ROWS * max(len(plan["cols"]), 1))


def page_views(buf, plan: dict):
    """(watch, row ticks, rows) as numpy views of ``buf`` (:func:`page_size` bytes)."""
    ncols = max(len(plan["cols"]), 1)
    watch = np.frombuffer(buf, dtype=np.int64, count=5)
    ticks = np.frombuffer(buf, dtype=np.int64, count=ROWS, offset=40)
    rows = np.frombuffer(buf, dtype=np.float64, count=ROWS * ncols,
                         offset=40 + 8 * ROWS).reshape(ROWS, ncols)
    return watch, ticks, rows


class _Rows:
    """The row buffer's counters of a :class:`RemoteEngine` (an :class:`Engine`'s are
    its C struct's)."""

    def __init__(self, ncols: int, max_rows: int):
        self.nrows, self.ncols, self.max_rows = 0, ncols, max_rows


class RemoteEngine:
    """The C loop of a run's :func:`tables` in the child process of isolated FMUs
    (``host`` its component, ``slots`` plan index -> slot there, ``members`` plan index
    -> component here): a stretch a round trip; the child reports a failed call's
    outcome (:meth:`cosim.fmi.child.Child.outcome`), and where it dies or hangs the page it writes before
    every call names the component, the call and the time."""

    remote = True

    def __init__(self, plan: dict, host, slots: dict, members: dict):
        import mmap
        import tempfile
        self.plan, self.host, self.members = plan, host, members
        self.v = (_D * max(plan["n"], 1))()
        self._pending = {i: False for i in plan["pl"]}
        cols = plan["cols"]
        self.rows = np.zeros((ROWS, max(len(cols), 1)))
        self.row_ticks = np.zeros(ROWS, dtype=np.int64)
        self.L = _Rows(len(cols), ROWS if plan["record"] else 0)
        self._blocks: list = []
        self.ev, self.outcome = _Event(), None
        shm = "/dev/shm" if os.path.isdir("/dev/shm") else None
        fd, path = tempfile.mkstemp(prefix="cosim-loop-", dir=shm)
        try:
            os.ftruncate(fd, page_size(plan))
            self._page = mmap.mmap(fd, page_size(plan))
            self.watch, self._child_ticks, self._child_rows = page_views(self._page, plan)
            # the child sets a plant's inputs at its step, as it does stepping it alone
            child_plan = {**plan, "comps": [{**e, "set_at_step": not e["feedthrough"]}
                                            for e in plan["comps"]]}
            self.ok = host.native_call((child_plan, slots, path))
        finally:
            os.close(fd)
            os.unlink(path)  # both processes have it mapped

    def run(self, k: int, end: int, phase: int):
        L = self.L
        if L.nrows:  # Python's rows first: they come before the stretch's
            self._blocks.append((self.row_ticks[:L.nrows].copy(),
                                 self.rows[:L.nrows, :L.ncols].copy()))
            L.nrows = 0
        try:
            fields, v, pending, self.outcome = self.host.native_stretch(
                (k, end, phase, bytes(self.v), dict(self._pending)), self.watch,
                self.members)
        finally:  # the child's rows, also those of a child that died or hung
            n = int(self.watch[4])
            if n:
                self._blocks.append((self._child_ticks[:n].copy(),
                                     self._child_rows[:n, :L.ncols].copy()))
                self.watch[4] = 0
        ctypes.memmove(self.v, v, len(v))
        self._pending.update(pending)
        self.ev = _Event(*fields)
        return self.ev

    def pending(self, i: int) -> bool:
        return bool(self._pending.get(i, False))

    def set_pending(self, i: int, flag: bool) -> None:
        self._pending[i] = bool(flag)

    def take_rows(self):
        L = self.L
        blocks = self._blocks + ([(self.row_ticks[:L.nrows].copy(),
                                   self.rows[:L.nrows, :L.ncols].copy())] if L.nrows else [])
        self._blocks, L.nrows = [], 0
        if not blocks:
            return None
        return (np.concatenate([b[0] for b in blocks]),
                np.concatenate([b[1] for b in blocks]))
