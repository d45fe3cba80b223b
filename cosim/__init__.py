"""Co-simulation of the ball on a tilting plate.

The master (:mod:`cosim.master`) steps components that follow the small protocol of
:mod:`cosim.component` on an integer tick grid. Analytic models live in
:mod:`cosim.models` (repository folder ``models/``), controllers in
:mod:`cosim.controllers` (folder ``controllers/``).
"""

__version__ = "0.1.0"
