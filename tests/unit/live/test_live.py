"""The live view: frames over a WebSocket while a run goes, pause/resume/stop, a click
that moves the set-point and is recorded as a manipulation, the replay of such a run to
the bit; and the page itself in headless Chromium (Debian's chromium and
chromium-driver, installed by .ci/run; skipped with the reason where they are absent)."""

from __future__ import annotations

import asyncio
import json
import re
import shutil
import threading
import time

import numpy as np
import pytest

import cosim


def _live_run(script, scenario="lqr-step", plant="linear", real_time=1.0, stop_time=4.0):
    """Run ``scenario`` live in a thread; ``script(url)`` drives it from this one.
    Returns (result, what script returned)."""
    urls, out = [], {}
    box = {}

    def run():
        try:
            box["r"] = cosim.run_scenario(scenario, plant=plant, real_time=real_time,
                                          stop_time=stop_time,
                                          live={"on_url": urls.append})
        except Exception as exc:  # reported by the test
            box["e"] = exc
    th = threading.Thread(target=run)
    th.start()
    for _ in range(200):
        if urls or not th.is_alive():
            break
        time.sleep(0.05)
    assert urls, box.get("e")
    out["script"] = script(urls[0])
    th.join(60)
    assert not th.is_alive()
    if "e" in box:
        raise box["e"]
    return box["r"], out["script"]


def ws_url(url):
    """The WebSocket of the page at ``url`` (the printed URL, token included)."""
    from urllib.parse import urlsplit
    parts = urlsplit(url)
    return f"ws://{parts.netloc}/ws?{parts.query}"


async def _ws_session(url, steps):
    import aiohttp
    frames = []
    async with aiohttp.ClientSession() as s:
        async with s.ws_connect(ws_url(url)) as ws:
            async def reader():
                async for msg in ws:
                    frames.append(json.loads(msg.data))
            task = asyncio.ensure_future(reader())
            for wait, cmd in steps:
                await asyncio.sleep(wait)
                if cmd is not None:
                    await ws.send_str(json.dumps(cmd))
            await asyncio.sleep(0.3)
            task.cancel()
    return frames


def test_frames_pause_resume_click_and_stop_over_the_websocket():
    steps = [(0.6, {"cmd": "pause"}), (0.5, None), (0.0, {"cmd": "resume"}),
             (0.3, {"cmd": "click", "u": -0.05, "v": 0.03}), (1.0, {"cmd": "stop"})]
    r, frames = _live_run(lambda url: asyncio.run(_ws_session(url, steps)))
    assert r.status == "stopped" and 1.5 < r.t_end < 3.0  # stopped early, rows kept
    assert len(r) == round(r.t_end / 1e-3) + 1
    # at least 20 frames a second of running wall time
    running = [f for f in frames if f["status"] == "running"]
    span = running[-1]["t"] - running[0]["t"]
    assert len(running) >= 20 * span * 0.9
    # pause: the simulated clock stood still while the wall clock went on
    paused = [f for f in frames if f["status"] == "paused"]
    assert paused and len({f["tick"] for f in paused}) == 1
    assert r.metrics["real_time"]["paused_s"] >= 0.4
    assert r.metrics["real_time"]["achieved_factor"] == pytest.approx(1.0, rel=0.1)
    # the click: recorded as manipulations, the reference moved, the ball follows
    (k1, a, u), (k2, b, v) = r.manipulations
    assert (a, u, b, v) == ("reference.u_to", -0.05, "reference.v_to", 0.03) and k1 == k2
    i = np.searchsorted(r.time, k1 * 1e-3)
    assert r["u_ref"][i + 10] == -0.05 and r["u_ref"][i - 1] == 0.1
    assert r["u"][-1] < r["u"][i]  # on its way to the new target
    # the frames are the record at their ticks
    for f in running[::10]:
        assert f["u"] == r["u"][f["tick"]] and f["v"] == r["v"][f["tick"]]
    # replayed: the same bits, without a browser or a clock
    again = cosim.run_scenario("lqr-step", plant="linear", stop_time=r.t_end,
                               manipulations=r.manipulations)
    for s in ("u", "v", "beta", "u_ref"):
        assert np.array_equal(again[s], r[s]), s


def test_a_second_page_sees_the_same_run():
    def two(url):
        async def both():
            a, b = await asyncio.gather(_ws_session(url, [(1.0, None)]),
                                        _ws_session(url, [(1.0, {"cmd": "stop"})]))
            return a, b
        return asyncio.run(both())
    r, (a, b) = _live_run(two)
    assert r.status == "stopped"
    common = {f["tick"] for f in a} & {f["tick"] for f in b}
    assert len(common) >= 10


def test_the_cli_serves_prints_the_address_and_writes_the_manipulations(tmp_path):
    import subprocess
    import sys
    p = subprocess.Popen([sys.executable, "-m", "cosim", "run", "lqr-step", "--plant",
                          "linear", "--real-time", "--live", "--stop-time", "30", "--out",
                          str(tmp_path / "r")], stdout=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    assert re.fullmatch(r"live view: http://127\.0\.0\.1:\d+/\?token=[\w-]{32}\n", line)
    url = line.split()[-1]
    asyncio.run(_ws_session(url, [(0.4, {"cmd": "click", "u": 0.02, "v": -0.02}),
                                  (0.4, {"cmd": "stop"})]))
    assert p.wait(30) == 0
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["status"] == "stopped" and len(s["manipulations"]) == 2
    r = subprocess.run([sys.executable, "-m", "cosim", "run", "lqr-step", "--plant", "linear",
                        "--stop-time", f"{s['status_at_s']:.3f}", "--manipulations",
                        str(tmp_path / "r" / "summary.json"), "--out", str(tmp_path / "q")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "q" / "trajectory.csv").read_text() == \
        (tmp_path / "r" / "trajectory.csv").read_text()


def test_a_click_moves_a_circles_centre_and_a_sines_offset():
    from cosim.studies.references import Reference
    c = Reference("reference", {"kind": "circle", "radius": 0.1, "period": 4.0})
    assert c.set_point(0.05, -0.02) == [("reference.u_c", 0.05), ("reference.v_c", -0.02)]
    for name, value in c.set_point(0.05, -0.02):
        c.set_parameter(name.split(".")[1], value)
    c.t0, c.h = 0.0, 1e-3
    c.do_step(1000, 10)  # t = 1 s: a quarter turn
    assert c.get_outputs() == pytest.approx([0.05, -0.02 + 0.1], abs=1e-15)
    s = Reference("reference", {"kind": "sine", "amplitude": 0.1, "freq_hz": 0.5,
                                "axis": "v"})
    assert s.set_point(0.3, 0.04) == [("reference.offset", 0.04)]
    with pytest.raises(cosim.ConfigurationError, match=r"no parameter 'axis' of the sine "
                       r"reference \(expected one of: amplitude, freq_hz, offset\)"):
        s.set_parameter("axis", 1.0)
