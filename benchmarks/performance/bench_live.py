"""Real-time pacing and the live view's cost, in one run.

1. **Drift:** ``lqr-step`` on ``linear`` paced at real time for ``--seconds`` (60 by
   default): the wall clock at the end against the simulated one, late ticks, CPU time.
2. **Live view cost:** ``lqr-step`` on ``fmu:reduced``, unpaced, with and without the live
   view attached and a WebSocket client connected (receiving every frame), alternating,
   best of ``--repeat``: the per-step ratio (target <= 1.10).
3. **The heavy plant:** ``lqr-step`` on ``exudyn``: its unpaced real-time factor (the
   margin real time has), then paced at real time with the live view and a client: late
   ticks and the achieved factor.

Run:  .venv/bin/python -m benchmarks.performance.bench_live [--seconds 60] [--repeat 3]
Writes results/benchmarks/live.json.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import threading
import time
from benchmarks.performance import description


def _client(url, stop: threading.Event, count: list):
    """A WebSocket client that reads every frame until ``stop``."""
    import aiohttp

    async def main():
        async with aiohttp.ClientSession() as s:
            async with s.ws_connect(url.replace("http", "ws") + "ws") as ws:
                while not stop.is_set():
                    try:
                        await asyncio.wait_for(ws.receive(), 0.2)
                        count[0] += 1
                    except asyncio.TimeoutError:
                        pass
    asyncio.run(main())


def _run(plant: str, stop_time: float, real_time=None, live=False):
    import cosim
    urls, frames, stop, threads = [], [0], threading.Event(), []

    def on_url(url):
        urls.append(url)
        th = threading.Thread(target=_client, args=(url, stop, frames), daemon=True)
        th.start()
        threads.append(th)
        time.sleep(0.5)  # the client connected before the run starts
    w0, c0 = time.perf_counter(), time.process_time()
    r = cosim.run_scenario("lqr-step", plant=plant, stop_time=stop_time,
                           real_time=real_time, live={"on_url": on_url} if live else None)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    stop.set()
    for th in threads:
        th.join(5)
    return r, wall, cpu, frames[0]


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default="results/benchmarks/live.json")
    args = ap.parse_args(argv)
    out = {}
    r, wall, cpu, _ = _run("linear", args.seconds, real_time=1.0)
    rt = r.metrics["real_time"]
    loop_wall = r.t_end / rt["achieved_factor"]
    out["drift"] = {"simulated_s": r.t_end, "loop_wall_s": loop_wall,
                    "end_drift_s": loop_wall - r.t_end, "late_ticks": rt["late_ticks"],
                    "max_lateness_s": rt["max_lateness_s"], "cpu_s": cpu, "wall_s": wall}
    best = {"bare": None, "live": None}
    frames = 0
    for _ in range(args.repeat):
        for key, live in (("bare", False), ("live", True)):
            r, wall, cpu, n = _run("fmu:reduced", 10.0, live=live)
            per = r.wall_s / len(r)
            best[key] = per if best[key] is None else min(best[key], per)
            if live:
                frames = n
    out["live_cost"] = {"us_per_step": {k: v * 1e6 for k, v in best.items()},
                        "ratio": best["live"] / best["bare"], "frames_received": frames}
    r, wall, cpu, _ = _run("exudyn", 5.0)
    free = r.t_end / r.wall_s
    r, wall, cpu, n = _run("exudyn", 5.0, real_time=1.0, live=True)
    rt = r.metrics["real_time"]
    out["exudyn"] = {"unpaced_real_time_factor": free, "paced_live": rt,
                     "frames_received": n}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(out, fh, indent=2)
    print(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
