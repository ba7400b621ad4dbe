"""A pressure probe between fabric and leg: the lens's kinematics against finite differences, a lens of
vanishing thickness reads the pressure without it, the reading rises with the thickness, and the force on
the lens balances the fabric's load over it."""

import json

import numpy as np
import pytest

import compfem as cf
from compfem.probe import Probe, probe_reading_kpa

FABRIC = cf.Fabric(cf.Zone(148.0, 0.8, length_mm=100.0))  # coarse: 118 columns, 80 courses
LEG = cf.Cylinder(230.0)


def points_on_lens(leg, rng, n=80):
    """Points near the probed surface: over the sensing face and its rim (the face's edge inside the dome)
    and outside the dome, away from the dome's edge (where the lens is C1 only: its curvature jumps)."""
    theta0, z0, r0 = leg._centre
    b = leg.probe.dome_radius_mm
    s = np.concatenate([rng.uniform(0.0, 0.9 * b, n // 2), rng.uniform(1.1 * b, 1.6 * b, n - n // 2)])
    phi = rng.uniform(0, 2 * np.pi, n)
    theta, z = theta0 + s * np.cos(phi) / r0, z0 + s * np.sin(phi)
    rho = leg.section_radius(theta, z) * rng.uniform(0.97, 1.03, n)
    return np.column_stack([rho * np.cos(theta), rho * np.sin(theta), z])


@pytest.mark.parametrize("base", [LEG, cf.EllipticCylinder(230.0, 1.3)], ids=["cylinder", "ellipse"])
def test_the_lens_gap_gradient_and_hessian_against_finite_differences(base, rng, check_gap_derivatives):
    leg = Probe(thickness_mm=2.0, diameter_mm=40.0, angle_deg=30.0).on(base, FABRIC)
    check_gap_derivatives(leg, points_on_lens(leg, rng), 1e-6, (1e-6, 1e-7), (1e-5, 1e-6))
    # points straddling the sensing face's edge (inside the dome: the gap is smooth there)
    theta0, z0, r0 = leg._centre
    a, b = leg.probe.radius_mm, leg.probe.dome_radius_mm
    phi = rng.uniform(0, 2 * np.pi, 20)
    s = a + rng.uniform(-0.5, 0.5, 20)
    theta, z = theta0 + s * np.cos(phi) / r0, z0 + s * np.sin(phi)
    rho = leg.section_radius(theta, z) + rng.uniform(-0.5, 0.5, 20)
    check_gap_derivatives(leg, np.column_stack([rho * np.cos(theta), rho * np.sin(theta), z]), 1e-6, (1e-6, 1e-7),
                          (1e-5, 1e-6))
    # the lens: its thickness at the centre, nothing outside the dome, zero slope at the dome's edge (C1),
    # a slope at the sensing face's edge (the face's rim rises from the skin: no flat crown over the face)
    assert b == pytest.approx(1.25 * a)
    assert leg.section_radius(theta0, z0) == pytest.approx(r0 + 2.0)
    assert leg.section_radius(theta0, z0 + b + 1e-9) == pytest.approx(r0)
    edge = leg.lens(np.array([theta0]), np.array([z0 + b - 1e-6]))
    assert abs(edge[0][0]) < 1e-10 and abs(edge[3][0]) < 1e-5
    rim = leg.lens(np.array([theta0]), np.array([z0 + a]))
    assert rim[3][0] < -0.05 * 2.0 / a  # falling outward at the face's edge
    # the gradient is continuous across the dome's edge (C1): one-sided values meet
    inside, outside = (leg.gap_gradient(np.array([[r0 * np.cos(theta0), r0 * np.sin(theta0), z0 + b + d]]))
                       for d in (-1e-7, 1e-7))
    assert np.allclose(inside, outside, atol=1e-6)


def paper_ankle_section(length_mm):
    paper = cf.Fabric.paper("ankle")
    z = paper.zone
    return cf.Fabric(cf.Zone(z.initial_perimeter_mm, z.course_density_per_mm, length_mm=length_mm,
                             thickness_mm=z.thickness_mm, helices=z.helices, name="ankle"),
                     shell=paper.shell, yarn=paper.yarn)


@pytest.mark.slow  # four whole tubes of 52k DOFs: in make test-slow, which CI runs
def test_a_lens_reads_more_the_thicker_it_is_from_zero_and_more_than_without_it():
    """The paper's ankle at 240 mm, a 40 mm lens on an 80 mm section (four whole tubes of 52k DOFs: about
    40 s): its rim rises from the skin, so the fabric turns over the sensing face's edge and the reading
    rises from the pressure without it. A lens whose rim is its face's edge (zero slope there) read less
    than without it until the fabric bridged its rim: 2.2870 kPa at 0.5 mm against 2.2898 here."""
    fabric, leg = paper_ankle_section(80.0), cf.Cylinder(240.0)
    without = cf.solve(fabric, leg).mean_pressure_kpa
    readings = [cf.solve(fabric, Probe(diameter_mm=40.0, thickness_mm=t).on(leg, fabric)).probe_reading_kpa
                for t in (0.5, 1.0, 2.0, 4.0)]
    assert np.all(np.diff(readings) > 0), readings
    assert readings[0] > without, (readings, without)


def test_a_vanishing_lens_reads_the_pressure_without_it_and_a_thicker_one_more():
    plain = cf.solve(FABRIC, LEG, model="full")  # the probed scene is solved whole
    readings = []
    for t in (0.0, 2.0):
        res = cf.solve(FABRIC, Probe(thickness_mm=t, diameter_mm=40.0).on(LEG, FABRIC))
        assert res.report["model"]["kind"] == "full" and "probe" in res.report["model"]["reason"]
        readings.append(probe_reading_kpa(res))
        if t == 0.0:  # the pressure without the probe over the same nodes, to the solver's tolerance
            over = res.probe_footprint
            without = np.sum((plain.contact_pressure_kpa * plain.nodal_area_mm2)[over]) / np.sum(plain.nodal_area_mm2[over])
            assert readings[0] == pytest.approx(without, rel=1e-7)
            assert readings[0] == pytest.approx(plain.mean_pressure_kpa, rel=1e-4)
        # the contact forces on the lens, summed as vectors, point along the probe's axis (the lens and the
        # fabric round it are symmetric about it)
        over = res.probe_footprint
        normal = res.leg.gap_gradient(res.positions_mm[over])
        force = (res.contact_pressure_kpa[over] * res.nodal_area_mm2[over])[:, None] * normal / np.linalg.norm(
            normal, axis=1, keepdims=True)
        total = force.sum(axis=0)
        axis = res.leg.centre_point_mm * [1, 1, 0] / np.linalg.norm(res.leg.centre_point_mm[:2])
        assert np.linalg.norm(total - (total @ axis) * axis) < 0.02 * abs(total @ axis)
        assert res.summary()["probe_reading_kpa"] == readings[-1]
    assert readings[1] > readings[0]  # on this coarse 148 mm tube; see the README's limitations for a 50 mm lens
    assert probe_reading_kpa(plain) is None


@pytest.mark.parametrize("make, match", [
    (lambda: Probe(thickness_mm=-1.0), "thickness_mm"),
    (lambda: Probe(thickness_mm=float("nan")), "thickness_mm"),
    (lambda: Probe(diameter_mm=0.0), "diameter_mm"),
    (lambda: Probe(kind="balloon"), "kind"),
    (lambda: Probe(diameter_mm=60.0).on(LEG, FABRIC), "to spare"),
    (lambda: Probe(height_mm=10.0, diameter_mm=20.0).on(LEG, FABRIC), "to spare"),
    (lambda: Probe().on(Probe(diameter_mm=20.0).on(LEG, FABRIC), FABRIC), "one probe"),
    (lambda: Probe(diameter_mm=20.0).on(cf.LegProfile((0.0, 200.0), (230.0, 260.0)), cf.Stocking(
        [cf.StockingZone("a", 50.0, 100.0, 148.0, 1.0), cf.StockingZone("b", 100.0, 150.0, 160.0, 1.0)])), "stocking"),
    (lambda: Probe(kind="bladder", air_volume_ml=0.0), "air_volume_ml"),
    (lambda: Probe(kind="bladder", thickness_mm=1.0), "thickness_mm goes with kind = 'rigid'"),
    (lambda: Probe(air_volume_ml=1.0), "air_volume_ml goes with kind = 'bladder'"),
])
def test_bad_probes_are_refused_naming_the_input(make, match):
    with pytest.raises(cf.InputError, match=match):
        make()


PROBE_SCENE = """
[zone]
initial_perimeter_mm = 148
course_density_per_mm = 0.8
length_mm = 100
[leg]
perimeter_mm = 230
[probe]
kind = "rigid"
diameter_mm = 30
thickness_mm = {thickness}
angle_deg = 45
"""


def test_a_probe_from_a_scene_file_reads_in_the_json_and_bad_probes_are_one_line(tmp_path, capsys):
    from compfem.cli import main
    from compfem.scene import build_scene, read_scene

    scene = tmp_path / "probe.toml"
    scene.write_text(PROBE_SCENE.format(thickness=1.5))
    assert main(["solve", str(scene), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["probe_reading_kpa"] > out["mean_pressure_kpa"] > 0 and "footprint" in out["probe_note"]
    assert "probe" in out["model"]["reason"]
    # the class line a sensor user reads: the reading's class, named, beside the band mean's
    assert out["probe_compression_classes"] == cf.standards.compression_classes(out["probe_reading_mmhg"])
    assert main(["solve", str(scene)]) == 0
    text = capsys.readouterr().out.splitlines()
    [line] = [t for t in text if t.startswith("compression class")]
    assert (f"at the probe's reading {out['probe_reading_mmhg']:.1f} mmHg" in line
            and f"at the band mean {out['mean_pressure_mmhg']:.1f} mmHg" in line), line
    tables = build_scene(read_scene(scene)).tables()
    assert tables["probe"] == {"kind": "rigid", "diameter_mm": 30.0, "thickness_mm": 1.5, "angle_deg": 45.0,
                               "height_mm": 51.25}  # the default height written as placed: the fabric's centre
    for thickness in ("-1", "nan", '"thick"'):
        scene.write_text(PROBE_SCENE.format(thickness=thickness))
        assert main(["solve", str(scene)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "thickness_mm" in err[0]


def test_the_bladder_load_tangent_against_finite_differences(rng):
    from compfem.probe import BladderPressure

    leg = cf.EllipticCylinder(230.0, 1.3)
    x = np.column_stack([rng.uniform(30, 45, 20) * np.cos(t := rng.uniform(-1, 1, 20)),
                         rng.uniform(30, 45, 20) * np.sin(t), rng.uniform(0, 10, 20)])
    load = BladderPressure(rng.uniform(size=20) > 0.3, None, 2e-3)
    load.areas_mm2 = rng.uniform(1, 3, load.nodes.sum())
    energy, forces, K = load.potential(leg, x, 0.5)
    h = 1e-6
    for i in range(3):
        step = np.zeros_like(x)
        step[:, i] = h
        assert np.allclose((load.potential(leg, x + step, 0.5)[1] - load.potential(leg, x - step, 0.5)[1]) / (2 * h),
                           K[:, :, i], rtol=1e-5, atol=1e-9)
        # the forces are the energy's gradient, node by node (each node's energy depends on it alone)
        e_plus = -load.pressure_mpa * load.areas_mm2 * leg.gap((x + step)[load.nodes], 0.5)
        e_minus = -load.pressure_mpa * load.areas_mm2 * leg.gap((x - step)[load.nodes], 0.5)
        assert np.allclose((e_plus - e_minus) / (2 * h), forces[load.nodes, i], rtol=1e-6, atol=1e-10)
    assert energy == pytest.approx(-load.pressure_mpa * load.volume_mm3(leg, x, 0.5))


def test_a_bladder_reports_the_whole_readings_wall_time_not_its_last_solves():
    """A small bladder on a short coarse tube (about 15 s): its reading is about ten solves of the gas law."""
    import time

    fabric = cf.Fabric(cf.Zone(148.0, 0.8, length_mm=40.0))
    leg = Probe(kind="bladder", diameter_mm=20.0, air_volume_ml=0.3).on(LEG, fabric)
    t0 = time.perf_counter()
    res = cf.solve(fabric, leg)
    wall = time.perf_counter() - t0
    report = res.report
    assert report["probe"]["solves"] > 2
    assert 0.9 * wall <= report["wall_time_s"] <= wall
    assert report["probe"]["last_solve_wall_time_s"] < 0.7 * report["wall_time_s"]
    assert report["newton_iterations"] > report["probe"]["last_solve_newton_iterations"]
    assert res.summary()["wall_time_s"] == report["wall_time_s"]


@pytest.mark.slow
def test_a_bladder_obeys_the_gas_law_reads_more_with_more_air_and_little_air_reads_the_pressure_without():
    """About a minute: each reading is ten solves (make test-slow)."""
    plain = cf.solve(FABRIC, LEG, model="full")
    readings = []
    for air_ml in (0.01, 1.0):
        res = cf.solve(FABRIC, Probe(kind="bladder", diameter_mm=40.0, air_volume_ml=air_ml).on(LEG, FABRIC))
        report = res.report["probe"]
        assert abs(report["gas_law_residual"]) < 1e-6
        p = 1e-3 * report["gauge_pressure_kpa"]
        assert (0.101325 + p) * report["air_volume_mm3"] == pytest.approx(0.101325 * 1e3 * air_ml, rel=1e-6)
        readings.append(res.probe_reading_kpa)
    # a pouch of almost no air lifts the fabric only where it presses: it reads the pressure without it
    assert readings[0] == pytest.approx(plain.mean_pressure_kpa, rel=0.01)
    assert readings[1] > 1.05 * readings[0]
