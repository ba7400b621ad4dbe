"""Solver settings: tolerances and step controls of the static solver (validation/tolerances.py measures
what the tolerances change)."""

from dataclasses import dataclass, fields, replace

from ..errors import InputError, check_positive, check_whole
from ..friction import DEFAULT_SLIP_MM, check_friction


@dataclass(frozen=True)
class SolverOptions:
    """Tolerances and step controls of the static solver (all dimensionless unless named).

    rtol            Newton: |R| <= rtol |f_contact|
    gap_rtol        augmented Lagrangian: |gap| <= gap_rtol * leg radius wherever the contact is active
    penalty_factor  contact penalty over (membrane + yarn stiffness) x area / h^2, per node
    smoothing       half-width of the rounded contact ramp, relative to penalty_factor x median force
    max_newton      Newton iterations per load step and multiplier update
    max_al_updates  multiplier updates per load step
    max_load_cuts   halvings of the load step before giving up
    initial_step    first load step as a fraction of the radius change (halved on failure)
    max_step        largest load step after a cut, as a fraction of the radius change
    step_cap        largest nodal move in one Newton step, in elements
    friction        Coulomb coefficient mu between fabric and leg (default 0: frictionless); with mu > 0 the
                    leg's growth is a history-dependent path (compfem.friction)
    friction_slip_mm  elastic slip distance s0 (mm) of the regularised friction law
    """

    rtol: float = 1e-8
    gap_rtol: float = 1e-6
    penalty_factor: float = 10.0
    smoothing: float = 1e-3
    max_newton: int = 30
    max_al_updates: int = 40
    max_load_cuts: int = 12
    initial_step: float = 1.0
    max_step: float = 0.5
    step_cap: float = 2.0
    friction: float = 0.0
    friction_slip_mm: float = DEFAULT_SLIP_MM

    def __post_init__(self):
        check_positive("rtol", self.rtol, upper=1e-2)
        check_positive("gap_rtol", self.gap_rtol, upper=1e-1)
        check_positive("penalty_factor", self.penalty_factor, upper=1e12)
        check_positive("smoothing", self.smoothing, upper=1.0)
        check_positive("initial_step", self.initial_step, upper=1.0)
        check_positive("max_step", self.max_step, upper=1.0)
        check_positive("step_cap", self.step_cap, upper=1e3)
        check_friction(self.friction)
        check_positive("friction_slip_mm", self.friction_slip_mm, upper=10.0, unit="mm")
        for name in ("max_newton", "max_al_updates", "max_load_cuts"):
            check_whole(name, getattr(self, name), 0)


def solver_options(**overrides):
    """SolverOptions with any field overridden by keyword (None values are ignored)."""
    names = {f.name for f in fields(SolverOptions)}
    unknown = set(overrides) - names
    if unknown:
        raise InputError(f"unknown solver option(s) {sorted(unknown)}; allowed: {sorted(names)}")
    return replace(SolverOptions(), **{k: v for k, v in overrides.items() if v is not None})
