"""Shared fixtures: the default compare-models suite, run once for the tests that read it.
The tests folder is on the path for its helper modules (fault FMUs, ...)."""

import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))


@pytest.fixture(scope="session")
def default_suite(tmp_path_factory):
    """The built-in suite on two workers, the physical ball included, with its files
    written (``default_suite.out_dir``): what ``python -m cosim compare-models`` makes."""
    from cosim.studies.compare import compare_models
    out = tmp_path_factory.mktemp("compare-models")
    c = compare_models(jobs=2, out_dir=str(out))
    c.out_dir = out
    return c


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``-n``), the tests that read the suite run share one worker,
    so the suite runs once."""
    for item in items:
        if "default_suite" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("default-suite"))
