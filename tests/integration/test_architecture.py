"""The layers of docs/architecture.md, as import-linter contracts in pyproject.toml.

import-linter's graph builder walks the folder of the ``cosim`` package; in the checkout
``models/`` and ``controllers/`` live beside it (setuptools maps them onto
``cosim.models`` and ``cosim.controllers``), and ``cosim/models``, ``cosim/controllers``
are symbolic links to them, so that the graph has them where the installed package does.
``lint-imports`` in the checkout checks the real tree; a forbidden import in a copy of it
shows that the contracts do break.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LINT = Path(sys.executable).with_name("lint-imports")


def _stage(dest: Path) -> Path:
    """A copy of the package (the linked models/ and controllers/ copied in as folders)."""
    shutil.copytree(ROOT / "cosim", dest / "cosim",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return dest


def _lint(tree: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    return subprocess.run([str(LINT), str(ROOT / "pyproject.toml"), "--no-cache"],
                          cwd=tree, env=env, capture_output=True, text=True, timeout=120)


def test_the_import_contracts_are_kept_in_the_checkout():
    for link, target in (("models", "models"), ("controllers", "controllers")):
        assert (ROOT / "cosim" / link).resolve() == (ROOT / target).resolve()
    r = _lint(ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "4 kept, 0 broken" in r.stdout


@pytest.mark.parametrize("where, line, contract", [
    ("cosim/core/master.py", "import fmpy", "The core needs neither FMI"),
    ("cosim/models/ball.py", "import cosim.studies.compare", "Models and controllers use"),
    ("cosim/controllers/design.py", "from cosim.plants import registry",
     "Models and controllers use"),
    ("cosim/blocks/servo.py", "import cosim.fmi.archive", "Layers: cli > studies"),
    ("cosim/core/coupling.py", "import cosim.core.run", "The core: master > run"),
])
def test_a_forbidden_import_breaks_a_contract(tmp_path, where, line, contract):
    tree = _stage(tmp_path)
    path = tree / where
    path.write_text(path.read_text() + f"\n{line}  # a forbidden import\n")
    r = _lint(tree)
    assert r.returncode == 1
    broken = [ln for ln in r.stdout.splitlines() if ln.endswith("BROKEN")]
    assert len(broken) >= 1 and any(ln.startswith(contract) for ln in broken), r.stdout


def test_import_cosim_is_light():
    code = ("import sys, time; t = time.perf_counter(); import cosim; "
            "dt = time.perf_counter() - t; "
            "print(dt, [m for m in ('exudyn', 'control', 'matplotlib', 'fmpy') "
            "if m in sys.modules])")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    dt, loaded = r.stdout.split(" ", 1)
    assert loaded.strip() == "[]"
    # a property of the import graph, not a speed test: numpy and the core only
    assert float(dt) < 1.0


def test_every_public_name_is_documented():
    import cosim
    for name in cosim.__all__:
        obj = getattr(cosim, name)
        if name in ("controllers", "models", "SCENARIOS", "PLANTS"):
            continue
        doc = obj.__doc__ or ""
        assert doc.strip(), name
        if callable(obj) and name[0].islower() or name in ("Master", "Result",
                                                           "FunctionBlock", "PlateServo"):
            for section in ("Parameters", "Returns" if name[0].islower() else "Examples"):
                assert section in doc, (name, section)
