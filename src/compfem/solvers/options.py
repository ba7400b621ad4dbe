"""Solver settings: tolerances and step controls of the static solver (validation/tolerances.py measures
what the tolerances change)."""

from dataclasses import dataclass, fields, replace

from ..errors import InputError, check_positive, check_whole
from ..friction import DEFAULT_SLIP_MM, check_friction


@dataclass(frozen=True)
class SolverOptions:
    """Tolerances and step controls of the static solver.

    Any field can be given to `solve`, `sweep` and the others by keyword.

    Parameters
    ----------
    rtol : float, optional
        Newton: ``|R| <= rtol |f_contact|`` (dimensionless), in (0, 0.01].
    gap_rtol : float, optional
        Augmented Lagrangian: ``|gap| <= gap_rtol * leg radius`` wherever the contact is active
        (dimensionless), in (0, 0.1].
    penalty_factor : float, optional
        Contact penalty over (membrane + yarn stiffness) x area / h^2, per node (dimensionless).
    smoothing : float, optional
        Half-width of the rounded contact ramp, relative to penalty_factor x the median force
        (dimensionless), in (0, 1].
    max_newton : int, optional
        Newton iterations per load step and multiplier update (count).
    max_al_updates : int, optional
        Multiplier updates per load step (count).
    max_load_cuts : int, optional
        Halvings of the load step before giving up (count).
    initial_step : float, optional
        First load step as a fraction of the radius change (dimensionless, halved on failure), in (0, 1].
    max_step : float, optional
        Largest load step after a cut, as a fraction of the radius change (dimensionless), in (0, 1].
    step_cap : float, optional
        Largest nodal move in one Newton step, in elements (dimensionless).
    friction : float, optional
        Coulomb coefficient mu between fabric and leg (dimensionless; default 0: frictionless); with
        mu > 0 the leg's growth is a history-dependent path (`compfem.friction`).
    friction_slip_mm : float, optional
        Elastic slip distance s0 of the regularised friction law (mm).

    Raises
    ------
    InputError
        A field outside its range.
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
