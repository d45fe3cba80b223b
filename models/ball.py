"""Ball parameters (Rentsch Appendix A).

J = 2/5 m r^2 for a solid ball, 2/3 m r^2 for a thin spherical shell ("hollow"),
and c = m r^2 / (m r^2 + J): 5/7 solid, 3/5 hollow (Rentsch eq 4.1 ff.).
"""

from __future__ import annotations

from dataclasses import dataclass

from cosim.core.errors import ConfigurationError
from cosim.core.settings import parse_bool, parse_float

__all__ = ["Ball", "G", "RENTSCH_BALL", "BILLIARD_BALL", "KER_BALL", "BALL_KEYS"]

G = 9.81  # m/s^2, the value both seeds use

#: the settings keys that describe a ball
BALL_KEYS = ("ball.m", "ball.r", "ball.hollow", "ball.J")


@dataclass(frozen=True)
class Ball:
    """A ball of mass ``m`` (kg) and radius ``r`` (m), solid or a thin shell.

    ``J`` (kg m^2) overrides the moment of inertia about a diameter when given;
    otherwise it follows from ``hollow``.
    """

    m: float = 0.01
    r: float = 0.02
    hollow: bool = True
    J_override: float | None = None

    def __post_init__(self):
        if not (self.m > 0 and self.r > 0):
            raise ConfigurationError("ball", f"m={self.m!r} kg, r={self.r!r} m",
                                     variable="ball.m" if not self.m > 0 else "ball.r",
                                     expected="positive mass and radius")
        if self.J_override is not None and not self.J_override > 0:
            raise ConfigurationError("ball", f"J={self.J_override!r} kg m^2",
                                     variable="ball.J", expected="a positive inertia")

    @property
    def J(self) -> float:
        if self.J_override is not None:
            return self.J_override
        return (2.0 / 3.0 if self.hollow else 2.0 / 5.0) * self.m * self.r ** 2

    @property
    def c(self) -> float:
        """c = m r^2 / (m r^2 + J), the rolling factor of Rentsch eq 4.1."""
        mr2 = self.m * self.r ** 2
        return mr2 / (mr2 + self.J)

    def settings(self) -> dict:
        """The ball as settings keys (``ball.m``, ``ball.r``, ``ball.hollow``, ``ball.J``)."""
        out = {"ball.m": self.m, "ball.r": self.r, "ball.hollow": self.hollow}
        if self.J_override is not None:
            out["ball.J"] = self.J_override
        return out

    @classmethod
    def from_settings(cls, settings: dict, default: "Ball | None" = None,
                      component: str = "plant") -> "Ball":
        """The ball that ``settings`` describe, the keys it lacks taken from ``default``.

        Values may be typed (``0.1``, ``False``) or text (``"0.1"``, ``"false"``).
        """
        d = default if default is not None else cls()
        J = settings.get("ball.J", d.J_override)
        return cls(m=parse_float("ball.m", settings.get("ball.m", d.m), component),
                   r=parse_float("ball.r", settings.get("ball.r", d.r), component),
                   hollow=parse_bool("ball.hollow", settings.get("ball.hollow", d.hollow),
                                     component),
                   J_override=None if J is None else parse_float("ball.J", J, component))


#: Rentsch §4.1: the hollow ball of his simulations, 10 g, 20 mm
RENTSCH_BALL = Ball(m=0.01, r=0.02, hollow=True)
#: Rentsch §4.4-4.5: the solid billiard ball of the camera experiments, 100 g, 27 mm
BILLIARD_BALL = Ball(m=0.1, r=0.027, hollow=False)
#: Ker et al. Table 1: 85 g, 25 mm, solid (J from physics; Table 1's J_b is not that of
#: such a ball, see docs/seed-errata.md)
KER_BALL = Ball(m=0.085, r=0.025, hollow=False)
