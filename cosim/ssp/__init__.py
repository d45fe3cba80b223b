"""Systems in and out as SSP (System Structure and Parameterization 1.0).

:func:`load_ssp` reads an ``.ssp`` archive or an ``.ssd`` file into a
:class:`~cosim.core.master.Master` (:mod:`cosim.ssp.reader` parses and flattens,
:mod:`cosim.ssp.system` builds and runs); :func:`run_ssp` runs one to files;
:func:`to_ssp` (:mod:`cosim.ssp.writer`) writes a master of FMUs as an archive.
"""

from cosim.ssp.reader import SSPError, System, read_ssp
from cosim.ssp.system import Experiment, load_ssp, output_signals, run_ssp
from cosim.ssp.writer import to_ssp

__all__ = ["load_ssp", "run_ssp", "to_ssp", "read_ssp", "SSPError", "System", "Experiment",
           "output_signals"]
