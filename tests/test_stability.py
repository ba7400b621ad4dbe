"""Representative extremes of the model's range (the full grid is validation/stability.py): each
converges to the exact uniform state of the discretised tube, or stops with a clear message."""

import math

import pytest

import compfem as cf
from compfem import gallery
from compfem.hoop import hoop_tangent_n_per_mm, polygon_pressure_kpa
from compfem.solvers.options import SolverOptions

RINGS = dict(length_mm=12.0, helices=0)  # ring courses, axial DOFs held: the uniform state is exact


def _tolerance(fabric, perimeter_mm, *, rtol=SolverOptions.rtol, gap_rtol=SolverOptions.gap_rtol):
    """What the tolerances the test passes allow: a radius error of gap_rtol R moves p by
    (dln N/dln lambda - 1) gap_rtol; the force residual adds about rtol."""
    lam = perimeter_mm / fabric.zone.initial_perimeter_mm
    state = cf.uniform_state(fabric, perimeter_mm, extrapolate="linear")
    log_slope = lam * hoop_tangent_n_per_mm(fabric, perimeter_mm) / state.hoop_tension_n_per_mm
    return 2 * (abs(log_slope) + 1) * gap_rtol + 10 * rtol


def _check(fabric, perimeter_mm, **solver):
    res = cf.solve(fabric, cf.Cylinder(perimeter_mm), **solver)
    exact = polygon_pressure_kpa(fabric, perimeter_mm, extrapolate=solver.get("extrapolate"))
    assert math.isfinite(res.mean_pressure_kpa)
    tolerances = {k: solver[k] for k in ("rtol", "gap_rtol") if k in solver}
    assert res.mean_pressure_kpa == pytest.approx(exact, rel=_tolerance(fabric, perimeter_mm, **tolerances))
    return res


@pytest.mark.parametrize("strain", [0.005, 0.02, 0.6])
def test_leg_just_above_the_fabric_perimeter_and_far_beyond(strain):
    _check(cf.Fabric(cf.Zone(60.0, 1.0, **RINGS)), 60.0 * (1 + strain))


@pytest.mark.parametrize("E, nu", [(1e-5, 0.1), (10.0, 0.1), (0.02, 0.0), (0.02, 0.49)])
def test_membrane_constants_at_the_ends_of_their_range(E, nu):
    zone = cf.Zone(60.0, 1.0, **RINGS)
    _check(cf.Fabric(zone, shell=cf.membrane_law("hencky", E, nu, zone.thickness_mm)), 80.0)


@pytest.mark.parametrize("course_density, P0", [(0.3, 60.0), (3.0, 60.0), (1.0, 400.0)])
def test_course_density_and_fabric_perimeter_extremes(course_density, P0):
    _check(cf.Fabric(cf.Zone(P0, course_density, **RINGS)), 1.3 * P0)


@pytest.mark.parametrize("refine", [2, 4])
def test_refined_meshes(refine):
    _check(cf.Fabric(cf.Zone(60.0, 1.0, **RINGS), refine=refine), 80.0)


@pytest.mark.parametrize("penalty_factor", [1e-2, 1e4])
def test_contact_penalty_over_six_decades(penalty_factor):
    res = _check(cf.Fabric(cf.Zone(60.0, 1.0, **RINGS)), 80.0, penalty_factor=penalty_factor)
    assert res.report["gap_error_mm"] <= SolverOptions.gap_rtol * cf.Cylinder(80.0).radius_mm
    if penalty_factor < 10:
        assert res.report["final_penalty_factor"] > penalty_factor  # raised where Uzawa stalled


def test_past_the_yarn_data_is_an_error_naming_the_range_unless_extrapolated():
    fabric = cf.Fabric(cf.Zone(60.0, 1.0, **RINGS))
    C = 60.0 * (1 + fabric.yarn.max_strain) + 2.0
    with pytest.raises(cf.YarnStrainOutOfRange, match=r"data range \[0, 1\.09"):
        cf.solve(fabric, cf.Cylinder(C))
    res = _check(fabric, C, extrapolate="linear")
    assert res.extrapolated and res.summary()["extrapolated"] is True


@pytest.mark.parametrize("bad", [dict(rtol=0.0), dict(rtol=float("nan")), dict(penalty_factor=-1.0),
                                 dict(max_newton=-1), dict(gap_rtol=1.0), dict(bogus=1)])
def test_impossible_solver_options_are_input_errors(bad):
    with pytest.raises(cf.InputError):
        cf.solve(cf.Fabric(cf.Zone(60.0, 1.0, **RINGS)), cf.Cylinder(80.0), **bad)


def test_tighter_tolerances_converge_onto_the_exact_state():
    """Loose, default and tight tolerances each land within what they allow, the tighter no further off."""
    fabric = gallery.ring_tube()
    exact = polygon_pressure_kpa(fabric, 80.0)
    errors = []
    for rtol, gap_rtol in ((1e-5, 1e-3), (1e-8, 1e-6), (1e-10, 1e-8)):
        res = cf.solve(fabric, cf.Cylinder(80.0), rtol=rtol, gap_rtol=gap_rtol)
        errors.append(abs(res.mean_pressure_kpa / exact - 1))
        assert errors[-1] <= _tolerance(fabric, 80.0, rtol=rtol, gap_rtol=gap_rtol)
    assert errors[2] <= errors[1] <= errors[0]
