"""Representative extremes of the model's range (the full grid is validation/stability.py): each
converges to the exact uniform state of the discretised tube, or stops with a clear message."""

import math

import pytest

import compfem as cf
from compfem.hoop import polygon_pressure_kpa
from compfem.sweep import hoop_tangent_n_per_mm

RINGS = dict(length_mm=12.0, helices=0)  # ring courses, axial DOFs held: the uniform state is exact


def _tolerance(fabric, perimeter_mm, res):
    """What the solver's tolerances allow: a radius error of gap_rtol R moves p by
    (dln N/dln lambda - 1) gap_rtol; the force residual adds about rtol."""
    lam = perimeter_mm / fabric.zone.initial_perimeter_mm
    state = cf.uniform_state(fabric, perimeter_mm, extrapolate="linear")
    log_slope = lam * hoop_tangent_n_per_mm(fabric, perimeter_mm) / state.hoop_tension_n_per_mm
    return 2 * (abs(log_slope) + 1) * res.report["gap_tolerance_mm"] / res.leg.radius_mm + 10 * res.report["rtol"]


def _check(fabric, perimeter_mm, **solver):
    res = cf.solve(fabric, cf.Cylinder(perimeter_mm), **solver)
    exact = polygon_pressure_kpa(fabric, perimeter_mm, extrapolate=solver.get("extrapolate"))
    assert math.isfinite(res.mean_pressure_kpa)
    assert res.mean_pressure_kpa == pytest.approx(exact, rel=_tolerance(fabric, perimeter_mm, res))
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
    assert res.report["gap_error_mm"] <= res.report["gap_tolerance_mm"]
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


def test_quality_presets_agree_to_their_tolerance():
    fabric = cf.Fabric(cf.Zone(60.0, 1.0, **RINGS))
    exact = polygon_pressure_kpa(fabric, 80.0)
    errors = {}
    for quality in ("fast", "default", "accurate"):
        res = cf.solve(fabric, cf.Cylinder(80.0), quality=quality)
        errors[quality] = abs(res.mean_pressure_kpa / exact - 1)
        assert errors[quality] <= _tolerance(fabric, 80.0, res)
    assert errors["accurate"] <= errors["default"] <= errors["fast"]
    with pytest.raises(cf.InputError, match="quality"):
        cf.solve(fabric, cf.Cylinder(80.0), quality="best")
