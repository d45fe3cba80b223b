"""Watching a run: the GIF has one frame per 1/fps s of simulated time and shows what
happened (a ball in flight drawn hollow)."""

import subprocess
import sys

import numpy as np
from PIL import Image

from cosim.studies.animate import animate


def _record(T=1.0, gap=False):
    t = np.arange(round(T / 1e-3) + 1) * 1e-3
    d = {"time": t, "u": 0.1 * np.cos(t), "v": 0.1 * np.sin(t), "u_ref": 0 * t,
         "v_ref": 0 * t, "alpha": 0.01 * np.sin(3 * t), "beta": 0.01 * np.cos(3 * t)}
    if gap:
        d["gap"] = np.where(t > 0.5, 1e-3, 0.0)
    return d


def test_frames_follow_simulated_time_and_models_overlay(tmp_path):
    path = tmp_path / "a.gif"
    n = animate(str(path), {"one": _record(), "two": _record(gap=True)}, fps=10)
    assert n == 11                       # t = 0, 0.1, ..., 1.0 s
    im = Image.open(path)
    assert im.n_frames == n
    im.seek(0)
    first = np.asarray(im.convert("RGB")).copy()
    im.seek(n - 1)
    last = np.asarray(im.convert("RGB"))
    assert (first != last).any()         # the balls moved, the clock ran


def test_run_animate_writes_the_gif(tmp_path):
    # 1.2 s of the scenario (its step at 0.5 s included): the GIF's frames cost the time
    r = subprocess.run([sys.executable, "-m", "cosim", "run", "lqr-step", "--plant", "linear",
                        "--animate", "--stop-time", "1.2", "--out", "o"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    im = Image.open(tmp_path / "o" / "animation.gif")
    assert im.n_frames == 19             # 1.2 s at 15 frames a second, t = 0 included
