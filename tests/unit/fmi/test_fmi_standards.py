"""FMI 2.0 and 3.0 as two adapters (cosim.fmi.standards), chosen once per FMU file."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from cosim.fmi.archive import FMUFile
from helpers import REFERENCE_FMUS
from cosim.fmi.standards import FMI2, FMI3, standard_of

REF = REFERENCE_FMUS


def test_the_adapter_follows_the_model_description():
    assert isinstance(standard_of("2.0"), FMI2) and isinstance(standard_of("3.0"), FMI3)
    assert isinstance(standard_of("3.1"), FMI3)
    for version, cls in (("2", FMI2), ("3", FMI3)):
        path = REF / version / "Dahlquist.fmu"
        if not path.is_file():
            pytest.skip(f"no Reference-FMUs at {path.parent}")
        f = FMUFile(path, "d")
        assert type(f.standard) is cls and f.standard.version.startswith(version)


def test_what_differs_is_said_once_per_standard():
    enum = SimpleNamespace(type="Enumeration")
    assert (FMI2().port_type(enum), FMI3().port_type(enum)) == ("Integer", "Int64")
    text = SimpleNamespace(type="String")
    assert FMI2().port_type(text) is None and FMI3().port_type(text) is None
    assert FMI3().port_type(SimpleNamespace(type="UInt8")) == "UInt8"
    assert FMI2().port_type(SimpleNamespace(type="UInt8")) is None
    # FMI 3's calls count the values of arrays (nValues); FMI 2's do not take it
    assert FMI2().real_args("c", "vr", 2, "buf", 3) == ("c", "vr", 2, "buf")
    assert FMI3().real_args("c", "vr", 2, "buf", 3) == ("c", "vr", 2, "buf", 3)
    # value references: per base type in FMI 2, one space in FMI 3
    assert FMI2().vr_space(SimpleNamespace(type="Boolean")) == "Boolean"
    assert FMI3().vr_space(SimpleNamespace(type="Boolean")) == ""
    assert (FMI2().arrays(), FMI3().arrays()) == (False, True)
    assert FMI3().instantiate_function(me=True) == "fmi3InstantiateModelExchange"
    assert FMI2().instantiate_function(me=True) == "fmi2Instantiate"
