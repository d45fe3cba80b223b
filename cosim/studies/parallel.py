"""Run independent jobs serially, on local workers or on a Dask cluster, with a progress bar.

Jobs are plain data (a scenario name, a grid point), so a worker rebuilds what it runs;
the results come back in the order of the jobs, whatever the number of workers. The
work is done by :class:`cosim.studies.engine.Engine`; this is its list-in, list-out form
for compare-models and validity-map.
"""

from __future__ import annotations

from cosim.studies.engine import Engine, resolve_jobs

__all__ = ["run_jobs"]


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
