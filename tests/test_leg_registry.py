"""Leg kinds as a registry: a kind defined and registered in a user's own file (a superellipse) solves
through compfem.solve and through a scene file and the command line, p = N kappa round its section; the
scene's shapes, keys and the CLI's --leg-shape come from the registry; every kind's surface_mesh lies on
its surface, and the exported leg.vtp of a scanned leg followed along its centreline lies on it with the
pressure where the fabric is; the old spelling fabric_center_height_mm is still read."""

import json

import meshio
import numpy as np
import pyvista as pv
import pytest
from scipy.spatial import cKDTree

import compfem as cf
from compfem import gallery
from compfem.cli import main
from compfem.hoop import uniform_state
from compfem.legs import MAKEHUMAN_LEFT_LEG, read_surface
from compfem.scene import build_scene, read_scene
from conftest import user_file


# the superellipse kind |x/a|^n + |y/b|^n = 1 is defined and registered in examples/09_parts_of_your_own.py alone
Superellipse = user_file("09_parts_of_your_own.py").Superellipse


LEG = Superellipse(120.0, 1.2, 4.0)  # semi-axes 22.1 and 18.4 mm: 90 columns keep the chord error below 1 %
SCENE = ("[zone]\ninitial_perimeter_mm = 90\ncourse_density_per_mm = 1.0\nlength_mm = 40\nhelices = 0\n"
         "[yarn]\ncurve = \"lin.csv\"\n"
         "[leg]\nshape = \"superellipse\"\nperimeter_mm = 120\naspect_ratio = 1.2\nexponent = 4\n")


def fabric():
    """Ring courses, frictionless, axial DOFs held: the hoop tension is uniform, so p = N kappa."""
    return cf.Fabric(cf.Zone(90.0, 1.0, length_mm=40.0, helices=0), yarn=cf.YarnCurve.linear(0.05, max_strain=2.0))


@pytest.fixture(scope="module")
def solved():
    return cf.solve(fabric(), LEG)


def test_a_superellipse_registered_in_a_user_file_solves_with_p_equal_to_n_kappa(solved):
    res = solved
    a, b = LEG.semi_axes_mm
    assert a == pytest.approx(1.2 * b) and LEG.girth_mm() == 120.0
    assert res.report["model"]["kind"] == "full" and "screw motion" in res.report["model"]["reason"]
    x, band = res.positions_mm, res.band_mask
    assert np.abs(LEG.gap(x[band])).max() < 1e-3  # on the section, to the contact's tolerance
    N = uniform_state(fabric(), 120.0).hoop_tension_n_per_mm
    kappa = LEG.curvature_per_mm(np.arctan2(x[band, 1], x[band, 0]))
    expected_kpa = 1e3 * N * kappa
    # within 2 % round the section (of the mean where the curvature falls to 0 on the axes)
    assert np.allclose(res.contact_pressure_kpa[band], expected_kpa, rtol=0.02, atol=0.02 * expected_kpa.mean())
    assert expected_kpa.max() > 2 * expected_kpa.min() + 0.1  # the check sees the flats and the corners
    assert res.mean_pressure_kpa == pytest.approx(uniform_state(fabric(), 120.0).pressure_kpa, rel=5e-3)


def test_the_superellipse_from_a_scene_file_and_the_command_line(solved, tmp_path, capsys):
    (tmp_path / "lin.csv").write_text("strain,force_n\n" + "\n".join(
        f"{e:.17g},{f:.17g}" for e, f in zip(fabric().yarn.strain, fabric().yarn.force_n)) + "\n")
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    scene = cf.Scene.read(path)
    assert scene.leg == LEG and scene.tables()["leg"] == LEG.inputs()
    assert build_scene(read_scene(path)).leg == LEG
    assert main(["solve", str(path), "--leg-shape", "superellipse", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["mean_pressure_kpa"] == pytest.approx(solved.mean_pressure_kpa, rel=1e-9)
    path.write_text(SCENE + "facet_mm = 3\n")
    assert main(["solve", str(path)]) == 2
    assert "facet_mm = 3 does not go with shape = 'superellipse'" in capsys.readouterr().err
    path.write_text(SCENE.replace("exponent = 4", "exponent = 1.5"))
    assert main(["solve", str(path)]) == 2 and "superellipse exponent" in capsys.readouterr().err


def test_the_scene_shapes_keys_schema_and_cli_choices_come_from_the_registry(capsys):
    shapes = cf.scene.LEG_SHAPES
    assert shapes[:6] == ("cylinder", "ellipse", "profile", "surface", "faceted", "soft") and "superellipse" in shapes
    assert cf.scene.LEG_KEYS["superellipse"] == {"perimeter_mm", "aspect_ratio", "exponent"}
    assert cf.scene.SCHEMA["leg"]["shape"] == shapes and cf.scene.SCHEMA["leg"]["exponent"] == "number"
    with pytest.raises(SystemExit, match="2"):
        main(["solve", "--leg-shape", "sphere", "--perimeter", "80"])
    err = capsys.readouterr().err
    assert all(repr(shape) in err for shape in ("profile", "soft", "superellipse"))  # the choices offered
    with pytest.raises(ValueError, match="is compfem.legs.cylinder.Cylinder's already"):
        cf.register_leg_kind(type("Other", (Superellipse,), {"shape": "cylinder"}))
    with pytest.raises(ValueError, match="holds 'number' in another kind"):
        cf.register_leg_kind(type("Odd", (Superellipse,), {"shape": "odd", "scene_keys": {"perimeter_mm": "string"}}))
    with pytest.raises(ValueError, match="Leg subclass"):
        cf.register_leg_kind(dict)
    assert "odd" not in cf.scene.LEG_SHAPES


def kinds(tmp_path):
    tilted = gallery.write_leg_surface(tmp_path / "tilted.ply", lambda t, z: 38.0 + 0 * t + 0 * z, (0, 150),
                                       transform=(np.array([[np.cos(0.1), 0, np.sin(0.1)], [0, 1, 0],
                                                            [-np.sin(0.1), 0, np.cos(0.1)]]), [120.0, -30.0, 5.0]))
    bent = gallery.write_leg_surface(tmp_path / "bent.stl", lambda t, z: (36.0 + 0.03 * z) * (1 + 0.05 * np.cos(2 * t)),
                                     (0, 200), around=180, levels=101, centre_mm=lambda z: (25.0 * (z / 200) ** 2, 0 * z))
    return {
        "cylinder": cf.Cylinder(230.0), "ellipse": cf.EllipticCylinder(230.0, 1.4), "faceted": cf.FacetedLeg(230.0, 9.0),
        "profile": cf.LegProfile((0.0, 60.0, 120.0), (210.0, 230.0, 260.0), 1.2), "superellipse": LEG,
        "tilted scan": cf.ScannedLeg.from_file(tilted, fabric_centre_height_mm=75.0),
        "bent scan": cf.ScannedLeg.from_file(bent, fabric_centre_height_mm=100.0, centreline=True),
        "soft": cf.SoftLeg(cf.EllipticCylinder(240.0, 1.3)),
        "probed": cf.Probe(diameter_mm=20.0).on(cf.Cylinder(230.0), cf.Fabric.paper("ankle")),
    }


def test_every_kinds_surface_mesh_lies_on_its_surface_in_the_input_frame(tmp_path):
    for name, leg in kinds(tmp_path).items():
        on_leg, triangles = leg.surface_mesh(frame="leg", points_around=90)
        points, same = leg.surface_mesh(points_around=90)
        assert np.array_equal(triangles, same) and np.allclose(points, leg.to_input_frame(on_leg), atol=1e-12), name
        assert np.abs(leg.gap(on_leg)).max() < 1e-9, name
        rows = len(on_leg) // 91
        assert triangles.shape == (2 * 90 * (rows - 1), 3) and triangles.min() == 0 and triangles.max() == len(on_leg) - 1
        corners = on_leg[triangles]
        normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        outward = leg.to_local(corners.mean(axis=1)) * [1.0, 1.0, 0.0]
        assert np.all(np.einsum("ij,ij->i", normal, outward) > 0), name  # every triangle faces out of the leg
    with pytest.raises(cf.InputError, match="frame"):
        cf.Cylinder(230.0).surface_mesh(frame="world")


def test_the_exported_leg_of_a_scan_followed_along_its_centreline_lies_on_it_with_the_pressure(tmp_path):
    """The shipped MakeHuman leg read about its centreline: leg.vtp lies on the smooth surface the fabric
    was solved on (1e-6 mm; it used to lie up to 15 mm off, about the straight axis), as close to the input
    PLY as that surface is, and the pressure sits where the fabric touches it."""
    leg = cf.ScannedLeg.from_file(MAKEHUMAN_LEFT_LEG, fabric_centre_height_mm=160.0, centreline=True)
    res = cf.solve(cf.Fabric(cf.Zone(150.0, 1.0, length_mm=10.0)), leg)
    res.export(tmp_path)
    exported = pv.read(tmp_path / "leg.vtp")
    points, pressure = np.asarray(exported.points), np.asarray(exported.point_data["contact_pressure_kpa"])
    on_leg = (points - leg.origin_mm) @ leg.rotation  # back into the leg's own frame
    assert np.abs(leg.gap(on_leg)).max() < 1e-6
    ply_points, ply_triangles = read_surface(MAKEHUMAN_LEFT_LEG)
    ply = pv.PolyData.from_regular_faces(ply_points, ply_triangles)
    off_input = np.abs(pv.PolyData(points).compute_implicit_distance(ply)["implicit_distance"])
    low, high = on_leg[:, 2].min(), on_leg[:, 2].max()
    assert off_input.max() <= leg.deviation_near_mm(low - 2.0, high + 2.0) + 0.05
    fabric_nodes = meshio.read(tmp_path / "fabric.vtu").points
    reach = 2 * np.max(res.fabric.mesh.node_width_mm)
    pressed = pressure > 0
    assert cKDTree(fabric_nodes).query(points[pressed])[0].max() <= reach
    # every fabric node in contact has the pressed leg surface under it
    touching = fabric_nodes[res.contact_pressure_kpa > 0]
    assert cKDTree(points[pressed]).query(touching)[0].max() <= reach
    assert pressure.max() == pytest.approx(res.local_pressure.max(), rel=1e-12)


def test_the_old_spelling_fabric_center_height_mm_is_still_read(tmp_path):
    profile = cf.LegProfile((0.0, 60.0), (200.0, 220.0), fabric_center_height_mm=30.0)
    assert profile.fabric_centre_height_mm == 30.0 == profile.fabric_center_height_mm
    assert profile == cf.LegProfile((0.0, 60.0), (200.0, 220.0), fabric_centre_height_mm=30.0)
    assert cf.Cylinder(230.0).fabric_center_height_mm == 0.0
    table = {"shape": "profile", "heights_mm": [0.0, 60.0], "girths_mm": [200.0, 220.0]}
    assert cf.scene.build_leg({**table, "fabric_center_height_mm": 30.0}) == profile
    assert profile.inputs()["fabric_centre_height_mm"] == 30.0 and "fabric_center_height_mm" not in profile.inputs()
    with pytest.raises(cf.InputError, match="not both"):
        cf.scene.build_leg({**table, "fabric_center_height_mm": 30.0, "fabric_centre_height_mm": 30.0})
    with pytest.raises(cf.InputError, match="not both"):
        cf.LegProfile((0.0, 60.0), (200.0, 220.0), fabric_center_height_mm=30.0, fabric_centre_height_mm=30.0)
    path = tmp_path / "scene.toml"
    path.write_text("[zone]\npreset = \"ankle\"\n[leg]\nshape = \"profile\"\nheights_mm = [0, 60]\n"
                    "girths_mm = [200, 220]\nfabric_center_height_mm = 30\n")
    assert cf.Scene.read(path).leg == profile
