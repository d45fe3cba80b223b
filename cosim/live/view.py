"""The live view's side of the run: an observer that pushes frames and a manipulator
that turns clicks into set-point changes.

:class:`LiveView` is added to a master with ``master.observe(view)`` and
``master.manipulate(view)``. In the master's thread, at every tick, it

- takes the commands the pages sent (``pause``, ``resume``, ``stop``, ``click``) from a
  thread-safe queue: a pause blocks the run (sleeping, the paused time excluded from the
  real-time pacing), a stop ends it normally (:class:`~cosim.core.errors.Stopped`, the
  rows kept), a click becomes the manipulations that put the reference at the clicked
  point, applied at the start of the next tick and recorded by the master, so the run
  replays to the bit;
- pushes a frame (time, ball, reference, plate angles, normal force, flight, the achieved
  real-time factor) to the server at ``fps`` frames per second of wall time, at most one
  per tick, so a fast run is sampled and a paced one is seen whole.
"""

from __future__ import annotations

import collections
import math
import threading
import time

from cosim.core.errors import Stopped

__all__ = ["LiveView"]

#: what a frame carries, by name -> the record's signal (present ones only)
FRAME_SIGNALS = ("u", "v", "u_ref", "v_ref", "alpha", "beta", "F_n", "gap")


class LiveView:
    """Frames out, commands in (see the module's docstring).

    Parameters
    ----------
    sources : dict
        ``{frame name: "component.port"}`` for the signals of :data:`FRAME_SIGNALS`.
    publish : callable
        ``publish(frame: dict)``, called from the master's thread (the server makes it
        thread-safe).
    reference : object, optional
        The reference component (``set_point(u, v)`` -> manipulations); None: clicks are
        ignored.
    fps : float
        Frames per second of wall time.
    """

    def __init__(self, sources: dict, publish, reference=None, fps: float = 25.0,
                 meta: dict | None = None):
        self.sources = dict(sources)
        self.publish = publish
        self.reference = reference
        self.period = 1.0 / float(fps)
        self.meta = dict(meta or {})
        self.commands: collections.deque = collections.deque()
        self._wake = threading.Event()
        self._pending: list = []
        self.paused = False

    # --- from the pages (any thread) --------------------------------------------------
    #: the commands a page's buttons send, and the fields each carries
    COMMANDS = {"pause": (), "resume": (), "stop": (), "click": ("u", "v")}

    def accepts(self, cmd) -> bool:
        """Whether ``cmd`` is one the page sends: a known command, and for a click two
        finite numbers inside the plate (``half_u``, ``half_v`` of ``meta``)."""
        if not isinstance(cmd, dict) or not isinstance(cmd.get("cmd"), str) \
                or cmd["cmd"] not in self.COMMANDS:
            return False
        for key, half in zip(self.COMMANDS[cmd["cmd"]], ("half_u", "half_v")):
            x = cmd.get(key)
            # bool is an int to Python, not a coordinate to the page
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                return False
            if abs(x) > self.meta.get(half, math.inf):
                return False
        return True

    def command(self, cmd: dict) -> bool:
        """Queue a page's command for the master's thread; False (and nothing queued)
        for one the page does not send (:meth:`accepts`)."""
        if not self.accepts(cmd):
            return False
        self.commands.append({k: cmd[k] for k in ("cmd",) + self.COMMANDS[cmd["cmd"]]})
        self._wake.set()
        return True

    # --- the observer -----------------------------------------------------------------
    def start(self, run, n_end: int) -> None:
        self.run = run
        self._idx = {}
        for name, sig in self.sources.items():
            comp, _, port = sig.partition(".")
            c = run.components[comp]
            side = "out" if port in c.outputs else "in"
            self._idx[name] = (side, comp, (c.outputs if side == "out" else c.inputs)
                               .index(port))
        self._wall0 = time.perf_counter()
        self._paused_s = 0.0
        self._last = -math.inf
        self._n = 0
        self.status = "running"
        self._push(0, force=True)

    def _value(self, name):
        side, comp, i = self._idx[name]
        vals = (self.run.output_values if side == "out" else self.run.input_values)
        return float(vals[comp][i])

    def frame(self, tick: int) -> dict:
        h, t0 = self.run.h, self.run.t0
        wall = time.perf_counter() - self._wall0 - self._paused_s
        f = {"tick": tick, "t": t0 + tick * h, "paused": self.paused,
             "status": self.status, "rt": (tick * h / wall) if wall > 0 else None}
        for name in self._idx:
            f[name] = self._value(name)
        f.update(self.meta)
        return f

    def _push(self, tick: int, force: bool = False) -> None:
        now = time.perf_counter()
        if force or now - self._last >= self.period:
            self._last = now
            self.publish(self.frame(tick))

    #: ticks between looks at the wall clock (a frame is due every 40 ms; reading the
    #: clock at every tick of an unpaced run would cost the loop more than the frames)
    CLOCK_EVERY = 8

    def observe(self, tick: int) -> None:
        if self.commands:
            while self.commands:
                self._handle(self.commands.popleft(), tick)
            if self.paused:
                self._pause(tick)
        self._n -= 1
        if self._n <= 0:
            self._n = self.CLOCK_EVERY
            self._push(tick)

    def _handle(self, cmd: dict, tick: int) -> None:
        what = cmd.get("cmd")
        if what == "pause":
            self.paused = True
        elif what == "resume":
            self.paused = False
        elif what == "stop":
            self.status = "stopped"
            self._push(tick, force=True)
            raise Stopped("live view", "stopped by the user",
                          time=self.run.t0 + tick * self.run.h)
        elif what == "click" and self.reference is not None:
            # checked by accepts() in the server's thread
            self._pending += self.reference.set_point(float(cmd["u"]), float(cmd["v"]))

    def _pause(self, tick: int) -> None:
        """Block while paused (sleeping on an event, pushing a frame now and then)."""
        t = time.perf_counter()
        self.status = "paused"
        self._push(tick, force=True)
        while self.paused:
            self._wake.wait(0.1)
            self._wake.clear()
            while self.commands:
                self._handle(self.commands.popleft(), tick)
        d = time.perf_counter() - t
        self._paused_s += d
        if self.run.pacer is not None:
            self.run.pacer.shift(d)
        self.status = "running"
        self._push(tick, force=True)

    def finish(self, tick: int) -> None:
        if self.status == "running":
            self.status = "ended"
        self._push(tick, force=True)

    # --- the manipulator --------------------------------------------------------------
    def due(self, tick: int):
        if not self._pending:
            return ()
        out, self._pending = self._pending, []
        return out
