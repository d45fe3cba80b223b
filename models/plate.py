"""The plate's edge: a ball that leaves it, and what became of a run on it.

:class:`BallOffPlate` is the one error every plant raises when the ball is past a
half-size (:func:`ensure_on_plate`, so the message, the variable and the time are the
same whoever detects it); :data:`STATUSES` the statuses of a run of the ball on the
plate, the core's and the plate's own.
"""

from __future__ import annotations

from cosim.core.errors import SimulationError
from cosim.core.result import STATUSES as RUN_STATUSES

__all__ = ["BallOffPlate", "STATUSES", "ensure_on_plate"]

#: what became of a run on the plate: the core's statuses, the ball leaving the plate
#: ("off-plate"), and the first loss of contact or slip the physical ball reports
STATUSES = RUN_STATUSES + ("off-plate", "contact-lost", "slip")


class BallOffPlate(SimulationError):
    """The ball left the plate's half-sizes."""

    status = "off-plate"


def ensure_on_plate(component: str, position, half_sizes, time: float) -> None:
    """Raise :class:`BallOffPlate` when the ball is past a plate edge.

    The one check every plant makes (analytic, multibody, FMU), so that the message,
    the variable and the time are the same whoever detects it.

    Parameters
    ----------
    component : str
        The plant's name.
    position : sequence of (name, value)
        The ball's coordinates on the plate (m), e.g. ``(("u", u), ("v", v))``.
    half_sizes : sequence of float
        The plate's half-sizes along the same coordinates (m; ``inf``: unbounded).
    time : float
        The time of the state (s).
    """
    for (var, val), half in zip(position, half_sizes):
        if not abs(val) <= half:
            raise BallOffPlate(component, f"ball left the plate at {var}={val:.4f} m",
                               variable=var, time=time,
                               expected=f"|{var}| <= {half} m")
