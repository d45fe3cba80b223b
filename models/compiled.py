"""The analytic models' RK4 on their C equations (``compiled.c`` beside this module).

:class:`~cosim.plants.analytic.ModelPlant` integrates a model of :mod:`cosim.models` by
RK4 in Python: four evaluations of its equations a tick, about a hundred instructions a
float operation. Each of these models has a C twin, the equations of its lightweight FMU
(``models/fmu/<model>/model.c``), written term for term as the Python. :func:`stepper`
gives a model's RK4 loop compiled on those equations (a CPython extension per model, built
on first use by :func:`cosim.core.cbuild.python_extension` into ``build/plants`` of the
checkout or ``$COSIM_PLANTS_DIR``): the same bits as the Python loop
(``tests/unit/models/test_compiled_rk4.py`` compares the two), several times faster.
Where it cannot be built, for a model of a class of its own (a subclass may change the
equations) or with ``COSIM_COMPILED_RK4=0``, the Python loop runs.

:func:`kinematic_reaction` is :func:`cosim.models.rentsch_full.kinematic_reaction` on
the full model's C equations, with the same fallback: the contact force the Exudyn
plants report (and the contact plants' rolling test) every step.
"""

from __future__ import annotations

import array
import functools
import logging

from cosim.core.cbuild import switched_on
from cosim.core.errors import ConfigurationError
from cosim.models.ball import G, Ball
from cosim.models.beam import BeamLinear, BeamNonlinear
from cosim.models.ker import KerCoupled, KerDecoupled
from cosim.models.ker_full import KerFull
from cosim.models.linear import RentschDoubleIntegrator, RentschLinear
from cosim.models.rentsch_full import RentschFull, kinematic_reaction as _python_reaction
from cosim.models.rentsch_reduced import RentschReduced

__all__ = ["stepper", "enabled", "Stepper", "kinematic_reaction", "twin_parameters"]

log = logging.getLogger("cosim.models")


def _ball(m) -> dict:
    b = m.ball
    return {"ball.m": b.m, "ball.r": b.r, "ball.hollow": float(b.hollow), "g": m.g, "c": b.c}


def _ker(m) -> dict:
    p = m.plate
    return {**_ball(m), "ball.J": m.ball.J, "plate.J_px": p.J_px, "plate.J_py": p.J_py,
            "actuator.a1": p.a1, "actuator.b1": p.b1, "actuator.a2": p.a2,
            "actuator.b2": p.b2}


#: model class -> (its FMU model, the parameters its equations read, by the FMU's names);
#: the Python models' own c (and J), not the FMU's recomputation of them
_TWINS = {
    RentschFull: ("full", lambda m: {**_ball(m), "d": m.d}),
    RentschReduced: ("reduced", lambda m: {**_ball(m), "d": m.d}),
    RentschLinear: ("linear", lambda m: {**_ball(m), "d": m.d, "r_term": m.r_term}),
    RentschDoubleIntegrator: ("linear", lambda m: {**_ball(m), "d": m.d, "r_term": m.r_term}),
    KerCoupled: ("ker", lambda m: {**_ker(m), "coupled": 1.0}),
    KerDecoupled: ("ker", lambda m: {**_ker(m), "coupled": 0.0}),
    KerFull: ("ker_full", lambda m: {**_ker(m), "plate.J_pz": m.J_pz}),
    BeamNonlinear: ("beam", lambda m: {**_ball(m), "d": m.d, "linear": 0.0}),
    BeamLinear: ("beam", lambda m: {**_ball(m), "d": m.d, "linear": 1.0}),
}


def enabled() -> bool:
    """Whether the compiled RK4 may be used (``COSIM_COMPILED_RK4=0`` refuses it)."""
    return switched_on("COSIM_COMPILED_RK4")


@functools.lru_cache(maxsize=None)
def _module(fmu_model: str):
    from pathlib import Path

    from cosim.core.cbuild import cache_dir, python_extension
    from cosim.models.fmu.build import equations
    name = f"_rk4_{fmu_model}"
    try:
        out_dir = cache_dir("plants", "COSIM_PLANTS_DIR")
        sources, flags = equations(fmu_model, out_dir)
        return python_extension(name, [Path(__file__).with_name("compiled.c"), *sources], out_dir,
                                ["-Wall", f"-DRK4_MODULE={name}", *flags])
    except (ConfigurationError, OSError) as exc:
        log.info("the compiled RK4 of %s is not available (%s): Python integrates it",
                 fmu_model, exc)
        return None


class Stepper:
    """A model's compiled equations: ``step(x, w, triples, steps, s)`` is
    ModelPlant.do_step's loop (the new state as a list), ``derivatives(x, w)`` the
    model's rhs and, for the plate models, ``reaction(x, w)`` its contact force
    (F_n, F_u, F_v); None where the model has none. Pickled as its model (the extension
    is built again, or not, where it is unpickled)."""

    def __init__(self, model, module, p: list):
        # a float64 array: the C reads it at every step by one copy, not float by float
        p = array.array("d", p)
        self.model, self.p = model, p
        self.step = functools.partial(module.step, p)
        self.derivatives = functools.partial(module.derivatives, p)
        self.reaction = (functools.partial(module.reaction, p) if hasattr(module, "reaction")
                         else None)

    def __reduce__(self):
        return stepper, (self.model,)


def twin_parameters(model) -> tuple[str, list] | None:
    """(its FMU model, the values its C equations read, by that FMU's value references)
    of a model of :mod:`cosim.models`; None for a class without a C twin."""
    twin = _TWINS.get(type(model))
    if twin is None:
        return None
    from cosim.models.fmu.build import value_references
    fmu_model, params = twin
    refs = value_references(fmu_model)
    p = [0.0] * len(refs)
    for name, value in params(model).items():
        p[refs[name]] = float(value)
    return fmu_model, p


def stepper(model) -> Stepper | None:
    """The compiled RK4 of ``model`` (a model of :mod:`cosim.models`), or None where there
    is none (see the module's doc)."""
    twin = twin_parameters(model) if enabled() else None
    module = _module(twin[0]) if twin is not None else None
    return None if module is None else Stepper(model, module, twin[1])


def kinematic_reaction(ball: Ball, g: float = G, d: float = 0.0):
    """:func:`cosim.models.rentsch_full.kinematic_reaction` (a function (state, inputs) ->
    (F_n, F_u, F_v), the same bits) on the full model's C equations where they are
    there, else the Python one."""
    c = stepper(RentschFull(ball, d=d, g=g))
    return _python_reaction(ball, g, d) if c is None else c.reaction
