"""The leg kinds beyond the cylinder: tapered profiles, faceted cylinders and scanned surfaces; their
kinematics against finite differences, the balances they must satisfy (a cone's p = N cos(alpha) / r,
bridging over a concave section), the sector kept on a taper, and the bad inputs they refuse."""

import math
import pickle

import numpy as np
import pytest

import compfem as cf
from compfem.contact import RigidContact
from compfem.gallery import write_leg_surface
from compfem.hoop import uniform_state
from compfem.model import Model
from compfem.contact import default_penalty
from compfem.system import System

LOBED = lambda t, z: 40.0 * (1 + 0.15 * np.cos(3 * t)) + 0.0 * z  # noqa: E731  concave between its lobes
BEND = lambda z: (25.0 * np.sin(np.pi * z / 200.0), 10.0 * np.cos(np.pi * z / 150.0))  # noqa: E731  section centres, mm


@pytest.fixture(scope="module")
def scans(tmp_path_factory):
    d = tmp_path_factory.mktemp("scans")
    tilt = np.radians(8.0)
    rotation = np.array([[np.cos(tilt), 0, np.sin(tilt)], [0, 1, 0], [-np.sin(tilt), 0, np.cos(tilt)]])
    return {
        "tapered ellipse": write_leg_surface(d / "taper.stl", lambda t, z: (35 + 0.04 * z) / np.sqrt(
            np.cos(t) ** 2 + (1.2 * np.sin(t)) ** 2), (0, 120), around=180, levels=61),
        "tilted": write_leg_surface(d / "tilted.ply", lambda t, z: 38.0 + 0 * t + 0 * z, (0, 150),
                                    transform=(rotation, [120.0, -30.0, 5.0])),
        "lobed": write_leg_surface(d / "lobed.vtk", LOBED, (0, 60), around=240, levels=31),
        "bent": write_leg_surface(d / "bent.stl", lambda t, z: (36.0 + 0.03 * z) * (1 + 0.05 * np.cos(2 * t)), (0, 200),
                                  around=180, levels=101, centre_mm=BEND),
    }


def kinds(scans):
    return {
        "profile": cf.LegProfile((0.0, 40.0, 100.0), (200.0, 230.0, 260.0), fabric_centre_height_mm=70.0),
        "elliptic profile": cf.LegProfile((0.0, 100.0), (210.0, 250.0), aspect_ratio=1.4),
        "faceted": cf.FacetedLeg(230.0, 9.0),
        "scan": cf.ScannedLeg.from_file(scans["tapered ellipse"], fabric_centre_height_mm=60.0),
        "bent scan": cf.ScannedLeg.from_file(scans["bent"], fabric_centre_height_mm=100.0, centreline=True),
    }


def points_near(leg, rng, n=60):
    theta = rng.uniform(-math.pi, math.pi, n)
    z = leg.fabric_centre_height_mm + rng.uniform(-15, 15, n)
    if isinstance(leg, cf.FacetedLeg):  # away from the vertices, where the surface has a kink
        step = 2 * math.pi / leg.sides
        theta = (np.floor(theta / step) + rng.uniform(0.1, 0.9, n)) * step
    rho = leg.section_radius(theta, z) * rng.uniform(0.9, 1.1, n)
    x = np.column_stack([rho * np.cos(theta), rho * np.sin(theta), z])
    centre = leg.centreline(z)
    if centre is not None:
        x[:, :2] += centre[0]
    return x


@pytest.mark.parametrize("kind", ["profile", "elliptic profile", "faceted", "scan", "bent scan"])
def test_gap_gradient_and_hessian_of_every_leg_kind_against_finite_differences(kind, scans, rng, check_gap_derivatives):
    leg = kinds(scans)[kind]
    _, H = check_gap_derivatives(leg, points_near(leg, rng), 1e-5, (1e-6, 1e-7), (1e-5, 1e-6))
    assert np.allclose(H, H.transpose(0, 2, 1), atol=1e-12)


@pytest.mark.parametrize("kind", ["profile", "elliptic profile", "scan"])
def test_contact_tangent_on_a_leg_that_varies_along_its_height_against_finite_differences(kind, scans, rng):
    leg = kinds(scans)[kind]
    # a linear yarn: the shipped curve's data points are kinks a finite difference may straddle
    fabric = cf.Fabric(cf.Zone(leg.perimeter_mm / 1.4, 1.0, length_mm=10.0), yarn=cf.YarnCurve.linear(0.05, max_strain=2.0))
    # (the girth's PCHIP has a jump of curvature at its knots: the fabric stays between them here)
    model = Model(fabric, height_offset_mm=leg.fabric_centre_height_mm - 0.5 * fabric.mesh.height_mm, free_z="interior")
    q = model.Q.copy()
    q[:, 0] = leg.section_radius(q[:, 1], q[:, 2]) * 1.001
    q = model.expand(q, 0.003 * rng.standard_normal(model.n_dofs))  # about a tenth of a cell, no cell inverted
    lam = 1e-3 * uniform_state(fabric, leg.perimeter_mm).pressure_kpa * model.reference_nodal_area
    problem = System.of_fabric(model, [RigidContact(leg, lam, default_penalty(model, 0.4), 0.0, 1e-2 * float(np.median(lam)))])
    R, K, _, E = problem.evaluate(q)
    v, h = rng.standard_normal(model.n_dofs), 1e-6
    (Rp, _, _, Ep), (Rm, _, _, Em) = (problem.evaluate(model.expand(q, s * h * v)) for s in (1, -1))
    assert np.linalg.norm((Rp - Rm) / (2 * h) - K @ v) <= 1e-6 * np.linalg.norm(K @ v)
    assert abs((Ep - Em) / (2 * h) - R @ v) <= 1e-6 * abs(R @ v)


def cone_rows(res, leg, heights):
    """Per course height: (FE mean nodal pressure, hoop tension N (N/mm) from the rows' own stretches, r)."""
    fabric, x = res.fabric, res.positions_mm
    z_el = x[fabric.mesh.cells, 2].mean(axis=0)
    hoop, axial = res.element_fields["hoop_stretch"], res.element_fields["axial_stretch"]
    out = []
    for z in heights:
        el = np.abs(z_el - z) <= 0.51
        nodes = res.band_mask & (np.abs(x[:, 2] - z) < 0.5)
        N = uniform_state(fabric, hoop[el].mean() * fabric.zone.initial_perimeter_mm,
                          axial_stretch=axial[el].mean()).hoop_tension_n_per_mm
        out.append((res.contact_pressure_kpa[nodes].mean(), 1e3 * N, leg.section_radius(0.0, x[nodes, 2]).mean()))
    return np.array(out)


def test_on_a_cone_the_pressure_is_the_hoop_tension_times_the_hoop_curvature():
    """A cone of half-angle alpha, frictionless. With only the cut edges held axially the membrane
    balances the normal itself: p = N cos(alpha) / r, the hoop direction's normal curvature. With every
    axial DOF held, the holds take the contact force's axial part and N acts over the slant length:
    p = N / (r cos(alpha))."""
    alpha = math.radians(10.0)
    fabric = cf.Fabric(cf.Zone(90.0, 1.0, length_mm=40.0, helices=0), yarn=cf.YarnCurve.linear(0.05, max_strain=2.0))
    leg = cf.LegProfile((0.0, 60.0), (110.0, 110.0 + 2 * math.pi * 60.0 * math.tan(alpha)), fabric_centre_height_mm=30.0)
    membrane = cone_rows(cf.solve(fabric, leg, free_z="interior", model="full"), leg, (26.0, 30.0, 34.0))
    p, N, r = membrane.T
    assert np.allclose(p, N * math.cos(alpha) / r, rtol=5e-3)
    assert np.all(np.abs(p / (N / r) - 1) > 1e-2)  # and not the held tube's balance
    p, N, r = cone_rows(cf.solve(fabric, leg, model="full"), leg, (25.0, 30.0, 35.0)).T
    assert np.allclose(p, N / (r * math.cos(alpha)), rtol=3e-3)


def test_an_axisymmetric_taper_keeps_the_sector_where_it_matches_the_whole_tube():
    fabric = cf.Fabric.paper("ankle")
    leg = cf.LegProfile((100.0, 200.0), (215.0, 245.0), fabric_centre_height_mm=150.0)
    sector, whole = cf.solve(fabric, leg), cf.solve(fabric, leg, model="full")
    assert sector.report["model"]["kind"] == "sector" and "tapers" in sector.report["model"]["reason"]
    assert sector.mean_pressure_kpa == pytest.approx(whole.mean_pressure_kpa, rel=1e-3)
    # within 0.1 % row by row as well: each tube node reads the sector's state at its own height
    rows = (140.0, 150.0, 160.0)
    for res in (sector, whole):
        res.rows = [res.contact_pressure_kpa[res.band_mask & (np.abs(res.positions_mm[:, 2] - z) < 1)].mean() for z in rows]
    assert np.allclose(sector.rows, whole.rows, rtol=1e-3)
    assert sector.positions_mm[:, 2].min() == pytest.approx(150.0 - fabric.mesh.height_mm / 2, abs=1e-9)
    steep = cf.LegProfile((100.0, 200.0), (150.0, 400.0), fabric_centre_height_mm=150.0)
    assert "tapers" in cf.solve(cf.Fabric(cf.Zone(140, 1.0, length_mm=10.0)), steep).report["model"]["reason"]


def test_a_concave_section_is_bridged_and_stretched_to_its_convex_hull(scans):
    leg = cf.ScannedLeg.from_file(scans["lobed"], harmonics=8, smoothing_mm=0.0, fabric_centre_height_mm=30.0)
    girth = leg.girth_mm(30.0)
    assert girth < 2 * math.pi * 40 * 1.06 and leg.curvature_per_mm(np.pi / 3) < 0  # concave between lobes
    fabric = cf.Fabric(cf.Zone(girth / 1.35, 1.0, length_mm=16.0, helices=0), yarn=cf.YarnCurve.linear(0.05, max_strain=2.0))
    res = cf.solve(fabric, leg)
    x, band = res.positions_mm, res.band_mask
    theta = np.arctan2(x[:, 1], x[:, 0])
    concave = band & (leg.curvature_per_mm(theta, x[:, 2]) < -1e-3)
    assert concave.any() and np.all(res.contact_pressure_kpa[concave] == 0)
    assert np.all(leg.gap(x[concave]) > 0.1)  # bridged, off the surface
    hoop = res.element_fields["hoop_stretch"]
    assert np.median(hoop) == pytest.approx(girth / fabric.zone.initial_perimeter_mm, rel=1e-2)
    assert res.mean_pressure_kpa == pytest.approx(uniform_state(fabric, girth).pressure_kpa, rel=2e-2)


def test_a_scan_is_smoothed_its_axis_fitted_and_the_results_overlay_the_input(scans):
    leg = cf.ScannedLeg.from_file(scans["tilted"], fabric_centre_height_mm=75.0)
    assert np.allclose(leg.rotation[:, 2], [np.sin(np.radians(8)), 0, np.cos(np.radians(8))], atol=1e-6)
    assert leg.perimeter_mm == pytest.approx(2 * math.pi * 38.0, rel=2e-3) and leg.deviation_mm < 0.1
    fabric = cf.Fabric(cf.Zone(150.0, 1.0, length_mm=20.0))
    res = cf.solve(fabric, leg)
    assert res.report["model"]["kind"] == "full" and res.report["leg"]["largest_deviation_mm"] == leg.deviation_mm
    assert res.mean_pressure_kpa == pytest.approx(uniform_state(fabric, leg.perimeter_mm).pressure_kpa, rel=1e-2)
    # the fabric in the input frame lies on the input cylinder: radius 38 about the tilted axis
    x_in = leg.to_input_frame(res.positions_mm) - [120.0, -30.0, 5.0]
    axis = np.array([np.sin(np.radians(8)), 0, np.cos(np.radians(8))])
    radial = x_in - np.outer(x_in @ axis, axis)
    assert np.allclose(np.linalg.norm(radial, axis=1)[res.contact_pressure_kpa > 0], 38.0, atol=0.05)
    assert pickle.loads(pickle.dumps(leg)) == leg and leg.with_radius(10.0) != leg


def test_the_shipped_makehuman_leg_reads_with_its_measured_girths():
    leg = cf.ScannedLeg.from_file(cf.legs.MAKEHUMAN_LEFT_LEG)
    assert leg.valid_mm[0] < 150 and leg.valid_mm[1] > 700
    assert leg.at_height(160.0).perimeter_mm == pytest.approx(203.1, rel=0.02)  # README: B
    assert leg.at_height(375.0).perimeter_mm == pytest.approx(350.0, rel=0.02)  # C, across the tilted axis
    assert leg.deviation_mm < 4.0


@pytest.mark.parametrize("make, match", [
    (lambda d: cf.LegProfile((0, 50, 40), (200, 210, 220)), "heights_mm must increase"),
    (lambda d: cf.LegProfile((0, 50), (200, -1)), "girths_mm must be > 0"),
    (lambda d: cf.LegProfile((0, 50, 90), (200, 210)), "one girth per height"),
    (lambda d: cf.LegProfile((0, float("nan")), (200, 210)), "finite numbers"),
    (lambda d: cf.LegProfile((0, 50), (200, 210), fabric_centre_height_mm=80), "fabric_centre_height_mm"),
    (lambda d: cf.LegProfile((0, 50), (200, 210), aspect_ratio=0.5), "aspect_ratio"),
    (lambda d: cf.FacetedLeg(230, 0), "facet_mm"),
    (lambda d: cf.ScannedLeg.from_file(cf.legs.MAKEHUMAN_LEFT_LEG, fabric_centre_height_mm=900.0),
     "fabric_centre_height_mm 900: outside the leg surface's heights"),
    (lambda d: cf.FacetedLeg(230, -2.0), "facet_mm"),
    (lambda d: cf.ScannedLeg.from_file(d / "missing.stl"), "no such file"),
    (lambda d: cf.ScannedLeg.from_file((d / "junk.ply").write_text("ply\nformat nonsense 9\n") and d / "junk.ply"),
     "meshio cannot read"),
    (lambda d: cf.ScannedLeg.from_file((d / "empty.stl").write_text("solid nothing\nendsolid\n") and d / "empty.stl"),
     "no surface faces"),
    (lambda d: cf.ScannedLeg.from_file(write_leg_surface(d / "m.ply", lambda t, z: 0.04 + 0 * t + 0 * z, (0, 0.2))),
     "is it in metres"),
    (lambda d: cf.ScannedLeg.from_file(write_leg_surface(d / "star.ply", lambda t, z: 40 * (1 + 0.5 * np.cos(5 * t)) + 0 * z,
                                                         (0, 60), around=400), axis=([25, 0, 0], [0, 0, 1])),
     "not star-shaped about the axis"),
    (lambda d: cf.ScannedLeg.from_file(write_leg_surface(d / "off.ply", lambda t, z: 40 + 0 * t + 0 * z, (0, 60)),
                                       axis=([70, 0, 0], [0, 0, 1])), "not closed round the axis"),
    (lambda d: cf.ScannedLeg.from_file(write_leg_surface(d / "ok.ply", lambda t, z: 40 + 0 * t + 0 * z, (0, 60)),
                                       axis=([0, 0, 0], [0, 0, 0])), "non-zero direction"),
])
def test_bad_legs_are_refused_naming_the_input(make, match, tmp_path):
    with pytest.raises(cf.InputError, match=match):
        make(tmp_path)


def test_a_fabric_placed_off_the_leg_and_a_leg_it_never_touches():
    fabric = cf.Fabric.paper("ankle")
    short = cf.LegProfile((0.0, 30.0), (220.0, 230.0))  # shorter than the 50 mm tube
    with pytest.raises(cf.InputError, match="outside the leg's surface"):
        cf.solve(fabric, short)
    loose = cf.solve(fabric, cf.LegProfile((0.0, 200.0), (140.0, 145.0)))
    assert not loose.contact and loose.mean_pressure_kpa == 0.0


class ShiftedProfile(cf.LegProfile):
    """A tapered profile whose sections are centred off its axis by a constant (12, -7) mm."""

    def centreline(self, z):
        n = len(z)
        return np.tile([12.0, -7.0], (n, 1)), np.zeros((n, 2)), np.zeros((n, 2))

    def symmetry(self):
        return frozenset()


def test_a_leg_centred_off_its_axis_gives_the_same_stocking_moved_by_that_offset():
    """Each node's unknowns are about its height's section centre: a constant centre is a rigid shift."""
    st = cf.Stocking([cf.StockingZone("lower", 0.0, 30.0, 60.0, 1.0), cf.StockingZone("upper", 30.0, 60.0, 75.0, 0.8)])
    heights, girths = (-10.0, 10.0, 50.0, 70.0), (84.0, 84.0, 98.0, 98.0)
    plain = cf.solve(st, cf.LegProfile(heights, girths), model="full", points_mm={"B": 15.0, "C": 45.0})
    shifted = cf.solve(st, ShiftedProfile(heights, girths), points_mm={"B": 15.0, "C": 45.0})
    assert shifted.report["model"]["kind"] == "full"
    assert np.allclose(shifted.positions_mm - [12.0, -7.0, 0.0], plain.positions_mm, atol=1e-6)
    assert np.allclose(shifted.centred_positions_mm, plain.positions_mm, atol=1e-6)
    # the same equilibrium reached along another path (off the axis the leg is not axisymmetric): to the solver's tolerance
    assert np.allclose(shifted.contact_pressure_kpa, plain.contact_pressure_kpa, rtol=1e-4, atol=1e-8)
    assert shifted.band_max_location["angle_deg"] == pytest.approx(plain.band_max_location["angle_deg"], abs=1e-6)
    with pytest.raises(cf.InputError, match="centreline"):
        cf.solve(st, ShiftedProfile(heights, girths), free_z=True)


@pytest.mark.slow  # about 10 s: in make test-slow (CI runs both)
def test_a_bent_scan_followed_along_its_centreline(scans):
    """A leg whose sections' centres bend 25 mm off the fitted axis: read about its centreline, the tube lies
    on it (every band node in contact, no penetration) at about the pressure of the same sections stacked
    straight (the tilt of the leg where the fabric sits changes it by 1.6 %, measured); read about the straight
    axis fitted near the fabric (the sections there are still star-shaped about it) it agrees within 0.2 %."""
    straight_path = write_leg_surface(scans["bent"].parent / "straight.stl",
                                      lambda t, z: (36.0 + 0.03 * z) * (1 + 0.05 * np.cos(2 * t)), (0, 200),
                                      around=180, levels=101)
    fabric = cf.Fabric(cf.Zone(180.0, 0.6, length_mm=50.0))
    bent = cf.ScannedLeg.from_file(scans["bent"], fabric_centre_height_mm=100.0, centreline=True)
    assert bent.report()["centreline_travel_mm"] > 20.0
    assert cf.ScannedLeg.from_file(scans["bent"], fabric_centre_height_mm=100.0).centreline(np.zeros(1)) is None
    res = cf.solve(fabric, bent)
    gap = bent.gap(res.positions_mm)[res.band_mask]
    assert np.abs(gap).max() < 1e-6 and np.all(res.contact_pressure_kpa[res.band_mask] > 0)
    straight = cf.solve(fabric, cf.ScannedLeg.from_file(straight_path, fabric_centre_height_mm=100.0))
    assert res.mean_pressure_kpa == pytest.approx(straight.mean_pressure_kpa, rel=0.03)
    assert abs(res.mean_pressure_kpa / straight.mean_pressure_kpa - 1) > 5e-3  # the tilt is seen
    assert cf.scene.build_leg({**bent.inputs(), "surface": str(scans["bent"])}, ".") == bent


def test_a_compressed_knit_on_a_cone_is_warned_with_where_and_how_much():
    """With only the cut edges held axially the courses slide down a 10 deg cone and the knit is compressed
    axially (a knit would wrinkle): warned with the smallest principal stretch, its height and zone. The same
    tube held axially is not compressed and not warned."""
    import re

    from compfem.observables import render_text

    alpha = math.radians(10.0)
    fabric = cf.Fabric(cf.Zone(30.0, 1.0, length_mm=22.0, helices=0), yarn=cf.YarnCurve.linear(0.05, max_strain=2.0))
    leg = cf.LegProfile((0.0, 44.0), (36.0, 36.0 + 2 * math.pi * 44.0 * math.tan(alpha)), fabric_centre_height_mm=22.0)
    from compfem.plausibility import PlausibilityWarning

    with pytest.warns(PlausibilityWarning, match="the knit is compressed"):
        res = cf.solve(fabric, leg, free_z="interior", model="full")
    said = [w for w in res.warnings if "the knit is compressed" in w]
    assert len(said) == 1 and "(axially)" in said[0] and "zone 'custom'" in said[0]
    stretch, height = map(float, re.search(r"stretch is ([\d.]+) at ([\d.]+) mm", said[0]).groups())
    # the reported stretch is at most the smallest axial stretch of the elements away from the cut edges
    x, Z = res.positions_mm, fabric.mesh.material_coordinates[1][fabric.mesh.cells].mean(axis=0)
    inside = (Z >= 10.0) & (Z <= 12.0)
    assert stretch <= res.element_fields["axial_stretch"][inside].min() + 1e-3 and stretch < 0.8
    assert 11.0 + 10.0 <= height + 11.0 <= 33.0 + 11.0  # on the leg, within the fabric less its edge zones
    s = res.summary()
    assert s["compression"]["smallest_principal_stretch"] == pytest.approx(stretch, abs=5e-4)
    assert s["compression"]["direction"] == "axial" and s["compression"]["height_mm"] == pytest.approx(height, abs=0.05)
    assert f"warning: {said[0]}" in render_text(res, s)  # in the result's text as well
    held = cf.solve(fabric, leg, model="full")
    assert not [w for w in held.warnings if "compressed" in w] and held.summary()["compression"] is None
    assert "compressed" not in render_text(held, held.summary())
    assert held.element_fields["axial_stretch"].min() >= 1.0 - 1e-9
