"""Every ``Examples`` section in the package runs, as written (doctest)."""

import doctest
import importlib
import pkgutil

import pytest

import cosim


def _modules():
    names = ["cosim"]
    for info in pkgutil.walk_packages(cosim.__path__, "cosim."):
        if info.name != "cosim.__main__":  # running it is the command line
            names.append(info.name)
    return sorted(set(names))


MODULES = _modules()


def test_the_walk_finds_the_layers():
    for sub in ("cosim", "cosim.core.master", "cosim.studies.compare", "cosim.models.base",
                "cosim.controllers.design", "cosim.fmi.archive", "cosim.plants.registry"):
        assert sub in MODULES


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    tests = [t for t in finder.find(module, name) if t.examples]
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for t in tests:
        runner.run(t)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples in {name} failed"
