"""The execution engine of the studies: independent runs here, on local workers or a cluster.

A study (a sweep, compare-models, validity-map) is a list of independent jobs, each plain
data that a worker turns into a run. :class:`Engine` sends them to one of three places:

* ``jobs=1``, no scheduler: this process, one after the other. No Dask is started, so the
  default path of the commands pays no start-up cost (about 0.5 s for two local workers
  plus a second or more a worker to import the project).
* ``jobs=N > 1`` (``0``: every core): a ``distributed.LocalCluster`` of N worker processes
  with one thread each (the runs are pure Python and hold the GIL).
* ``scheduler="tcp://HOST:8786"``: the workers of a running ``dask scheduler``; nothing
  runs in this process. The workers must have the same project installed.

Dask is the scheduler; this module only chunks the jobs, feeds a progress bar (tqdm:
rate and time left) and turns a task that died with its worker into an error *value*
(the scheduler retries such a task on another worker ``allowed-failures`` times; the
local cluster is started with one retry).

:class:`Isolator` runs a call in a separate child Python process, restarted when it
dies: a plant with compiled code (an FMU, Exudyn) that crashes the process takes the
child down instead of the study. Dask workers are daemonic processes, which
``multiprocessing`` may not fork children from, so the child is a plain subprocess.
"""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import tempfile
import threading
from typing import Any, Callable, Iterator

from cosim.core.errors import ConfigurationError, SimulationError
from cosim.core.pipe import Op, RemoteError, portable, read_message, restore, write_message

__all__ = ["Engine", "Isolator", "PlantCrash", "RemoteError", "isolated", "resolve_jobs"]

#: seconds to wait for a scheduler to answer and for its first worker to join
CONNECT_TIMEOUT_S = 15.0
WORKER_TIMEOUT_S = 60.0


def resolve_jobs(jobs: int) -> int:
    """The number of local worker processes ``jobs`` asks for.

    Parameters
    ----------
    jobs : int
        ``>= 1``: that many; ``0``: one a core this process may run on.

    Returns
    -------
    int

    Raises
    ------
    ConfigurationError
        A negative or non-integer ``jobs``.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 0:
        raise ConfigurationError("engine", f"jobs={jobs!r}", variable="jobs",
                                 expected="a whole number of workers >= 1, or 0 for every "
                                 "core")
    if jobs == 0:
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except AttributeError:  # not on every platform
            return max(1, os.cpu_count() or 1)
    return jobs


class PlantCrash(SimulationError):
    """The child process running a call died (a signal, or an exit without an answer)
    on the first try and on its one retry."""


def _run_chunk(chunk: list, fn: Callable) -> list:
    """Runs on a worker: ``fn`` over ``chunk``, each outcome ``(True, value)`` or
    ``(False, portable exception)``, so that one failing job does not hide the others."""
    out = []
    for item in chunk:
        try:
            out.append((True, fn(item)))
        except Exception as exc:
            out.append((False, portable(exc)))
    return out


# --- the engine -----------------------------------------------------------------------

class Engine:
    """Where the independent jobs of a study run.

    Parameters
    ----------
    scheduler : str or None
        Address of a running Dask scheduler (``tcp://HOST:8786``) or the path of its
        scheduler file (``dask scheduler --scheduler-file FILE``); every job then runs on
        its workers and ``jobs`` is ignored. None: this machine.
    jobs : int
        Local worker processes when ``scheduler`` is None: 1 runs the jobs in this
        process (default), 0 uses every core.
    close_later : bool
        Leaving the ``with`` block without an error starts :meth:`close` in a thread
        and returns at once: local workers take most of a second to stop, which the
        study's last work (its files) can overlap. :meth:`join` waits for it.

    Examples
    --------
    >>> with Engine(jobs=1) as engine:
    ...     engine.map(abs, [-1, 2, -3], progress=False)
    [1, 2, 3]

    Notes
    -----
    Local workers are started with ``multiprocessing``'s spawn method: a script that
    calls a study with ``jobs > 1`` needs the usual ``if __name__ == "__main__":`` guard.
    """

    def __init__(self, scheduler: str | None = None, jobs: int = 1, *,
                 close_later: bool = False):
        self.scheduler = scheduler or None
        self.jobs = resolve_jobs(jobs)
        self.client = None
        self.cluster = None
        self._info: dict[str, Any] = {}
        self._close_later = close_later
        self._closing: threading.Thread | None = None

    @property
    def kind(self) -> str:
        """``"serial"`` (this process), ``"local"`` (local workers) or ``"cluster"``."""
        if self.scheduler is not None:
            return "cluster"
        return "local" if self.jobs > 1 else "serial"

    def __enter__(self) -> "Engine":
        self.start()
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None and self._close_later and self.client is not None:
            self._closing = threading.Thread(target=self.close, name="engine-close",
                                             daemon=True)
            self._closing.start()
        else:
            self.close()

    def join(self) -> None:
        """Wait until a close begun on leaving the ``with`` block (``close_later``) is
        done: the local workers have stopped."""
        if self._closing is not None:
            self._closing.join()
            self._closing = None

    def start(self) -> None:
        """Start the local workers or connect to the scheduler (nothing for serial).

        Raises
        ------
        ConfigurationError
            No scheduler answers at the address, or no worker joins it in time.
        """
        if self.client is not None:
            return
        if self.kind == "serial":
            self._info = {"kind": "local", "workers": 1, "in_process": True,
                          "threads_per_worker": 1}
            return
        import dask
        from distributed import Client
        if self.kind == "local":
            from distributed import LocalCluster
            # one retry of a task whose worker died (a crash that isolation missed), then
            # it is an error value; the scheduler of a local cluster lives in this process.
            # A worker holds only the task it runs (saturation 1.0, one thread), so a
            # worker's death takes no innocent queued task with it. The workers log
            # nothing below CRITICAL: a job's error comes back as its value, and a study
            # that stops early (refused input) closes the cluster under a running job,
            # whose lost heartbeat is no news for the user's one line.
            with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                                  "distributed.scheduler.worker-saturation": 1.0}):
                # no dashboard; its health routes on a free port, not on 8787, which
                # another cluster on the machine may hold
                self.cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1,
                                            processes=True, dashboard_address=None,
                                            worker_dashboard_address=None,
                                            scheduler_kwargs={"dashboard_address": ":0"},
                                            silence_logs=logging.CRITICAL)
            self.client = Client(self.cluster)
            self._info = {"kind": "local", "workers": self.jobs, "in_process": False,
                          "threads_per_worker": 1}
            return
        address = self.scheduler
        kw = {"scheduler_file": address} if os.path.isfile(address) else {"address": address}
        try:
            self.client = Client(timeout=f"{CONNECT_TIMEOUT_S}s", **kw)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigurationError("engine", f"no Dask scheduler answers at {address!r} "
                                     f"({type(exc).__name__}: {exc})".replace("\n", " "),
                                     variable="scheduler", expected="the address of a running "
                                     "`dask scheduler` (tcp://HOST:8786) or its scheduler "
                                     "file") from None
        try:
            self.client.wait_for_workers(1, timeout=WORKER_TIMEOUT_S)
        except TimeoutError:
            self.close()
            raise ConfigurationError("engine", f"the scheduler at {address!r} has no workers "
                                     f"after {WORKER_TIMEOUT_S:g} s", variable="scheduler",
                                     expected="`dask worker ADDRESS` started on the machines "
                                     "of the cluster") from None
        workers = self.client.scheduler_info(n_workers=-1)["workers"]
        self._info = {"kind": "cluster", "address": self.client.scheduler.address,
                      "workers": len(workers),
                      "threads": sum(w.get("nthreads", 1) for w in workers.values())}

    def close(self) -> None:
        """Disconnect, and stop the local workers if this engine started them."""
        if self.client is not None:
            self.client.close()
            self.client = None
        if self.cluster is not None:
            self.cluster.close()
            self.cluster = None

    def info(self) -> dict:
        """Where the jobs ran, for a study's provenance: ``kind`` ("local" or "cluster")
        and the worker count; ``in_process`` for local runs, the scheduler's ``address``
        and the workers' total ``threads`` for a cluster."""
        return dict(self._info) if self._info else {"kind": self.kind}

    def imap(self, fn: Callable, items: list, *, chunksize: int = 1, desc: str = "",
             progress: bool = True, unit: str = "run"
             ) -> Iterator[tuple[int, Any, BaseException | None]]:
        """``fn`` over ``items`` in the order they finish.

        Parameters
        ----------
        fn : callable
            A module-level function of one item (it is pickled by reference).
        items : list
            Plain data; one job each.
        chunksize : int
            Jobs sent to a worker together (for many jobs of a few milliseconds).
        desc : str
            Label of the progress bar.
        progress : bool
            Show a progress bar (tqdm) with the rate and the time left.
        unit : str
            What the bar counts (an item is one run, one point, ...).

        Yields
        ------
        (index, value, error)
            ``index`` into ``items``; ``error`` is the exception ``fn`` raised (then
            ``value`` is None), or a ``distributed`` error when the task's worker died on
            every try.
        """
        bar = _bar(len(items), desc, unit) if progress else None
        try:
            if self.kind == "serial":
                for i, item in enumerate(items):
                    try:
                        value, error = fn(item), None
                    except Exception as exc:
                        value, error = None, exc
                    if bar is not None:
                        bar.update()
                    yield i, value, error
                return
            if self.client is None:
                self.start()
            from distributed import as_completed
            size = max(1, int(chunksize))
            starts = list(range(0, len(items), size))
            futures = self.client.map(_run_chunk, [items[s:s + size] for s in starts], fn=fn,
                                      pure=False)
            first = {f.key: s for f, s in zip(futures, starts)}
            pending = as_completed(futures)
            del futures  # as_completed holds them until yielded; each is released once read
            for fut in pending:
                s = first[fut.key]
                n = min(size, len(items) - s)
                try:
                    outcomes = fut.result()
                except Exception as exc:  # the worker died (KilledWorker), lost data, ...
                    outcomes = [(False, ("exc", exc))] * n
                fut.release()
                for j, (ok, val) in enumerate(outcomes):
                    if bar is not None:
                        bar.update()
                    yield (s + j, val, None) if ok else (s + j, None, restore(val))
        finally:
            if bar is not None:
                bar.close()

    def stream(self, fn: Callable, items: list, more: Callable | None = None, *,
               cost: Callable | None = None, desc: str = "", progress: bool = True
               ) -> Iterator[tuple[Any, Any]]:
        """``fn`` over ``items`` and over the jobs that finished ones lead to, each
        started as soon as what it needs is there (no round waits for another).

        Parameters
        ----------
        fn : callable
            A module-level function of one item.
        items : list
            The first jobs.
        more : callable, optional
            ``more(item, value) -> list`` of new jobs, called here as each job finishes
            (after it was yielded).
        cost : callable, optional
            ``cost(item) -> float``: the dearest waiting job starts first (with two
            workers, the longest runs then do not all come last).
        desc, progress
            The progress bar, over every job (its total grows with what ``more`` adds).

        Yields
        ------
        (item, value)
            In the order the jobs finish.

        Raises
        ------
        Exception
            The first error of a job, as ``fn`` raised it.
        """
        import heapq
        import itertools
        more = more or (lambda item, value: [])
        cost = cost or (lambda item: 0.0)
        bar = _bar(len(items), desc) if progress else None
        try:
            if self.kind == "serial":
                order = itertools.count()
                heap = [(-cost(it), next(order), it) for it in items]
                heapq.heapify(heap)
                while heap:
                    it = heapq.heappop(heap)[2]
                    value = fn(it)
                    if bar is not None:
                        bar.update()
                    yield it, value  # first: ``more`` may read what the caller kept of it
                    for new in more(it, value):
                        heapq.heappush(heap, (-cost(new), next(order), new))
                        if bar is not None:  # the bar counts every job there is
                            bar.total += 1
                return
            if self.client is None:
                self.start()
            from distributed import as_completed
            pending = as_completed()
            jobs = {}

            def submit(it):
                fut = self.client.submit(_run_chunk, [it], fn=fn, pure=False,
                                         priority=int(cost(it) * 1000))
                jobs[fut.key] = it
                pending.add(fut)

            for it in items:
                submit(it)
            for fut in pending:
                it = jobs.pop(fut.key)
                try:
                    ok, val = fut.result()[0]
                except Exception as exc:  # the worker died on every try
                    ok, val = False, ("exc", exc)
                fut.release()
                if not ok:
                    raise restore(val)
                if bar is not None:
                    bar.update()
                yield it, val
                for new in more(it, val):
                    submit(new)
                    if bar is not None:
                        bar.total += 1
        finally:
            if bar is not None:
                bar.close()

    def map(self, fn: Callable, items: list, *, chunksize: int = 1, desc: str = "",
            progress: bool = True) -> list:
        """``[fn(item) for item in items]``, in the order of ``items``, wherever they ran.

        Raises
        ------
        Exception
            The first error of a job, as ``fn`` raised it (serially it propagates at once,
            with its traceback).
        """
        if self.kind == "serial":
            bar = _bar(len(items), desc) if progress else None
            out = []
            try:
                for item in items:
                    out.append(fn(item))
                    if bar is not None:
                        bar.update()
            finally:
                if bar is not None:
                    bar.close()
            return out
        out = [None] * len(items)
        for i, value, error in self.imap(fn, items, chunksize=chunksize, desc=desc,
                                         progress=progress):
            if error is not None:
                raise error
            out[i] = value
        return out


def _bar(total: int, desc: str, unit: str = "run"):
    from tqdm import tqdm
    # tqdm's default line carries the rate and the time left
    return tqdm(total=total, desc=desc or None, unit=unit, smoothing=0.05)


# --- crash isolation ------------------------------------------------------------------

_CHILD_CODE = "from cosim.studies.engine import _child_loop; _child_loop()"


def _child_loop() -> None:
    """The child's side: read ``(fn, args)`` frames from stdin, answer each on the
    original stdout. Text a plant prints (C code included) goes to stderr instead, so
    that it cannot corrupt the answers."""
    import cloudpickle
    answers = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    requests = sys.stdin.buffer
    while True:
        message = read_message(requests)
        if message is None:  # the parent closed the pipe or died
            return
        fn, args = cloudpickle.loads(message[1])
        try:
            answer = (True, fn(*args))
        except Exception as exc:
            answer = (False, portable(exc))
        write_message(answers, Op.ANSWER, cloudpickle.dumps(answer))


class Isolator:
    """Runs calls in one child Python process, started on first use and again after
    it dies.

    The child imports what this process can (its ``sys.path`` is passed on), so a call
    costs a pickle each way once the child is up; starting it costs about as much as
    starting Python and importing the project.

    Parameters
    ----------
    retries : int
        How many times a call whose child died is tried again in a fresh child (default
        1) before :class:`PlantCrash` is raised.
    """

    def __init__(self, retries: int = 1):
        self.retries = retries
        self.proc: subprocess.Popen | None = None
        self._stderr = None

    def _start(self) -> None:
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
        self._stderr = tempfile.TemporaryFile()
        # -X faulthandler: a segmentation fault leaves the Python stack in the stderr tail
        self.proc = subprocess.Popen([sys.executable, "-X", "faulthandler", "-c", _CHILD_CODE],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=self._stderr, env=env)

    def _died(self) -> str:
        rc = self.proc.wait()
        self._stderr.seek(0)
        tail = [ln for ln in self._stderr.read().decode(errors="replace").splitlines()
                if ln.strip()]
        self._stderr.close()
        self.proc = self._stderr = None
        if rc < 0:
            try:
                what = f"killed by {signal.Signals(-rc).name}"
            except ValueError:
                what = f"killed by signal {-rc}"
        else:
            what = f"exited with status {rc} without an answer"
        # faulthandler lists the innermost frame first; else the last line said most
        frames = [ln.strip() for ln in tail if ln.strip().startswith("File ")]
        where = frames[0] if frames else (tail[-1].strip() if tail else "")
        return what + (f" ({where})" if where else "")

    def call(self, fn: Callable, *args):
        """``fn(*args)`` in the child.

        Raises
        ------
        PlantCrash
            The child died on the call and on each retry.
        Exception
            What ``fn`` raised in the child.
        """
        import cloudpickle
        request = cloudpickle.dumps((fn, args))
        deaths = []
        for _ in range(1 + self.retries):
            if self.proc is None:
                self._start()
            answer = None
            try:
                write_message(self.proc.stdin, Op.CALL, request)
                answer = read_message(self.proc.stdout)
            except (BrokenPipeError, OSError):
                pass
            if answer is None:
                deaths.append(self._died())
                continue
            ok, value = cloudpickle.loads(answer[1])
            if ok:
                return value
            raise restore(value)
        name = getattr(fn, "__name__", "call")
        raise PlantCrash(name, f"the isolated process died on {len(deaths)} tries: "
                         + "; ".join(deaths))

    def close(self) -> None:
        """Stop the child (it also ends by itself when this process goes)."""
        if self.proc is not None:
            try:
                self.proc.stdin.close()
                self.proc.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait()
            self._stderr.close()
            self.proc = self._stderr = None


_local = threading.local()


def isolated(fn: Callable, *args):
    """``fn(*args)`` in this thread's :class:`Isolator` (one child per worker thread,
    kept for the next call); see :meth:`Isolator.call`."""
    iso = getattr(_local, "isolator", None)
    if iso is None:
        iso = _local.isolator = Isolator()
    return iso.call(fn, *args)
