"""Discrete state feedback u = -K x + k0 r per plate axis (Rentsch eq 4.9).

Sampled at its period (e.g. 10 ms): at t_k it reads position, velocity and reference
of both axes and holds alpha_cmd (v axis) and beta_cmd (u axis) until the next sample.
"""

from __future__ import annotations

from cosim.core.component import Component


class StateFeedback(Component):
    feedthrough = True
    inputs = ("u", "u_dot", "v", "v_dot", "u_ref", "v_ref")
    outputs = ("alpha_cmd", "beta_cmd")

    def __init__(self, K_u, k0_u, K_v, k0_v, name: str = "controller"):
        self.name = name
        self.K_u, self.k0_u = tuple(map(float, K_u)), float(k0_u)
        self.K_v, self.k0_v = tuple(map(float, K_v)), float(k0_v)
        self.w = [0.0] * 6
        self._y = [0.0, 0.0]

    def set_inputs(self, values):
        self.w = values

    def do_step(self, tick, n):
        u, ud, v, vd, ur, vr = self.w
        alpha = -(self.K_v[0] * v + self.K_v[1] * vd) + self.k0_v * vr
        beta = -(self.K_u[0] * u + self.K_u[1] * ud) + self.k0_u * ur
        self._y = [alpha, beta]

    def get_outputs(self):
        return self._y
