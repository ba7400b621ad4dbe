"""Explicit sliding over the conical lead-in: settles on the static equilibrium; stable step; inputs."""

import json

import numpy as np
import pytest

import compfem as cf
from compfem import gallery
from compfem.cli import main
from compfem.hoop import polygon_pressure_kpa
from compfem.legs import LeadInCylinder
from compfem.solvers.explicit import _SlidingTube, slide
from compfem.contact import default_penalty

# a coarse, short tube: 40 cells round, 8 courses, 12 mm long
SMALL = gallery.small_tube().zone
SHORT_LEG = {"leg_length_mm": 20.0, "cone_length_mm": 8.0}


@pytest.fixture(scope="module")
def small_slide():
    fabric = cf.Fabric(SMALL)
    return fabric, slide(fabric, cf.Cylinder(56.0), progress=False, **SHORT_LEG)


def test_slide_settles_on_the_static_equilibrium(small_slide):
    fabric, res = small_slide
    static = cf.solve(fabric, cf.Cylinder(56.0))
    assert res.converged and res.contact
    assert res.mean_pressure_kpa == pytest.approx(static.mean_pressure_kpa, rel=0.02)
    # the penalty's penetration is the only difference from the exact uniform state of this discrete tube
    exact = polygon_pressure_kpa(fabric, 56.0)
    penetration = res.report["penetration_mm"]
    assert 0 < penetration < 1e-3 * res.leg.radius_mm
    assert abs(res.mean_pressure_kpa / exact - 1) < 5e-3
    r = res.report
    assert r["kinetic_over_strain_energy"] <= 1e-6
    assert r["steps"] > 0 and r["time_step_s"] > 0 and r["min_time_step_s"] <= r["time_step_s"]


def test_the_slides_json_says_whether_the_hoop_balance_applies_as_the_static_solve_does(small_slide):
    fabric, res = small_slide
    slid, static = res.summary(), cf.solve(fabric, cf.Cylinder(56.0)).summary()
    # on main the slide said null: its report had no reference
    assert slid["laplace_reference_applies"] is static["laplace_reference_applies"] is False  # this tube's helix
    assert slid["laplace_reference_note"] == static["laplace_reference_note"] and "helices rise" in slid["laplace_reference_note"]


def test_slide_history_follows_the_procedure(small_slide, tmp_path):
    _, res = small_slide
    h = res.history
    assert np.all(np.diff(h.time_s) > 0) and np.all(np.diff(h.pull_mm) >= 0)
    assert h.pull_mm[-1] == pytest.approx(res.report["pull_mm"])
    assert h.band_pressure_kpa[0] == 0.0  # the fabric starts below the leg, out of contact
    assert h.band_pressure_kpa[-1] == pytest.approx(res.mean_pressure_kpa, rel=1e-3)
    # pulling over the frictionless cone takes force; once on the cylinder it takes none
    assert h.pull_force_n.max() > 0 and h.pull_force_n[-1] == 0.0
    assert json.loads(json.dumps(h.to_json()))["pull_end_s"] == pytest.approx(h.pull_end_s)
    h.plot(tmp_path / "h.png", static_pressure_kpa=res.laplace_pressure_kpa)
    assert (tmp_path / "h.png").stat().st_size > 10_000


def test_gershgorin_bound_exceeds_the_highest_frequency():
    """The time-step bound: max row sum / mass >= the largest eigenvalue of M^-1 K (power iteration)."""
    fabric = cf.Fabric(SMALL)
    model = cf.Model(fabric)
    x = cf.solve(fabric, cf.Cylinder(56.0), model=model).positions_mm
    surface = LeadInCylinder(cf.Cylinder(56.0), length_mm=20.0, cone_length_mm=8.0, tip_radius_mm=5.0)
    tube = _SlidingTube(model, surface, default_penalty(model, 0.4))
    mass = model.reference_nodal_area
    bound = float(np.max(tube.stiffness_bound(x) / mass))
    f0 = tube.gradient(x)[0][:, :2]
    v = np.random.default_rng(0).normal(size=(len(x), 2))
    for _ in range(200):
        v /= np.linalg.norm(v)
        xp = x.copy()
        xp[:, :2] += 1e-7 * v
        v = (tube.gradient(xp)[0][:, :2] - f0) / 1e-7 / mass[:, None]
    assert 0.5 * bound < np.linalg.norm(v) <= bound


def test_lead_in_gap_is_the_static_gap_on_the_cylinder():
    leg = cf.Cylinder(60.0)
    surface = LeadInCylinder(leg, 30.0, 10.0, 4.0)
    x = np.array([[9.0, 1.0, 25.0], [3.0, 4.0, 5.0], [3.0, 4.0, -1.0]])
    g = surface.gap(x)
    assert g[0] == pytest.approx(leg.gap(x[:1])[0])
    slope = (leg.radius_mm - 4.0) / 10.0
    assert g[1] == pytest.approx((5.0 - (4.0 + slope * 5.0)) / np.hypot(1, slope))
    assert g[2] == np.inf  # below the tip there is no surface
    n = surface.gap_gradient(x)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0) and n[1, 2] < 0 and n[0, 2] == 0


@pytest.mark.parametrize("options, fragment", [
    ({"tip_radius_mm": 7.0}, "tip_radius_mm"),  # the small tube's own radius is 6.37 mm
    ({"leg_length_mm": 12.0}, "leg_length_mm"),
    ({"pull_speed_mm_per_s": -1.0}, "pull_speed_mm_per_s"),
    ({"mass_scaling": float("nan")}, "mass_scaling"),
    ({"damping_ratio": -0.1}, "damping_ratio"),
])
def test_bad_slide_inputs_are_named(options, fragment):
    with pytest.raises(cf.InputError, match=fragment):
        slide(cf.Fabric(SMALL), cf.Cylinder(56.0), progress=False, **{**SHORT_LEG, **options})


def test_slide_needs_the_whole_tube_with_held_axial_dofs():
    fabric = cf.Fabric(SMALL)
    for model, fragment in ((cf.Model(fabric, free_z=True), "free_z"), (cf.Model(fabric, sector_columns=1), "whole")):
        with pytest.raises(cf.InputError, match=fragment):
            slide(fabric, cf.Cylinder(56.0), progress=False, model=model, **SHORT_LEG)


def test_unsettled_slide_raises():
    with pytest.raises(cf.ConvergenceError, match="did not settle"):
        slide(cf.Fabric(SMALL), cf.Cylinder(56.0), progress=False, max_steps=200, **SHORT_LEG)


def test_cli_slide_json_plot_and_errors(tmp_path, capsys):
    args = ["slide", "--P0", "40", "--course-density", "1", "--length", "8", "--perimeter", "56",
            "--leg-length", "20", "--cone-length", "8", "--quiet"]
    assert main(args + ["--json", "--plot", str(tmp_path / "h.png"), "--history", str(tmp_path / "h.json")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["converged"] and out["explicit"]["steps"] > 0
    assert (tmp_path / "h.png").exists() and json.loads((tmp_path / "h.json").read_text())["time_s"]
    assert main(args + ["--cone-tip-radius", "9"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "tip_radius_mm" in err
    assert main(args + ["--plot", str(tmp_path / "missing" / "h.png")]) == 2
    assert not (tmp_path / "missing").exists()
