"""The README's Python example and the scripts in examples/ run as a user runs them."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _readme_api_block() -> str:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Python API", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1
    return blocks[0]


def test_readme_closed_loop_runs_and_settles(tmp_path):
    code = _readme_api_block()
    assert 15 <= len(code.strip().splitlines()) <= 30   # "about 20 lines"
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    u_end = float(re.search(r"u\(3 s\) = (\S+) m", r.stdout).group(1))
    assert abs(u_end) < 2e-3        # from 0.1 m: the PD loop brings the ball to the centre
    assert (tmp_path / "pd.png").stat().st_size > 5000


@pytest.mark.parametrize("script", ["own_controller.py", "swap_in_fmu.py",
                                    "compare_as_data.py"])
def test_example_runs(script, tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / script)], cwd=tmp_path,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    if script == "own_controller.py":
        settle = [float(x) for x in re.findall(r"settling (\S+) s", r.stdout)]
        assert len(settle) == 2 and all(0.5 < s < 4.0 for s in settle)
    if script == "compare_as_data.py":
        assert "lqr-step (reference full)" in r.stdout and "plate-step" in r.stdout
        assert r.stdout.count(" max deviation ") == 6
        # the plate step throws the ball: the full model's own motion says so
        assert "slipped at t = 0.05" in r.stdout.split("plate-step")[1]
