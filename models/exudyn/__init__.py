"""The multibody ball on plate in Exudyn (installed as ``cosim.models.exudyn``).

The plant every simpler model is measured against: a rigid sphere rolling without slip
on a rigid plate, with spin about the plate normal and the full coupling of ball and
plate. Two configurations share one builder (``builder.py``):

* ``make_exudyn_plant(params)`` -- kinematic, Rentsch's robot (§3.2): the plate turns by
  alpha about the fixed x axis, then by beta about the turned v axis, about a pivot in
  the plate surface at distance d from the plate origin along v. Inputs alpha,
  alpha_dot, alpha_ddot, beta, beta_dot, beta_ddot.
* ``make_exudyn_ker_plant(params)`` -- force-driven, Ker et al. §IV: the plate with Table 1
  inertias on a central pivot, driven by the actuator forces F1 at (0.225 m, 0) and F2 at
  (0, 0.185 m), loaded by the ball. Inputs F1, F2. Gimbal: theta_y about the fixed x
  axis, then theta_x about the turned y axis, with the sign that makes a positive theta_x
  lift the +x edge (the plate height at (x, y) is x sin(theta_x) cos(theta_y)
  + y sin(theta_y), Ker's x sin(theta_x) + y sin(theta_y) to second order).

Both are components of the master (no feedthrough) stepped in communication steps of
whole ticks; the solver is initialised once per run. Outputs: see
:class:`~cosim.models.exudyn.plant.ExudynBallPlate`. Exudyn is imported only when a plant
is set up, so ``import cosim.models`` never needs it. No renderer is started.

``params`` (values may be numbers or the strings of ``--set KEY=VALUE``):

* ball: ``ball.m`` (kg), ``ball.r`` (m), ``ball.hollow`` (true/false), ``ball.J`` (kg m^2,
  overrides the solid/shell inertia); defaults as cosim.models.Ball() (kinematic) and
  Ker's 85 g, 25 mm solid ball (force-driven);
* initial state relative to the plate: ``u0``, ``v0`` (m), ``u_dot0``, ``v_dot0`` (m/s),
  ``omega_w0`` (rad/s, spin relative to the plate's normal rate); kinematic: the initial
  plate angles and rates are the inputs at t = 0; Ker: ``theta_x0``, ``theta_y0`` (rad),
  ``theta_x_dot0``, ``theta_y_dot0`` (rad/s);
* geometry: ``d`` (m, kinematic only), ``plate.half_u``, ``plate.half_v`` (m; default
  unbounded for the kinematic plant, Table 1's 0.192 m and 0.1515 m for Ker's),
  ``g`` (m/s^2); Ker only: ``plate.J_px``, ``plate.J_py`` (kg m^2, Table 1) and
  ``plate.J_pz`` (about the plate normal, default J_py, which makes the plate's kinetic
  energy exactly Ker's);
* contact: ``contact.mu`` (Coulomb coefficient, default 0.4, ``inf``: no sliding); these
  plants keep the ball rolling and only expose it as ``contact_mu`` for the run
  summaries (the friction demand |F_t| / F_n of their outputs against it);
  ``exudyn-contact`` and ``exudyn-contact-ker`` (contact.py, contact_ker.py) slide with it;
* solver: ``solver.substeps`` (solver steps per tick, default 1), ``solver.spectral_radius``
  (generalized-alpha rho_inf, default 0.9), ``solver.tolerance`` (Newton's relative
  tolerance, default 1e-10; the absolute one is 1/100 of it).

Unknown keys raise cosim.core.errors.ConfigurationError.
"""

from __future__ import annotations

import math

from cosim.core.errors import ConfigurationError
from cosim.core.settings import check_keys, parse_float, parse_int
from cosim.models.ball import BALL_KEYS, G, Ball
from cosim.models.contact import MU_DEFAULT, MU_KEY, parse_contact_mu
from cosim.models.ker import KER_BALL, KerParams

from .plant import KER_OUTPUTS, KINEMATIC_OUTPUTS, ExudynBallPlate, PlantSpec, SolverOptions

SOLVER_KEYS = ("solver.substeps", "solver.spectral_radius", "solver.tolerance")
PLATE_IC = ("u0", "v0", "u_dot0", "v_dot0", "omega_w0")
KER_IC = ("theta_x0", "theta_y0", "theta_x_dot0", "theta_y_dot0")
KINEMATIC_KEYS = BALL_KEYS + PLATE_IC + ("d", "g", "plate.half_u", "plate.half_v") + SOLVER_KEYS
KER_KEYS = (BALL_KEYS + PLATE_IC + KER_IC + ("g", "plate.half_u", "plate.half_v",
            "plate.J_px", "plate.J_py", "plate.J_pz") + SOLVER_KEYS)


def _common(params, allowed, name, default_ball):
    params = dict(params or {})
    check_keys(params, allowed, name)
    num = {k: parse_float(k, v, name) for k, v in params.items()
           if k not in ("ball.hollow", "solver.substeps")}
    ball = Ball.from_settings(params, default_ball, name)
    opts = SolverOptions()
    if "solver.substeps" in params:
        opts.substeps = parse_int("solver.substeps", params["solver.substeps"], name)
    if "solver.spectral_radius" in num:
        opts.spectral_radius = num["solver.spectral_radius"]
    if "solver.tolerance" in num:
        opts.newton_relative = num["solver.tolerance"]
        opts.newton_absolute = 1e-2 * num["solver.tolerance"]
    opts.check(name)
    for k, v in num.items():
        if not math.isfinite(v) and not k.startswith("plate.half"):
            raise ConfigurationError(name, f"{k}={v!r}", variable=k, expected="a finite number")
    return params, num, ball, opts


def _half_sizes(name, num, default):
    hs = (num.get("plate.half_u", default[0]), num.get("plate.half_v", default[1]))
    for key, v in zip(("plate.half_u", "plate.half_v"), hs):
        if not v > 0:
            raise ConfigurationError(name, f"{key}={v!r}", variable=key,
                                     expected="a positive half-size in m (inf: unbounded)")
    return hs


def make_exudyn_plant(params: dict | None = None, name: str = "plant",
                      initial_inputs: dict | None = None) -> ExudynBallPlate:
    """The kinematically driven multibody plant (Rentsch's gimbal); see the module doc."""
    params = dict(params or {})
    mu = parse_contact_mu(params.pop(MU_KEY, MU_DEFAULT), name)
    params, num, ball, opts = _common(params, KINEMATIC_KEYS, name, Ball())
    spec = PlantSpec(mode="kinematic", ball=ball, g=num.get("g", G), d=num.get("d", 0.0),
                     half_sizes=_half_sizes(name, num, (math.inf, math.inf)),
                     initial={k: num.get(k, 0.0) for k in PLATE_IC}, solver=opts)
    return ExudynBallPlate(spec, name=name, initial_inputs=initial_inputs, contact_mu=mu)


def make_exudyn_ker_plant(params: dict | None = None, name: str = "plant",
                          initial_inputs: dict | None = None) -> ExudynBallPlate:
    """The force-driven multibody plant (Ker's actuators and Table 1); see the module doc."""
    params = dict(params or {})
    mu = parse_contact_mu(params.pop(MU_KEY, MU_DEFAULT), name)
    params, num, ball, opts = _common(params, KER_KEYS, name, KER_BALL)
    table = KerParams()
    ker = KerParams(J_px=num.get("plate.J_px", table.J_px), J_py=num.get("plate.J_py", table.J_py))
    for key, v in (("plate.J_px", ker.J_px), ("plate.J_py", ker.J_py),
                   ("plate.J_pz", num.get("plate.J_pz", 1.0))):
        if not v > 0:
            raise ConfigurationError(name, f"{key}={v!r}", variable=key,
                                     expected="a positive moment of inertia")
    spec = PlantSpec(mode="ker", ball=ball, g=num.get("g", G), ker=ker,
                     J_pz=num.get("plate.J_pz"),
                     half_sizes=_half_sizes(name, num, (table.half_x, table.half_y)),
                     initial={k: num.get(k, 0.0) for k in PLATE_IC + KER_IC}, solver=opts)
    return ExudynBallPlate(spec, name=name, initial_inputs=initial_inputs, contact_mu=mu)


__all__ = ["make_exudyn_plant", "make_exudyn_ker_plant", "ExudynBallPlate", "PlantSpec",
           "SolverOptions", "KINEMATIC_OUTPUTS", "KER_OUTPUTS",
           "KINEMATIC_KEYS", "KER_KEYS"]
