"""Run independent jobs serially, on local workers or on a Dask cluster, with a progress bar.

Jobs are plain data (a scenario name, a grid point), so a worker rebuilds what it runs;
the results come back in the order of the jobs, whatever the number of workers. The
work is done by :class:`cosim.studies.engine.Engine`; this is its list-in, list-out form
for compare-models and validity-map.
"""

from __future__ import annotations

from cosim.studies.engine import Engine, resolve_jobs

__all__ = ["run_jobs", "TickProgress"]


def run_jobs(fn, jobs: list, workers: int = 1, desc: str = "", progress: bool = True,
             chunksize: int = 1, scheduler: str | None = None) -> list:
    """``[fn(j) for j in jobs]``, in this process (``workers`` = 1), on ``workers`` local
    processes (0: every core) or on the Dask cluster at ``scheduler``; ``chunksize`` > 1
    for many small jobs. The first error of a job is raised."""
    if not jobs:
        return []
    # no more local workers than jobs: each one costs its start and imports
    with Engine(scheduler, min(resolve_jobs(workers), len(jobs))) as engine:
        return engine.map(fn, jobs, chunksize=chunksize, desc=desc, progress=progress)


class TickProgress:
    """A progress bar for one run, fed by Master.run(progress=...) every 100 ticks;
    silent unless the standard error is a terminal."""

    def __init__(self, desc: str):
        import sys
        self.desc, self.bar = desc, None
        self.enabled = sys.stderr.isatty()

    def __call__(self, tick: int, n_end: int) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm
            self.bar = tqdm(total=n_end, desc=self.desc, unit="tick", unit_scale=True)
        self.bar.update(tick - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
