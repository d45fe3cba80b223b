"""Shared fixtures: the default compare-models suite, run once for the tests that read it.
The tests folder is on the path for its helper modules (fault FMUs, ...)."""

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))


@pytest.fixture(scope="session", autouse=True)
def _own_run_cache(tmp_path_factory):
    """compare-models' cache of runs (the command line's default) in a folder of the
    session's, never the user's: every test starts without one."""
    old = os.environ.get("COSIM_CACHE_DIR")
    os.environ["COSIM_CACHE_DIR"] = str(tmp_path_factory.mktemp("run-cache"))
    yield
    if old is None:
        os.environ.pop("COSIM_CACHE_DIR", None)
    else:
        os.environ["COSIM_CACHE_DIR"] = old


@pytest.fixture(scope="session")
def default_suite(tmp_path_factory):
    """The built-in suite on two workers, the physical ball included, with its files
    written (``default_suite.out_dir``): what ``python -m cosim compare-models`` makes."""
    from cosim.studies.compare import compare_models
    out = tmp_path_factory.mktemp("compare-models")
    c = compare_models(jobs=2, out_dir=str(out))
    c.out_dir = out
    return c


#: the folders of the tests, each a marker: ``pytest -m unit`` (by subpackage of the
#: project, tests/unit/<subpackage>), ``-m integration`` (the project as a whole: its
#: layers, doctests, examples), ``-m validation`` (against the papers' equations and
#: experiments and against peers: the Reference-FMUs' own results, Exudyn)
KINDS = ("unit", "integration", "validation")


def pytest_collection_modifyitems(config, items):
    """Each test marked by its folder; under pytest-xdist (``-n``) the tests that read
    the suite run share one worker, so the suite runs once."""
    here = os.path.dirname(os.path.abspath(__file__))
    for item in items:
        kind = os.path.relpath(str(item.fspath), here).split(os.sep)[0]
        if kind in KINDS:
            item.add_marker(getattr(pytest.mark, kind))
        if "default_suite" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("default-suite"))
