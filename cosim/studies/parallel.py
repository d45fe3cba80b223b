"""Run independent jobs serially or on a local process pool, with a progress bar.

Jobs are plain data (a scenario name, a grid point), so a worker rebuilds what it runs;
the results come back in the order of the jobs, whatever the number of workers.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor


def run_jobs(fn, jobs: list, workers: int = 1, desc: str = "", progress: bool = True,
             chunksize: int = 1) -> list:
    """``[fn(j) for j in jobs]``; ``chunksize`` > 1 for many small jobs."""
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(jobs), desc=desc, unit="run")
    out = []
    try:
        if workers > 1:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                for r in pool.map(fn, jobs, chunksize=chunksize):
                    out.append(r)
                    if bar:
                        bar.update()
        else:
            for j in jobs:
                out.append(fn(j))
                if bar:
                    bar.update()
    finally:
        if bar:
            bar.close()
    return out
