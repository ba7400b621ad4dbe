"""Legs: the protocol's kinematics against finite differences, the ellipse's exact perimeter, and the
pressure on a convex section, p = N kappa (frictionless contact keeps the hoop tension uniform)."""

import math

import numpy as np
import pytest

import compfem as cf
from compfem.contact import RigidContact
from compfem.hoop import uniform_state
from compfem.model import Model
from compfem.contact import default_penalty
from compfem.system import System

LEGS = [cf.Cylinder(80.0), cf.EllipticCylinder(80.0, 1.0), cf.EllipticCylinder(80.0, 1.6), cf.EllipticCylinder(230.0, 2.0)]


def points_near(leg, rng, n=40):
    theta = rng.uniform(-math.pi, math.pi, n)
    rho = leg.section_radius(theta, 0.0) * rng.uniform(0.9, 1.1, n)
    return np.column_stack([rho * np.cos(theta), rho * np.sin(theta), rng.uniform(-5, 5, n)])


@pytest.mark.parametrize("leg", LEGS, ids=lambda leg: f"{type(leg).__name__}-{getattr(leg, 'aspect_ratio', 1)}")
def test_gap_gradient_and_hessian_against_finite_differences(leg, rng, check_gap_derivatives):
    x = points_near(leg, rng)
    g = leg.gap(x)
    check_gap_derivatives(leg, x, 1e-6, (1e-7, 1e-8), (1e-6, 1e-7))
    on = x * (leg.section_radius(np.arctan2(x[:, 1], x[:, 0]), 0.0) / np.hypot(x[:, 0], x[:, 1]))[:, None] * [1, 1, 0]
    assert np.allclose(leg.gap(on), 0.0, atol=1e-9) and np.all((g > 0) == (np.hypot(x[:, 0], x[:, 1]) > np.hypot(on[:, 0], on[:, 1])))


@pytest.mark.parametrize("aspect", [1.0, 1.3, 2.0, 4.0])
def test_ellipse_perimeter_is_exact_and_scaling_keeps_the_shape(aspect):
    leg = cf.EllipticCylinder(230.0, aspect)
    theta = np.linspace(0.0, 2 * math.pi, 200_001)
    r = leg.section_radius(theta)
    x, y = r * np.cos(theta), r * np.sin(theta)
    assert np.sum(np.hypot(np.diff(x), np.diff(y))) == pytest.approx(230.0, rel=1e-9)
    a, b = leg.semi_axes_mm
    assert a / b == pytest.approx(aspect) and r.max() == pytest.approx(a) and r.min() == pytest.approx(b)
    bigger = leg.with_radius(2 * leg.equivalent_radius_mm)
    assert bigger.perimeter_mm == pytest.approx(460.0) and bigger.aspect_ratio == aspect
    assert np.allclose(bigger.section_radius(theta[::1000]), 2 * r[::1000])


def test_the_arc_length_map_of_a_circle_is_the_identity_and_of_an_ellipse_uniform():
    theta = np.linspace(-3.0, 3.0, 7)
    assert np.allclose(cf.EllipticCylinder(100.0, 1.0).wrap(0.0, theta, 0.0)[0], theta, atol=1e-6)  # on theta's branch
    leg = cf.EllipticCylinder(100.0, 1.8)
    mapped = leg.wrap(0.3, 0.3 + np.linspace(0, 2 * np.pi, 41)[:-1], 0.0)[0]
    pts = leg.section_radius(mapped)[:, None] * np.column_stack([np.cos(mapped), np.sin(mapped)])
    chords = np.linalg.norm(np.diff(np.vstack([pts, pts[:1]]), axis=0), axis=1)
    assert chords.std() / chords.mean() < 2e-3  # equal arcs, so (nearly) equal chords


@pytest.mark.parametrize("law", ["hencky", "neo-hookean"])
def test_contact_tangent_on_an_ellipse_against_finite_differences(law, rng):
    fabric = cf.Fabric(cf.Zone(40.0, 1.0, length_mm=8.0), shell=cf.membrane_law(law, 0.05, 0.3))
    model = Model(fabric)
    leg = cf.EllipticCylinder(60.0, 1.5)
    q = model.Q.copy()
    q[:, 0] = leg.section_radius(q[:, 1], q[:, 2]) * 1.001
    q = model.expand(q, 0.02 * rng.standard_normal(model.n_dofs))
    lam = 1e-3 * uniform_state(fabric, 60.0).pressure_kpa * model.reference_nodal_area
    problem = System.of_fabric(model, [RigidContact(leg, lam, default_penalty(model, 0.5), 0.0, 1e-2 * float(np.median(lam)))])
    R, K, _, E = problem.evaluate(q)
    v, h = rng.standard_normal(model.n_dofs), 1e-6
    (Rp, _, _, Ep), (Rm, _, _, Em) = (problem.evaluate(model.expand(q, s * h * v)) for s in (1, -1))
    assert np.linalg.norm((Rp - Rm) / (2 * h) - K @ v) <= 1e-6 * np.linalg.norm(K @ v)
    assert abs((Ep - Em) / (2 * h) - R @ v) <= 1e-6 * abs(R @ v)


@pytest.mark.parametrize("aspect", [1.0, 1.5, 2.0])
def test_pressure_on_an_ellipse_is_the_hoop_tension_times_the_curvature(aspect):
    """Ring courses, axial DOFs held, frictionless: uniform hoop tension N(lambda), lambda = section
    perimeter / P0, and p = N kappa pointwise (2 % over the central band); the band mean is the
    cylinder's of the same perimeter, N 2 pi / L (0.5 %)."""
    fabric = cf.Fabric(cf.Zone(90.0, 1.0, length_mm=40.0, helices=0), yarn=cf.YarnCurve.linear(0.05, max_strain=2.0))
    leg = cf.EllipticCylinder(120.0, aspect)  # 90 columns: the flat sides' chord error stays below 1 %
    res = cf.solve(fabric, leg)
    assert res.report["model"]["kind"] == "full" and "screw motion" in res.report["model"]["reason"]
    x, band = res.positions_mm, res.band_mask
    N = uniform_state(fabric, 120.0).hoop_tension_n_per_mm
    expected_kpa = 1e3 * N * leg.curvature_per_mm(np.arctan2(x[band, 1], x[band, 0]))
    assert np.allclose(res.contact_pressure_kpa[band], expected_kpa, rtol=0.02)
    assert res.mean_pressure_kpa == pytest.approx(uniform_state(fabric, 120.0).pressure_kpa, rel=5e-3)
    assert np.allclose(res.element_fields["hoop_stretch"], 120.0 / 90.0, rtol=5e-3)
    blocks = res.to_pyvista()  # the leg surface of an ellipse carries the pressure
    assert blocks["leg"]["contact_pressure_kpa"].max() == pytest.approx(res.contact_pressure_kpa.max(), rel=1e-9)


def test_an_ellipse_no_longer_round_than_the_fabric_gives_no_pressure_and_bad_aspects_are_refused():
    fabric = cf.Fabric(cf.Zone(60.0, 1.0, length_mm=12.0, helices=0))
    res = cf.solve(fabric, cf.EllipticCylinder(59.0, 1.5))
    assert not res.contact and res.mean_pressure_kpa == 0.0
    for bad in (0.8, float("nan"), "1.5"):
        with pytest.raises(cf.InputError, match="aspect_ratio"):
            cf.EllipticCylinder(80.0, bad)
    with pytest.raises(cf.InputError, match="circular cylinder"):
        cf.slide(fabric, cf.EllipticCylinder(80.0, 1.2))


def test_an_elliptic_leg_from_a_scene_file_and_back_from_its_result(tmp_path, capsys):
    import json

    from compfem.cli import main

    scene = tmp_path / "scene.toml"
    scene.write_text('[zone]\ninitial_perimeter_mm = 60\ncourse_density_per_mm = 1.0\nlength_mm = 12\nhelices = 0\n'
                     '[leg]\nperimeter_mm = 80\nshape = "ellipse"\naspect_ratio = 1.4\n')
    out = tmp_path / "exp"
    assert main(["solve", str(scene), "--export", str(out)]) == 0
    saved = json.loads((out / "result.json").read_text())
    assert saved["scene"]["leg"] == {"shape": "ellipse", "perimeter_mm": 80.0, "aspect_ratio": 1.4}
    assert saved["model"]["kind"] == "full" and saved["band_max_pressure_kpa"] > 1.2 * saved["band_min_pressure_kpa"]
    capsys.readouterr()
    assert main(["solve", str(out / "result.json"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["mean_pressure_kpa"] == pytest.approx(saved["mean_pressure_kpa"], rel=1e-12)
    scene.write_text('[zone]\npreset = "ankle"\n[leg]\nperimeter_mm = 230\naspect_ratio = 1.4\n')
    assert main(["solve", str(scene)]) == 2 and "needs shape = 'ellipse'" in capsys.readouterr().err


def test_off_a_circle_the_radial_and_circumferential_unknowns_are_preconditioned_together():
    from compfem.solvers.static import EquilibriumPath

    fabric = cf.Fabric(cf.Zone(60.0, 1.0, length_mm=12.0, helices=0))
    path = EquilibriumPath(fabric, model="full")
    path.advance(cf.EllipticCylinder(80.0, 1.5))
    assert [len(g) for g in path.linear.groups] == [path.model.n_dofs]  # axial DOFs held: one coupled block
    path.advance(cf.Cylinder(80.0))
    assert len(path.linear.groups) == 2 and "superlu" in path.linear.block_solvers


# -- a scanner's file: its units and up axis -----------------------------------------------------------
HEIGHTS_MM = (130.0, 160.0, 250.0, 380.0, 480.0)


@pytest.fixture(scope="module")
def makehuman_written_back(tmp_path_factory):
    """The shipped MakeHuman leg (mm, z up) read once, and written back y up in cm and x up in m."""
    import meshio

    from compfem.legs.surface_file import UP_AXES

    folder = tmp_path_factory.mktemp("scans")
    mesh = meshio.read(cf.legs.MAKEHUMAN_LEFT_LEG)
    files = {}
    for up, unit, per_mm in (("y", "cm", 0.1), ("x", "m", 0.001)):
        files[up, unit] = folder / f"leg_{up}_up_{unit}.ply"
        meshio.write(files[up, unit], meshio.Mesh(mesh.points @ UP_AXES[up] * per_mm, mesh.cells))  # the file's frame
    return cf.ScannedLeg.from_file(cf.legs.MAKEHUMAN_LEFT_LEG, fabric_centre_height_mm=160.0), files


def test_a_scan_in_cm_with_y_up_from_a_scene_has_the_original_girths(makehuman_written_back, tmp_path):
    from compfem.scene import build_leg, build_scene, read_scene

    original, files = makehuman_written_back
    scene = tmp_path / "scene.toml"
    scene.write_text(f'[zone]\npreset = "ankle"\n[leg]\nshape = "surface"\nsurface = "{files["y", "cm"]}"\n'
                     'units = "cm"\nup_axis = "y"\nfabric_centre_height_mm = 160\n')
    leg = build_scene(read_scene(scene)).leg
    assert leg.valid_mm == pytest.approx(original.valid_mm, abs=1e-9)
    for z in HEIGHTS_MM:
        assert leg.girth_mm(z) == pytest.approx(original.girth_mm(z), rel=1e-9)
    again = build_leg(leg.inputs())  # a result's [leg] table reads the file the same way
    assert again == leg and again.inputs()["units"] == "cm" and again.inputs()["up_axis"] == "y"
    assert "units" not in original.inputs() and "up_axis" not in original.inputs()  # the defaults' tables unchanged


def test_a_scan_in_m_with_x_up_from_the_cli_flags_has_the_original_girths(makehuman_written_back, tmp_path, capsys):
    from compfem.cli import main
    from compfem.scene import build_scene

    original, files = makehuman_written_back
    leg = build_scene(None, zone="ankle", leg_shape="surface", surface=str(files["x", "m"]), fabric_height=160.0,
                      leg_units="m", up_axis="x").leg  # what --leg-units m --up-axis x give
    for z in HEIGHTS_MM:
        assert leg.girth_mm(z) == pytest.approx(original.girth_mm(z), rel=1e-9)
    for argv, needle in (([], "is it in metres? [leg] units = \"m\", --leg-units m"),
                         (["--leg-units", "m"], "longest along its x axis: is that up the leg? [leg] up_axis, --up-axis")):
        code = main(["solve", "--zone", "ankle", "--leg-shape", "surface", "--surface", str(files["x", "m"]), *argv])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and needle in err, err
    code = main(["solve", "--zone", "ankle", "--perimeter", "230", "--leg-units", "cm"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--leg-units and --up-axis" in err and "surface" in err


def test_units_up_axis_and_scale_are_checked_naming_them(tmp_path, capsys):
    from compfem.cli import main

    for leg_table, needle in (('units = "inch"\n', "units must be one of 'mm', 'cm', 'm'"),
                              ('up_axis = "-z"\n', "up_axis must be one of 'z', 'y', 'x'"),
                              ("scale = 0\n", "scale"), ("scale = 10\n", "units")):
        scene = tmp_path / "scene.toml"
        scene.write_text('[zone]\npreset = "ankle"\n[leg]\nshape = "surface"\nsurface = "makehuman_left_leg.ply"\n'
                         + leg_table)
        code = main(["solve", str(scene)])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and needle in err, err


def test_a_stocking_zone_past_a_scan_names_the_zone_and_its_heights_not_the_fabrics_centre(tmp_path, capsys):
    from compfem.cli import main

    scene = tmp_path / "scene.toml"
    scene.write_text('[[zone]]\nname = "ankle"\nstart_height_mm = 140\nend_height_mm = 200\ninitial_perimeter_mm = 148\n'
                     'course_density_per_mm = 1.467\n[[zone]]\nname = "thigh"\nstart_height_mm = 200\nend_height_mm = 900\n'
                     'initial_perimeter_mm = 300\ncourse_density_per_mm = 1.0\n'
                     '[leg]\nshape = "surface"\nsurface = "makehuman_left_leg.ply"\ncentreline = true\n')
    code = main(["solve", str(scene), "--export", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and not (tmp_path / "out").exists()
    assert "zone 'thigh': end_height_mm 900 is above the leg" in err and "from the floor along the leg's axis" in err
    assert "fabric_cent" not in err
