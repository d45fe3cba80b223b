"""Ball parameters (Rentsch Appendix A).

J = 2/5 m r^2 for a solid ball, 2/3 m r^2 for a thin spherical shell ("hollow"),
and c = m r^2 / (m r^2 + J): 5/7 solid, 3/5 hollow (Rentsch eq 4.1 ff.).
"""

from __future__ import annotations

from dataclasses import dataclass

G = 9.81  # m/s^2, the value both seeds use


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
            raise ValueError(f"ball: mass and radius must be positive, got m={self.m}, r={self.r}")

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
