"""What a researcher hit: the yarn curve's assumptions, identification as a feature, result accessors,
continuation that ends where asked and locates its limit points, an explicit run that estimates itself."""

import json
import math

import numpy as np
import pytest

import compfem as cf
from compfem import gallery
from compfem.cli import main
from compfem.plausibility import PlausibilityWarning


def test_identification_recovers_a_known_yarn_from_its_own_pressures():
    """Pressures of a fabric with a known curve, fed back to identify_yarn, give that curve back."""
    zone = cf.Zone(160.0, 1.3, thickness_mm=1.2)
    shell = cf.NeoHookean(0.03, 0.2)
    known = cf.YarnCurve([0.1, 0.3, 0.6, 1.0], [0.004, 0.03, 0.084, 0.18])
    fabric = cf.Fabric(zone, shell=shell, yarn=known)
    perimeters = [180.0, 210.0, 250.0, 300.0]
    pressures = [cf.uniform_state(fabric, C).pressure_kpa for C in perimeters]
    curve = cf.identify_yarn(zone, perimeters, pressures, shell=shell)
    assert np.allclose(curve.force_n[1:], known(curve.strain[1:]), rtol=1e-12)
    assert curve.identified_for == {"law": "neo-hookean", "E_mpa": 0.03, "nu": 0.2, "thickness_mm": 1.2,
                                    "free_z": False, "axial_stretch": 1.0, "contact_surface": "midsurface"}
    # and under the inner-face and free-axial assumptions the identified curve reproduces them too
    for options in ({"contact_surface": "inner"}, {"free_z": True}):
        offset = 0.6 if options.get("contact_surface") == "inner" else 0.0
        p = [cf.uniform_state(fabric, C, free_z=options.get("free_z", False), offset_mm=offset).pressure_kpa
             for C in perimeters]
        again = cf.identify_yarn(zone, perimeters, p, shell=shell, **options)
        assert np.allclose(again.force_n[1:], known(again.strain[1:]), rtol=1e-9)


def test_identification_refuses_pressures_no_yarn_can_give():
    zone = cf.Zone(160.0, 1.3)
    with pytest.raises(cf.InputError, match="shell alone"):
        cf.identify_yarn(zone, [240.0], [0.01], shell=cf.Hencky(5.0, 0.1))
    with pytest.raises(cf.InputError, match="do not rise"):
        cf.identify_yarn(zone, [200.0, 240.0], [2.0, 1.0])
    with pytest.raises(cf.InputError, match="not above"):
        cf.identify_yarn(zone, [150.0], [1.0])


def test_the_shipped_curve_records_its_assumptions_and_a_mismatch_is_warned():
    curve = cf.YarnCurve.from_csv(cf.materials.yarn.Path(cf.__file__).parent / "data" / "inlay_yarn.csv")
    assert curve.identified_for["law"] == "hencky" and curve.identified_for["E_mpa"] == 0.02
    ankle = cf.Fabric.paper("ankle")
    assert cf.solve(ankle, cf.Cylinder(230.0)).warnings == []
    for fabric, options, needle in ((cf.Fabric.paper("ankle", shell=cf.SaintVenantKirchhoff()), {}, "law svk"),
                                    (ankle, {"free_z": True}, "free_z True"),
                                    (ankle, {"contact_surface": "inner"}, "contact_surface inner"),
                                    (ankle, {"axial_stretch": 1.1}, "axial_stretch 1.1"),
                                    (cf.Fabric(cf.Zone(148.0, 1.467, thickness_mm=0.5)), {}, "thickness_mm 0.5")):
        with pytest.warns(PlausibilityWarning, match=needle):
            res = cf.solve(fabric, cf.Cylinder(230.0), **options)
        assert any(needle in w for w in res.warnings)


def test_compfem_identify_writes_a_curve_that_reproduces_the_pressures(tmp_path, capsys):
    measured = tmp_path / "pressures.csv"
    measured.write_text("perimeter_mm,pressure_mmhg\n220,15.6\n240,17.18\n")
    out = tmp_path / "yarn.csv"
    assert main(["identify", str(measured), "--out", str(out), "--zone", "ankle"]) == 0
    assert "identified for" in capsys.readouterr().out
    curve = cf.YarnCurve.from_csv(out)
    assert curve.identified_for["contact_surface"] == "midsurface"
    for C, mmhg in ((220.0, 15.6), (240.0, 17.18)):
        res = cf.solve(cf.Fabric.paper("ankle", yarn=curve), cf.Cylinder(C))
        assert res.mean_pressure_mmhg == pytest.approx(mmhg, rel=2e-4) and res.warnings == []
    measured.write_text("perimeter,pressure\n220,15.6\n")
    assert main(["identify", str(measured), "--out", str(out), "--zone", "ankle"]) == 2
    assert "header" in capsys.readouterr().err


def test_result_accessors_and_fields():
    res = cf.solve(cf.Fabric.paper("ankle", refine=2), cf.Cylinder(230.0))
    band = res.local_pressure[res.band_mask]  # one unit cell windows, not the inlay's nodal line loads
    assert res.band_max_pressure_kpa == band.max() and res.band_min_pressure_kpa == band.min()
    assert res.contact_pressure_kpa[res.band_mask].max() > 1.9 * band.max()
    p5, p50, p95 = (res.band_pressure_percentile_kpa(q) for q in (5, 50, 95))
    assert band.min() <= p5 <= p50 <= p95 <= band.max()
    assert res.connector_nodes.shape == (len(res.yarn_force_n), 2)
    summary = res.summary()
    assert summary["band_p95_pressure_kpa"] == pytest.approx(p95) and summary["model"]["kind"] == "sector"
    assert set(res.element_fields) == {"hoop_stretch", "axial_stretch", "area_stretch", "thickness_mm"}


def test_leg_arclength_ends_at_its_end_and_has_inertia_per_point():
    path = cf.arclength_sweep(gallery.long_ring_tube(), 64.0, 80.0, progress=False)
    assert path.perimeter_mm[-1] == pytest.approx(80.0, abs=1e-9) and path.stopped == "end perimeter reached"
    assert len(path.negative_eigenvalues) == len(path.perimeter_mm) and all(n == 0 for n in path.negative_eigenvalues)


def test_the_limit_point_is_located_where_it_is():
    """Hencky shell alone under internal pressure: the limit point is at stretch sqrt(e), exactly."""
    fabric = cf.Fabric(cf.Zone(60.0, 1.0, length_mm=12.0, helices=0), yarn=None)
    path = cf.inflate(fabric, max_stretch=2.0, progress=False)
    (limit,) = [e for e in path.events if e["kind"] == "limit point"]
    assert limit["hoop_stretch"] == pytest.approx(math.sqrt(math.e), rel=1e-3)
    from compfem.hoop import discrete_hoop_tension_n_per_mm

    mesh, stretch = fabric.mesh, math.sqrt(math.e)  # p = N(lambda) / (lambda R0 cos(pi/n)) peaks there
    exact_kpa = 1e3 * discrete_hoop_tension_n_per_mm(fabric, stretch) / (
        stretch * mesh.polygon_radius_mm * math.cos(math.pi / mesh.columns))
    assert limit["load"] == pytest.approx(exact_kpa, rel=1e-4) and limit["load"] >= max(path.load_kpa)


def test_explicit_estimate_wall_time_limit_and_labelled_messages():
    fabric, leg = gallery.small_tube(), cf.Cylinder(56.0)
    said = []
    res = cf.slide(fabric, leg, leg_length_mm=20.0, cone_length_mm=8.0, progress=False, log=said.append)
    assert len(said) == 1 and "steps of" in said[0] and "wall time" in said[0] and "mass scaling" in said[0]
    r = res.report
    assert r["mass_scaling_source"].startswith("chosen for the target time step")
    assert r["time_step_s"] == pytest.approx(1.5e-4, rel=0.3)  # the target, up to the stiffening on the way
    assert 0.3 * r["estimated_steps"] <= r["steps"] <= 3 * r["estimated_steps"]
    assert 0 <= r["peak_kinetic_over_strain_energy_during_pull"] < 0.1
    with pytest.raises(cf.ConvergenceError, match=r"wall-time limit of 0\.01 s after \d+ steps .* pull [\d.]+ of 18 mm"):
        cf.slide(fabric, leg, leg_length_mm=20.0, cone_length_mm=8.0, progress=False, max_wall_time_s=0.01)
    with pytest.raises(cf.ConvergenceError, match=r"did not settle in 200 steps .*: pull [\d.]+ of 18 mm, kinetic"):
        cf.slide(fabric, leg, leg_length_mm=20.0, cone_length_mm=8.0, progress=False, max_steps=200)


@pytest.mark.slow  # an explicit slide to rest (tens of seconds): in make test-slow, which CI runs
def test_a_yarn_slack_at_rest_that_stiffens_does_not_make_the_slide_unstable():
    """A yarn with no force below 5 % strain: the stable step set at rest used to blow the run up."""
    yarn = cf.YarnCurve([0.05, 0.1, 0.3, 0.6, 1.2], [0.0, 0.004, 0.03, 0.084, 0.25])
    fabric = cf.Fabric(cf.Zone(60.0, 1.0, length_mm=10.0, thickness_mm=1.2), shell=cf.Hencky(0.03, 0.2), yarn=yarn)
    res = cf.slide(fabric, cf.Cylinder(90.0), leg_length_mm=25.0, cone_length_mm=10.0, progress=False)
    static = cf.solve(fabric, cf.Cylinder(90.0), model="full")
    assert res.mean_pressure_kpa == pytest.approx(static.mean_pressure_kpa, rel=0.01)


@pytest.mark.slow  # about 5 s: in make test-slow (CI runs both)
def test_cli_slide_says_its_estimate_unless_quiet(capsys):
    args = ["slide", "--P0", "40", "--course-density", "1", "--length", "8", "--perimeter", "56", "--leg-length", "20",
            "--cone-length", "8", "--json"]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert "compfem: slide: about" in captured.err
    assert json.loads(captured.out)["explicit"]["estimated_steps"] > 0
    assert main([*args, "--quiet"]) == 0
    assert "about" not in capsys.readouterr().err
