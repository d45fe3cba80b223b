"""An FMU from elsewhere as the plant of a closed loop, by path, its variables mapped.

Here the "other exporter" is this project's own build of the reduced model, copied to a
file of its own; with a third-party FMU, name its variables in ``mapping``
(``{ours: theirs}``) where they differ from ours (u, v, alpha, alpha_dot, ...).
"""

import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

import cosim
from cosim.models.fmu.build import build

if __name__ == "__main__":
    user_fmu = Path(tempfile.mkdtemp()) / "their_plant.fmu"
    shutil.copy(build("reduced", "2.0").path, user_fmu)
    theirs = cosim.run_scenario("lqr-step", plant=str(user_fmu), mapping={"u": "u", "v": "v"})
    ours = cosim.run_scenario("lqr-step", plant="reduced")
    dev = np.hypot(theirs["u"] - ours["u"], theirs["v"] - ours["v"]).max()
    print(f"the FMU and the Python reduced model differ by at most {dev:.2e} m")
    sys.exit(0 if dev < 1e-9 else 1)
