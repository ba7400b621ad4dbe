"""A graduated stocking: zones knitted as one tube, its profile and measuring points, the standards'
checks, inverse design, size charts, scene files and the CLI."""

import json
import math
import re

import numpy as np
import pytest
from conftest import run_cli

import compfem as cf
from compfem import gallery
from compfem.contact import RigidContact
from compfem.design import design, parse_target, recheck
from compfem.errors import InputError
from compfem.hoop import polygon_pressure_kpa
from compfem.model import Model
from compfem.scene import Scene, build_scene, read_scene, to_toml
from compfem.sizes import SizeChart
from compfem.contact import default_penalty
from compfem.system import System
from compfem.standards import STANDARDS, check_all, standard
from compfem.stocking import StockingZone, knit_hoop_pressure_kpa
from compfem.plausibility import PlausibilityWarning
from compfem.units import kpa_to_mmhg, mmhg_to_kpa

from test_model import _fd_check

Z = StockingZone


def small_stocking(**options):
    """Two small zones (P0 60 and 75 mm, Cd 1 and 0.8 /mm) from 0 to 60 mm: a whole tube of a few thousand nodes."""
    return cf.Stocking([Z("lower", 0.0, 30.0, 60.0, 1.0), Z("upper", 30.0, 60.0, 75.0, 0.8)], **options)


SMALL_LEG = cf.LegProfile((-10.0, 10.0, 50.0, 70.0), (84.0, 84.0, 98.0, 98.0))


@pytest.mark.parametrize("fabric", [cf.Fabric.paper("ankle"), gallery.designs()["stiff yarn ankle"][0],
                                    gallery.designs()["user zone"][0]], ids=["paper ankle", "stiff yarn", "user zone"])
def test_a_single_zone_stocking_is_exactly_that_zone(fabric):
    z = fabric.zone
    stocking = cf.Stocking([Z(z.name, 0.0, z.length_mm, z.initial_perimeter_mm, z.course_density_per_mm)],
                           thickness_mm=z.thickness_mm, shell=fabric.shell, yarn=fabric.yarn)
    assert stocking.mesh.n_nodes == fabric.mesh.n_nodes and stocking.zone.rows == z.rows
    assert np.allclose(stocking.mesh.reference_positions, fabric.mesh.reference_positions, atol=1e-9)
    assert np.allclose(stocking.mesh.connector_rest_length_mm, fabric.mesh.connector_rest_length_mm, rtol=1e-12)
    leg = cf.Cylinder(1.5 * z.initial_perimeter_mm)
    a, b = cf.solve(fabric, leg, model="sector"), cf.solve(stocking, leg, model="sector")
    # the same tube: the same equilibrium up to the solver tolerance (the two paths start differently: the
    # stocking from its per-node hoop balance, its sector image nodes leave the contact to their masters;
    # measured: 2e-6 node by node, 2e-9 in the band mean)
    assert np.allclose(a.contact_pressure_kpa, b.contact_pressure_kpa, rtol=1e-5, atol=1e-9)
    assert b.stocking_band_mean_pressure_kpa == pytest.approx(a.mean_pressure_kpa, rel=2e-3)
    assert b.mean_pressure_kpa is None and b.summary()["compression_classes"] is None  # a cylinder has no point B
    assert b.point_pressure(z.length_mm / 2)[0] == pytest.approx(a.laplace_pressure_kpa, rel=2e-3)


def test_knit_ramps_smoothly_and_keeps_one_column_count():
    st = gallery.paper_stocking()
    knit = st.zone
    assert knit.cells_around == 217  # the ankle's round(148 x 1.467); the calf alone would have 209
    h = np.linspace(150, 250, 2001)
    P, Cd = knit.perimeter_at(h), knit.course_density_at(h)
    assert P[0] == 148 and P[-1] == 196 and Cd[0] == 1.467 and Cd[-1] == 1.067
    # continuous and monotone, no steeper than the half sine's slope pi/2 x 48 mm over the ramp's length
    width = knit.transition_lengths_mm[0]
    assert np.all(np.diff(P) >= 0) and np.max(np.diff(P)) <= 0.5 * math.pi * 48 / width * (h[1] - h[0]) * 1.001
    assert width == pytest.approx(4 * 0.5 * (1 / 1.467 + 1 / 1.067))
    assert np.all(P[np.abs(h - 200) > width / 2 + 1e-9] % 48 == 148 % 48)  # constant outside the ramp
    heights = knit.height_at_course(np.arange(knit.rows + 1))
    assert np.allclose(np.diff(heights)[:50], 1 / 1.467) and np.allclose(np.diff(heights)[-50:], 1 / 1.067)


def test_graded_membrane_contact_tangent_matches_finite_differences(rng):
    st = small_stocking(shell=cf.membrane_law("svk", 0.05, 0.3))
    zones = list(st.zones)
    zones[1] = zones[1].replace(shell=cf.NeoHookean(0.08, 0.2), yarn=gallery.stiff_yarn())  # a law and yarn per zone
    st = st.with_zones(zones)
    for sector in (None, 1):
        model = Model(st, sector_columns=sector)
        groups = st.material_groups(model.mesh.element_courses)  # a law and a yarn per zone
        assert len(groups) == 2 and all(yarn is not None for _, _, yarn, _ in groups) and model.has_yarn
        q = model.Q.copy()
        q[:, 0] *= 1.3
        q = model.expand(q, 0.02 * rng.standard_normal(model.n_dofs))
        leg = SMALL_LEG
        lam = 1e-3 * model.reference_nodal_area
        contact = RigidContact(leg, lam, default_penalty(model, 0.3), 0.0, 1e-2 * float(np.median(lam)), model.contact_nodes)
        tangent_err, residual_err = _fd_check(System.of_fabric(model, [contact]).evaluate, model.expand, q, model.n_dofs, rng)
        assert tangent_err < 1e-6 and residual_err < 1e-6


def test_zones_on_a_cylinder_meet_their_own_hoop_balance():
    st = small_stocking()
    leg = cf.Cylinder(90.0)
    res = cf.solve(st, leg)
    assert res.report["model"]["kind"] == "sector"
    for k, h in ((0, 12.0), (1, 48.0)):  # each zone's discrete hoop balance (its 60-gon on the leg), exactly
        assert res.point_pressure(h)[0] == pytest.approx(polygon_pressure_kpa(st.zone_fabric(k), 90.0), rel=1e-3)
        assert res.point_pressure(h)[0] == pytest.approx(cf.uniform_state(st.zone_fabric(k), 90.0).pressure_kpa, rel=5e-3)


def test_profile_follows_the_local_hoop_balance_and_the_points_are_found():
    res = cf.solve(gallery.paper_stocking(), gallery.paper_size_leg())
    assert res.report["model"]["kind"] == "sector"
    points = res.points()
    assert set(points) == {"B", "C"}  # found on the girth: narrowest below the calf, then widest
    assert points["B"]["height_mm"] == pytest.approx(120, abs=2.5) and points["C"]["height_mm"] == pytest.approx(330, abs=2.5)
    for p in points.values():
        assert p["mean_pressure_kpa"] == pytest.approx(p["hoop_reference_kpa"], rel=5e-3)
    assert points["C"]["ratio_to_B"] == pytest.approx(points["C"]["mean_pressure_kpa"] / points["B"]["mean_pressure_kpa"])
    prof = res.profile()
    away = (np.abs(prof["height_mm"] - 200) > 10) & (prof["height_mm"] > 100) & (prof["height_mm"] < 390)
    assert np.allclose(prof["mean_pressure_kpa"][away], prof["hoop_reference_kpa"][away], rtol=1e-2)
    summary = res.summary()
    assert summary["classes"]["fr"]["class_at_B"] == "2" and len(summary["profile"]) == len(prof["height_mm"])
    json.dumps(summary)


def test_sector_and_whole_stocking_agree_at_every_point_on_an_axisymmetric_taper():
    """The sector's state read at each tube node's own height: a node one turn round its helix lies a pitch
    (here 0.25 mm of radius on the calf's slope) above its sector node. Read by the screw map the calf
    points were 1 % low."""
    st = cf.Stocking([Z("ankle", 100.0, 150.0, 148.0, 1.467), Z("calf", 150.0, 200.0, 196.0, 1.067)])
    leg = cf.LegProfile((80.0, 120.0, 220.0), (230.0, 226.0, 300.0))
    points = {"B": 125.0, "C": 175.0}
    sector = cf.solve(st, leg, points_mm=points)
    whole = cf.solve(st, leg, points_mm=points, model="full")
    assert sector.report["model"]["kind"] == "sector" and "stocking" in sector.report["model"]["reason"]
    for name in points:
        assert sector.points()[name]["mean_pressure_kpa"] == pytest.approx(whole.points()[name]["mean_pressure_kpa"], rel=2e-3)
    rows, whole_rows = sector.profile(), whole.profile()
    assert np.allclose(rows["height_mm"], whole_rows["height_mm"], atol=5e-3)  # area-weighted row heights
    z = rows["height_mm"]
    away = (z > 110.0) & (z < 190.0) & (np.abs(z - 150.0) > 5.0)  # the band less the transition's courses
    assert np.allclose(rows["mean_pressure_kpa"][away], whole_rows["mean_pressure_kpa"][away], rtol=3e-3)
    gap = np.hypot(*sector.positions_mm[:, :2].T) - leg.section_radius(0.0, sector.positions_mm[:, 2])
    assert np.abs(gap[sector.band_mask]).max() < 1e-3  # on the leg, not a pitch's slope inside it


def test_standards_check_names_sources_and_never_checks_an_unsourced_rule():
    checks = check_all({"B": 25.0, "C": 19.0, "D": 19.0, "G": 9.0})
    ral = checks["ral"]
    assert ral["class_at_B"] == "II" and ral["class_margin_mmhg"] == pytest.approx(2.5)  # class II from 22.5 (23 rounded)
    # "below the knee at most 70 %" is read at D; C, on the calf, has no ratio limit in the summaries
    assert not any(r.get("point") == "C" for r in ral["rules"])
    below_knee = next(r for r in ral["rules"] if r.get("point") == "D")
    assert below_knee["passed"] is False and below_knee["margin"] == pytest.approx(0.70 - 0.76)
    assert "RAL-GZ 387" in below_knee["source"] and not ral["passed"]
    assert all(not r["checked"] for r in checks["fr"]["rules"]) and checks["fr"]["rules"][0]["status"] == "unsourced"
    sigel = checks["sigel"]["rules"]
    assert {r["point"] for r in sigel} == {"C", "G"} and "Arch Surg" in sigel[0]["source"]
    assert checks["uk"]["class_at_B"] == "III" and checks["fr"]["class_at_B"] == "3"
    assert STANDARDS["fr"].compression_class(36) == "3"  # a shared limit takes the lower class
    with pytest.raises(InputError, match="standard must be one of"):
        standard("din")


def test_design_reaches_the_targets_and_a_yarn_change_moves_them():
    st, leg = gallery.paper_stocking(), gallery.paper_size_leg()
    targets = {"B": mmhg_to_kpa(18.0), "C": mmhg_to_kpa(11.0)}
    found = design(st, leg, targets)
    assert all(abs(e) <= 5e-3 for e in found.margins.values())
    assert found.stocking.zones[0].initial_perimeter_mm < 148  # a tighter ankle for more pressure
    again = cf.solve(found.stocking, leg)
    assert again.points()["B"]["mean_pressure_kpa"] == pytest.approx(found.reached_kpa["B"], rel=1e-9)
    change, _ = recheck(found, yarn=gallery.stiff_yarn())
    assert all(after > before * 2 for before, after, _ in change.values())  # 3 x the yarn force, the shell's share aside
    by_density = design(st, leg, targets, vary="course_density_per_mm")
    assert all(abs(e) <= 5e-3 for e in by_density.margins.values())
    assert by_density.stocking.zones[0].initial_perimeter_mm == 148


def test_unreachable_targets_say_which_and_why():
    st, leg = gallery.paper_stocking(), gallery.paper_size_leg()
    with pytest.raises(InputError, match="target 30.0 mmHg in zone 'calf'.*beyond its data"):
        design(st, leg, {"C": mmhg_to_kpa(30.0)})
    with pytest.raises(InputError, match="both lie in zone 'ankle'"):
        design(st, leg, {"B": 2.0, "B1": 1.9}, points_mm={"B1": 150.0})
    with pytest.raises(InputError, match="height is not known"):
        design(st, leg, {"D": 1.0})
    assert parse_target("C=2.1kPa") == ("C", 2.1)
    for bad in ("B=25", "B=x mmHg", "B=-3mmHg", "25mmHg"):
        with pytest.raises(InputError):
            parse_target(bad)


def test_classes_check_the_profile_above_B_not_only_the_points():
    """The paper stocking on its size-M leg: the ankle zone's pressure climbs with the girth above B (16.5 mmHg)
    to 1.14 x B just below the calf zone; the points alone (C 0.65 x B) said nothing of it."""
    res = cf.solve(gallery.paper_stocking(), gallery.paper_size_leg())
    classes = res.classes()
    profile = res.profile_from_B()
    assert profile["height_mm"][0] == 120.0 and np.all(np.diff(profile["height_mm"]) > 0)
    assert profile["height_mm"][-1] <= 400 - 10 + 1e-9  # the stocking less its top edge
    for key in ("ral", "uk"):
        check = classes[key]
        top = check["profile"]["max_above_B"]
        assert top["height_mm"] == pytest.approx(197, abs=3) and top["ratio_to_B"] == pytest.approx(1.14, abs=0.01)
        rule = next(r for r in check["rules"] if r["kind"] == "non_increasing")
        assert rule["checked"] and not rule["passed"] and not check["passed"]
    assert classes["uk"]["class_at_B"] == "I" and classes["uk"]["profile"]["above_class_mm"][0][1] == pytest.approx(198, abs=3)
    assert classes["fr"]["class_at_B"] == "2" and classes["fr"]["passed"]  # no sourced French rule
    # the smoothed profile is the row profile where it is smooth (one unit cell of a linear profile is its value)
    rows, smooth = res.profile(), res.round_profile()
    inside = (rows["height_mm"] > 130) & (rows["height_mm"] < 190)
    assert np.allclose(np.interp(rows["height_mm"][inside], smooth["height_mm"], smooth["pressure_kpa"]),
                       rows["mean_pressure_kpa"][inside], rtol=2e-3)
    step = res.zone_steps()[0]
    assert step["zones"] == ["ankle", "calf"] and step["below_mmhg"] == pytest.approx(18.8, abs=0.2)
    assert step["above_mmhg"] == pytest.approx(8.3, abs=0.2)
    text = cf.observables.render_text(res, res.summary())
    assert "UK (BS 6612): class I at B" in text and "graduation fails: profile rises to 1.14 x B at 19" in text
    assert "graduation passes" not in text


def test_design_to_a_class_floor_lands_inside_the_class():
    """Issue 30: designing B = 18 mmHg (RAL I's published floor) landed at 17.99 mmHg, "class none"."""
    st, leg = gallery.paper_stocking(), gallery.paper_size_leg()
    ral = STANDARDS["ral"]
    found = design(st, leg, {"B": mmhg_to_kpa(18.0)})  # on the published floor: moved inside, by the tolerance
    reached = found.result.points()["B"]["mean_pressure_mmhg"]
    assert reached == pytest.approx(18.0 / 0.99, rel=5e-3) and reached >= 18.0
    assert ral.compression_class(reached) == "I" and ral.margin_mmhg(reached) > 0.4
    # a target on the class's lower limit is moved inside, by the tolerance, unless exact
    floor = ral.class_band_mmhg("I")[0]
    found = design(st, leg, {"B": mmhg_to_kpa(floor)})
    reached = found.result.points()["B"]["mean_pressure_mmhg"]
    assert ral.compression_class(reached) == "I" and ral.margin_mmhg(reached) > 0.05
    moved = found.moved_targets["B"]
    assert kpa_to_mmhg(moved["given_kpa"]) == pytest.approx(floor) and "inside the class" in moved["reason"]
    assert found.points()["B"]["class"] == "I" and found.points()["B"]["class_margin_mmhg"] > 0.05
    assert "max_ratio" not in found.points()["C"]  # no sourced ratio limit on the calf (RAL's 70 % is at D)
    exact = design(st, leg, {"B": mmhg_to_kpa(floor)}, exact=True)
    assert exact.moved_targets == {} and exact.targets_kpa["B"] == pytest.approx(mmhg_to_kpa(floor))
    # the French table, to one decimal: 15.05 mmHg is where class 2 is classed from, 15.1 where it is published
    from compfem.design import class_safe_target
    assert class_safe_target(STANDARDS["fr"], 15.06, 0.005)[0] == pytest.approx(15.1 / 0.99)
    assert class_safe_target(STANDARDS["fr"], 15.04, 0.005)[0] == pytest.approx(15.0 / 1.01)
    assert class_safe_target(STANDARDS["fr"], 17.0, 0.005) == (17.0, None)


def test_a_three_zone_design_reports_its_profile_checks_and_its_zone_steps():
    """B 27, C 18, D 14 mmHg on the thigh leg with the stiff yarn: the points are met, but the ankle zone climbs to
    1.6 x B under the calf zone, and the calf zone starts at a few mmHg: design says so."""
    st = cf.Stocking([Z("ankle", 100.0, 260.0, 165.0, 1.467), Z("calf", 260.0, 420.0, 261.0, 1.2),
                      Z("knee", 420.0, 520.0, 282.0, 1.2)], yarn=gallery.stiff_yarn(), transition_courses=10)
    targets = {"B": mmhg_to_kpa(27.0), "C": mmhg_to_kpa(18.0), "D": mmhg_to_kpa(14.0)}
    with pytest.warns(PlausibilityWarning, match="computed: the designed profile steps from .* ankle [|] calf"):
        found = design(st, gallery.thigh_leg(), targets, points_mm={"B": 160.0, "C": 380.0, "D": 440.0})
    assert all(abs(e) <= 5e-3 for e in found.margins.values())
    ral = found.checks()["ral"]
    assert ral["class_at_B"] == "II" and not ral["passed"]
    top = ral["profile"]["max_above_B"]
    assert top["ratio_to_B"] > 1.5 and 240 < top["height_mm"] < 260
    steps = {tuple(s["zones"]): s for s in found.zone_steps()}
    assert steps[("ankle", "calf")]["step_of_B"] > 1.0 and steps[("calf", "knee")]["step_of_B"] < 0.2
    assert any("ankle | calf" in w for w in found.warnings)
    text = "\n".join(found.text())
    assert re.search(r"class II, 4\.0\d mmHg above the published 23", text) and re.search(r"C .* no ratio limit sourced here", text)
    assert "Germany (RAL-GZ 387/1): class II at B" in text and "graduation fails: profile rises to 1.6" in text
    summary = found.summary()
    assert summary["standard"] == "ral" and summary["points"]["B"]["class"] == "II"
    json.dumps(summary)


def test_design_messages_speak_the_designers_words():
    st, leg = gallery.paper_stocking(), gallery.paper_size_leg()
    # a reversed graduation is warned before designing (here the calf's target is then out of reach)
    with pytest.warns(PlausibilityWarning, match=r"C/B 1\.08 > 1\): a reversed graduation"):
        with pytest.raises(InputError, match="target 13.0 mmHg in zone 'calf'.* is out of reach"):
            design(st, leg, {"B": mmhg_to_kpa(12.0), "C": mmhg_to_kpa(13.0)})
    from compfem.design import target_warnings
    (above,) = target_warnings({"B": mmhg_to_kpa(40.0)}, STANDARDS["uk"])
    assert "above every class of UK (BS 6612)" in above
    (between,) = target_warnings({"B": mmhg_to_kpa(22.0)}, STANDARDS["ral"])
    assert "between classes I and II" in between
    assert "0.75 is above" in target_warnings({"B": mmhg_to_kpa(24.0), "D": mmhg_to_kpa(18.0)}, STANDARDS["ral"])[0]
    # a knit that cannot be built, said as what the target needs (not "columns = 2815 ...")
    with pytest.raises(InputError, match="out of reach by varying course_density_per_mm: target B 200.0 mmHg needs Cd") as err:
        design(st, leg, {"B": mmhg_to_kpa(200.0)}, vary="course_density_per_mm")
    assert "columns" not in str(err.value)
    # a warning about a value design computed says so (not "was it given per cm?")
    with pytest.warns(PlausibilityWarning) as caught:
        found = design(st, leg, {"B": mmhg_to_kpa(60.0)}, vary="course_density_per_mm")
    messages = [str(w.message) for w in caught]
    cd = [m for m in messages if "course_density_per_mm (Cd)" in m]
    assert cd and all("computed by design for the target B 60.0 mmHg" in m and "per cm" not in m for m in cd)
    assert found.warnings == [w for w in found.warnings if "per cm" not in w]
    out = run_cli("design", "examples/scenes/paper_stocking.toml", "--target", "B=18mmHg", "--target", "B=20mmHg")
    assert out.returncode == 2 and "--target B is given twice" in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_size_chart_checks_each_size_over_its_girths(tmp_path):
    chart_file = tmp_path / "chart.csv"
    chart_file.write_text("# a comment\nsize,point,min_girth_mm,max_girth_mm,height_mm\n"
                          "M,B,220,240,120\nM,C,330,410,330\n")
    chart = SizeChart.from_csv(chart_file)
    leg = chart.leg("M", "max")
    assert leg.girth_mm(120) == pytest.approx(240) and leg.girth_mm(330) == pytest.approx(410)
    check = chart.check(gallery.paper_stocking(), standard="fr", labelled_class="2")
    rows = check.rows
    assert [r["girth"] for r in rows] == ["min", "mid", "max"]
    assert rows[0]["B_mmhg"] < rows[1]["B_mmhg"] < rows[2]["B_mmhg"]  # more girth, more stretch, more pressure
    assert check.sizes_in_class() == {"M": all(r["class"] == "2" for r in rows)}
    check.plot(tmp_path / "sizes.png")
    assert (tmp_path / "sizes.png").stat().st_size > 10000
    for text, message in (("size,point,min_girth_mm,max_girth_mm\n", "header"),
                          ("size,point,min_girth_mm,max_girth_mm,height_mm\nM,B,250,240,120\n", "above max_girth_mm"),
                          ("size,point,min_girth_mm,max_girth_mm,height_mm\nM,C,330,410,330\n", "no point B"),
                          ("size,point,min_girth_mm,max_girth_mm,height_mm\nM,Q,1,2,3\n", "not a measuring point"),
                          ("size,point,min_girth_mm,max_girth_mm,height_mm\nM,B,nan,240,120\n", "min_girth_mm")):
        chart_file.write_text(text)
        with pytest.raises(InputError, match=message):
            SizeChart.from_csv(chart_file)


@pytest.mark.parametrize("zones, message", [
    ([Z("a", 0, 30, 60, 1), Z("b", 20, 60, 70, 1)], "overlap"),
    ([Z("a", 30, 60, 60, 1), Z("b", 0, 30, 70, 1)], "not sorted"),
    ([Z("a", 0, 30, 60, 1), Z("b", 35, 60, 70, 1)], "starts at 35"),
    ([Z("a", 0, 30, 60, 1), Z("b", 30, 32, 70, 1)], "zone 'b' is 2 mm long"),
    ([], "one or more StockingZone"),
])
def test_bad_stockings_name_the_zone(zones, message):
    with pytest.raises(InputError, match=message):
        cf.Stocking(zones)


def test_bad_zone_values_and_a_stocking_outside_the_leg():
    for kwargs, message in ((dict(initial_perimeter_mm=-1), "zone 'a': initial_perimeter_mm"),
                            (dict(course_density_per_mm=float("nan")), "course_density_per_mm"),
                            (dict(end_height_mm=-5), "must lie above start_height_mm"),
                            (dict(start_height_mm="10"), "must be a number")):
        with pytest.raises(InputError, match=message):
            Z(**{**dict(name="a", start_height_mm=0, end_height_mm=30, initial_perimeter_mm=60, course_density_per_mm=1),
                 **kwargs})
    with pytest.raises(InputError, match="height"):
        cf.solve(small_stocking(), cf.LegProfile((20.0, 50.0), (80.0, 90.0)))
    with pytest.raises(InputError, match="a perimeter sweep takes one zone"):
        cf.sweep(small_stocking(), [80, 90])


def test_stocking_scene_files_round_trip(tmp_path):
    scene = build_scene(read_scene("examples/scenes/paper_stocking.toml"))
    assert isinstance(scene.fabric, cf.Stocking) and scene.points_mm == {"B": 120.0, "C": 330.0}
    path = tmp_path / "again.toml"
    path.write_text(to_toml(scene.tables()))
    again = build_scene(read_scene(path))
    assert again == scene and isinstance(again, Scene)
    zones = [dict(z) for z in scene.tables()["zone"]]
    zones[1]["yarn"] = {"strain": [0, 0.5, 1.2], "force_n": [0, 0.1, 0.3]}
    own = build_scene({**scene.tables(), "zone": zones})
    assert own.fabric.zone_yarn(1).max_strain == 1.2 and own.fabric.zone_yarn(0).sha256 == scene.fabric.yarn.sha256


@pytest.mark.parametrize("text, message", [
    ('[[zone]]\nname = "a"\nstart_height_mm = 0\nend_height_mm = 30\ninitial_perimeter_mm = 60\n', "missing course_density_per_mm"),
    ('[[zone]]\nname = "a"\nstart_height_mm = 0\nend_height_mm = 30\ninitial_perimeter_mm = "60"\ncourse_density_per_mm = 1\n',
     "write it without quotes"),
    ('[[zone]]\nname = "a"\nstart_height_mm = 0\nend_height_mm = 30\ninitial_perimeter_mm = 60\ncourse_density_per_mm = 1\nfoo = 2\n',
     "unknown key 'foo'"),
    ('[zone]\npreset = "ankle"\n[points]\nB = 10\n', "goes with a stocking"),
    ('[[zone]]\nname = "a"\nstart_height_mm = 0\nend_height_mm = 30\ninitial_perimeter_mm = 60\ncourse_density_per_mm = 1\n'
     '[points]\nB = 20\nC = 10\n', "points must rise"),
])
def test_bad_stocking_scene_files_exit_2_with_one_line(tmp_path, text, message):
    scene = tmp_path / "bad.toml"
    scene.write_text(text + '[leg]\nshape = "profile"\nheights_mm = [-10, 40]\ngirths_mm = [80, 80]\n')
    out = run_cli("solve", str(scene))
    assert out.returncode == 2 and message in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_cli_solve_design_and_sizes_on_the_example(tmp_path):
    out = run_cli("solve", "examples/scenes/paper_stocking.toml", "--json")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert set(summary["points"]) == {"B", "C"} and summary["classes"]["fr"]["class_at_B"] == "2"
    assert {"height_mm", "mean_pressure_kpa", "std_pressure_kpa"} == set(summary["profile"][0])
    designed = tmp_path / "designed.toml"
    out = run_cli("design", "examples/scenes/paper_stocking.toml", "--target", "B=18mmHg", "--target", "C=11mmHg",
                  "--write", str(designed), "--json")
    assert out.returncode == 0, out.stderr
    found = json.loads(out.stdout)
    assert all(abs(t["relative_error"]) <= 5e-3 for t in found["targets"].values())
    again = json.loads(run_cli("solve", str(designed), "--json").stdout)
    assert again["points"]["B"]["mean_pressure_mmhg"] == pytest.approx(found["targets"]["B"]["reached_mmhg"], rel=1e-9)
    out = run_cli("design", "examples/scenes/paper_stocking.toml", "--target", "C=40mmHg")
    assert out.returncode == 2 and "beyond its data" in out.stderr
    out = run_cli("sizes", "examples/scenes/paper_stocking.toml", "--chart", "examples/scenes/paper_size_chart.csv",
                  "--standard", "fr", "--class", "2", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["sizes_in_class"] == {"S": False, "M": True, "L": True}
    out = run_cli("design", "examples/scenes/makehuman_ankle_B.toml", "--target", "B=20mmHg")
    assert out.returncode == 2 and "needs a stocking" in out.stderr


def test_stocking_export_writes_the_profile_and_the_points(tmp_path):
    import csv

    res = cf.solve(gallery.paper_stocking(), gallery.paper_size_leg(), points_mm={"B": 120.0, "C": 330.0})
    written = {p.name for p in res.export(tmp_path / "out")}
    assert {"pressure_profile.png", "points.csv", "points.json", "fabric.vtu"} <= written
    rows = list(csv.DictReader(open(tmp_path / "out" / "points.csv")))
    assert [r["point"] for r in rows] == ["B", "C"]
    assert float(rows[0]["mean_pressure_kpa"]) == pytest.approx(res.points()["B"]["mean_pressure_kpa"])
    assert knit_hoop_pressure_kpa(cf.Hencky(), None, 100.0, 1.0, 90.0) == 0.0  # slack: no pressure
    assert math.isfinite(float(rows[1]["ratio_to_B"]))


# -- a stocking past its yarn curve's data, units mistakes in a zone (the designer's fresh-clone trial) ---------

# 128 mm on P0 60: the hoop balance's strain 1.133. The taper (2.5 % of the radius per helix turn) makes it a whole
# tube, whose yarn is read 10 mm clear of the cut edges (where its seam's corner reaches 1.314): 1.124 at 10 mm,
# where the leg starts to narrow (1.128 on a 128 mm cylinder, the two zones held on one tube; the sector's 1.131)
WIDE_LEG = cf.LegProfile((-10.0, 10.0, 50.0, 70.0), (128.0, 128.0, 98.0, 98.0))


def test_a_zone_too_narrow_for_the_leg_is_named_with_its_height_and_girth_not_blamed_on_units():
    with pytest.raises(cf.YarnStrainOutOfRange) as caught:
        cf.solve(small_stocking(), WIDE_LEG, points_mm={"B": 15.0, "C": 45.0})
    message = str(caught.value)
    assert "zone 'lower' at 10 mm (girth 128 mm" in message and "stretches its yarn to 1.124" in message
    assert "past the curve's data (1.092" in message and "a larger P0 for that zone" in message
    assert "--extrapolate linear" in message and "units" not in message


def test_every_output_of_an_extrapolated_stocking_says_so():
    res = cf.solve(small_stocking(), WIDE_LEG, points_mm={"B": 15.0, "C": 45.0}, extrapolate="linear")
    assert res.extrapolated and set(res.yarn_past_data()) == {"lower"}
    said = [w for w in res.warnings if "EXTRAPOLATED" in w]
    assert len(said) == 1 and said[0].startswith("zone 'lower': ") and "1.124" in said[0] and "1.092" in said[0]
    edge = [w for w in res.warnings if "of a cut edge" in w]  # the seam's corner at the lower edge, said on its own
    assert len(edge) == 1 and edge[0].startswith("zone 'lower' at 2 mm (girth 128 mm") and "reaches 1.314" in edge[0]
    lines = cf.observables.render_text(res, res.summary()).splitlines()
    headline = next(line for line in lines if line.startswith("headline B"))
    assert "EXTRAPOLATED yarn (zone 'lower' to strain 1.12" in headline
    rows = {line.split()[0]: line for line in lines if line.split()[:1] in (["B"], ["C"])}
    assert rows["B"].endswith(" *") and not rows["C"].endswith("*")  # C lies in 'upper', inside its data
    assert any(line.strip().startswith("* EXTRAPOLATED yarn") for line in lines)
    inside = cf.solve(small_stocking(), SMALL_LEG, points_mm={"B": 15.0, "C": 45.0})
    text = cf.observables.render_text(inside, inside.summary())
    assert "EXTRAPOLATED" not in text and "*" not in text and not any("EXTRAPOLATED" in w for w in inside.warnings)


@pytest.mark.slow  # whole tubes on a steep taper (the sector is kept only within 1 % per turn): ~75 s
def test_a_size_chart_and_a_design_on_an_extrapolated_curve_say_so():
    chart = SizeChart({"S": {"B": (130.0, 135.0, 15.0), "C": (100.0, 105.0, 45.0)}})
    with pytest.warns(PlausibilityWarning, match="EXTRAPOLATED"):
        check = chart.check(small_stocking(), extrapolate="linear")
    assert any("EXTRAPOLATED" in w and "zone 'lower'" in w for w in check.to_json()["warnings"])
    table = check.table().splitlines()
    assert all(line.endswith(" *") for line in table[1:4]) and table[-1].startswith("* EXTRAPOLATED yarn")
    assert all(r["extrapolated"] for r in check.to_json()["rows"])
    with pytest.warns(PlausibilityWarning, match="EXTRAPOLATED"):
        found = design(small_stocking(), WIDE_LEG, {"B": mmhg_to_kpa(38.0)}, vary="course_density_per_mm",
                       points_mm={"B": 15.0, "C": 45.0}, extrapolate="linear")
    text = found.text()
    assert any(line.startswith("  ") and line.split()[:1] == ["B"] and line.endswith(" *") for line in text)
    assert "EXTRAPOLATED yarn (zone 'lower'" in text[-1] and any("EXTRAPOLATED" in w for w in found.warnings)


@pytest.mark.parametrize("zones, needle", [
    ([Z("ankle", 0.0, 30.0, 13.96, 1.0), Z("upper", 30.0, 60.0, 75.0, 2.0)],
     r"zone 'ankle': initial_perimeter_mm \(P0\) = 13.96 mm is below 50 mm.*was it given in cm\?"),
    ([Z("ankle", 0.0, 30.0, 60.0, 22.0), Z("upper", 30.0, 60.0, 75.0, 0.8)],
     r"zone 'ankle': course_density_per_mm \(Cd\) = 22 /mm is above 5 /mm.*was it given per cm\?"),
    ([Z("ankle", 9.0, 20.0, 150.0, 0.3), Z("upper", 20.0, 37.0, 240.0, 0.3)],
     r"zone 'ankle': start_height_mm 9 to end_height_mm 20 make a zone 11 mm long.*were the heights given in cm\?"),
])
def test_a_units_mistake_in_a_stocking_zone_is_named_before_the_checks_it_trips(zones, needle):
    with pytest.raises(InputError, match=needle):
        cf.Stocking(zones)


def test_sizes_give_each_row_the_standards_graduation_verdict(tmp_path):
    """A size "stays in its labelled class" was all `sizes` said while its rows read C 0.72 (RAL: C <= 0.70 B)
    and its profile rose above B: each row now carries the graduation verdict and the rules that failed."""
    chart = tmp_path / "chart.csv"
    chart.write_text("size,point,min_girth_mm,max_girth_mm,height_mm\nM,B,205,215,130\nM,C,470,490,330\nM,D,300,320,420\n")
    plot = tmp_path / "sizes.png"
    scene = "examples/scenes/three_zone_stocking.toml"
    check = SizeChart.from_csv(chart).check(build_scene(read_scene(scene)).fabric, labelled_class="I")
    found = json.loads(json.dumps(check.to_json()))  # what `sizes --json` prints
    assert found["sizes_in_class"] == {"M": True} and found["sizes_graduation"] == {"M": False}
    for row in found["rows"]:
        assert row["graduation_passed"] is False and row["ratios_to_B"]["C"] > 0.70
        assert any(f.startswith("profile rises to") for f in row["graduation_failed"])
        assert not any(f.startswith("C ") for f in row["graduation_failed"])  # RAL's 70 % is read at D, not C
    out = run_cli("sizes", scene, "--chart", str(chart), "--class", "I", "--plot", str(plot))
    assert out.returncode == 0, out.stderr
    table, closing = out.stdout.split("\nsize M:")
    assert "grad." in table.splitlines()[0] and all(" FAIL " in line for line in table.splitlines()[1:])
    assert closing.startswith(" stays in its labelled class I over its girth range; graduation fails at its min "
                              "girths: profile rises to")
    assert "C 0.77 > 0.70" not in closing and "at its max girths:" in closing and "\nhint: within a zone of constant P0" in closing
    assert plot.stat().st_size > 10000
    # the ratio panel draws RAL's sourced 0.70 limit dashed
    fig = check.figure()
    dashed = [line for line in fig.axes[1].get_lines() if line.get_linestyle() == "--" and set(line.get_ydata()) == {0.70}]
    assert dashed and "0.70" in dashed[0].get_label()


def test_design_marks_the_kept_zones_and_lands_inside_the_published_band():
    """B = 22.55 mmHg was designed for 22.73 mmHg, "inside the class" but below RAL II's published 23; the
    untargeted calf and knee read as designed; the step read "(1.10 x B)" like a ratio to B."""
    out = run_cli("design", "examples/scenes/three_zone_stocking.toml", "--target", "B=22.55mmHg")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert [line.endswith("kept (no target in this zone)") for line in lines[:3]] == [False, True, True]
    (b_row,) = [line for line in lines if line.lstrip().startswith("B ") and "published" in line]
    reached = float(b_row.split()[3])
    assert reached >= 23.0 and f"class II, {reached - 23:.2f} mmHg above the published 23" in b_row
    assert any("zone boundary ankle | calf at 200.0 mm" in line and "(a step of 1.10 x B)" in line for line in lines)
    assert "hint: within a zone of constant P0 the pressure rises with the girth" in out.stdout
    assert "a step of 1.10 x B" in out.stderr and "add a zone there" not in out.stderr
    found = json.loads(run_cli("design", "examples/scenes/three_zone_stocking.toml", "--target", "B=22.55mmHg",
                               "--json").stdout)
    assert [z["designed"] for z in found["zones"]] == [True, False, False]
    assert found["zones"][1]["kept"] == "no target in this zone" and "kept" not in found["zones"][0]
    assert found["points"]["B"]["published_margin_mmhg"] >= 0


# a measuring point on a zone boundary reads the transition's pressure, not a zone's: warned

def test_a_point_whose_band_overlaps_a_zone_transition_is_named():
    from compfem.graduation import POINT_BAND_MM, boundary_point_warnings, transitions_mm

    stocking = gallery.paper_stocking()  # 4 courses at 200 mm: 198.4-201.6 mm
    [(below, above, low, high)] = transitions_mm(stocking)
    assert (below.name, above.name) == ("ankle", "calf") and low < 200.0 < high and high - low == pytest.approx(3.24, abs=0.01)
    clear = high + 0.5 * POINT_BAND_MM + 0.01
    said = boundary_point_warnings(stocking, {"B": 120.0, "B1": 200.0, "C": clear - 0.02, "D": clear})
    assert len(said) == 2 and said[0].startswith("point B1 at 200 mm lies on the boundary of zones 'ankle' and "
                                                 "'calf' (transition 198.4-201.6 mm): its pressure is the "
                                                 "transition's, not a zone's; measure it inside a zone")
    assert said[1].startswith(f"point C at {round(clear - 0.02, 1):g} mm")
    sharp = gallery.paper_stocking(transition_courses=0)  # a step: the band straddling it
    assert len(boundary_point_warnings(sharp, {"B1": 196.0})) == 1 and boundary_point_warnings(sharp, {"B1": 194.9}) == []


def test_solve_and_design_warn_of_a_point_on_a_zone_boundary_once_on_stderr_and_in_the_result(tmp_path):
    with pytest.warns(PlausibilityWarning) as caught:
        res = cf.solve(gallery.paper_stocking(), gallery.paper_size_leg(), points_mm={"B": 120.0, "B1": 200.0, "C": 330.0})
    said = [str(w.message) for w in caught if "on the boundary of zones" in str(w.message)]
    assert len(said) == 1 and said[0].startswith("point B1 at 200 mm")
    assert said[0] in res.warnings and said[0] in res.summary()["warnings"]
    scene = tmp_path / "boundary.toml"
    scene.write_text(open("examples/scenes/paper_stocking.toml").read() + "B1 = 200\n")
    out = run_cli("solve", str(scene))
    assert out.returncode == 0 and "Traceback" not in out.stderr
    assert out.stderr.count("compfem: warning: point B1 at 200 mm lies on the boundary of zones 'ankle' and 'calf'") == 1
    out = run_cli("design", str(scene), "--target", "B=18mmHg", "--target", "C=11mmHg", "--json")
    assert out.returncode == 0, out.stderr
    assert out.stderr.count("compfem: warning: point B1 at 200 mm lies on the boundary") == 1
    assert any(w.startswith("point B1 at 200 mm") for w in json.loads(out.stdout)["warnings"])


def test_a_point_is_flagged_extrapolated_only_where_its_own_yarn_is_past_the_data():
    """On a leg 1.45 x the three-zone stocking's, the ankle zone's yarn goes past the curve's data at its top
    (where the leg widens) while B's 10 mm band stays inside it: B's number rests on data and is not starred."""
    data = read_scene("examples/scenes/three_zone_stocking.toml")
    data["leg"]["girths_mm"] = [1.45 * g for g in data["leg"]["girths_mm"]]
    scene = build_scene(data)
    res = cf.solve(scene.fabric, scene.leg, points_mm={"B": 130, "C": 330, "D": 420}, extrapolate="linear")
    past = res.yarn_past_data()
    data_end = past["ankle"]["data_end_strain"]
    assert past["ankle"]["max_strain"] > data_end  # the zone's top is extrapolated
    points = res.points()
    assert points["B"]["max_yarn_strain"] < data_end and not points["B"]["extrapolated"]
    lines = cf.observables.render_text(res, res.summary()).splitlines()
    assert "EXTRAPOLATED yarn (zone 'ankle'" in lines[0]  # the headline still says the result used it
    assert not any(line.split()[:1] == ["B"] and line.endswith("*") for line in lines)


@pytest.mark.slow  # whole tubes on a steep taper (the sector is kept only within 1 % per turn): ~75 s
def test_a_size_whose_leg_the_yarn_cannot_reach_is_a_row_not_an_abort(tmp_path):
    """A chart's leg on which the yarn goes past its curve's data (no extrapolation asked) is a finding about
    that size: its rows say so, the other sizes are checked, the warning says where, the figure still draws."""
    chart = SizeChart({"S": {"B": (100.0, 104.0, 15.0), "C": (100.0, 104.0, 45.0)},
                       "XL": {"B": (130.0, 135.0, 15.0), "C": (100.0, 105.0, 45.0)}})
    with pytest.warns(PlausibilityWarning, match="size XL at its min girths: no pressure: zone 'lower'"):
        check = chart.check(small_stocking())
    rows = {(r["size"], r["girth"]): r for r in check.to_json()["rows"]}
    assert all(rows[("XL", g)]["beyond_yarn_data"] and rows[("XL", g)]["B_mmhg"] is None for g in ("min", "mid", "max"))
    assert all(rows[("S", g)]["B_mmhg"] > 0 and "beyond_yarn_data" not in rows[("S", g)] for g in ("min", "mid", "max"))
    assert check.sizes_in_class()["XL"] is False
    table = check.table()
    assert table.count("no pressure: the yarn goes past its curve's data") == 3
    closing = check.closing_lines()
    assert any(line.startswith("size XL: not checked over its girth range") for line in closing)
    check.plot(tmp_path / "sizes.png")
    assert (tmp_path / "sizes.png").stat().st_size > 10000


def test_a_refined_whole_stocking_solves_from_rest_where_no_coarse_tube_can_seed_it():
    # a coarse tube's interpolation holds within one zone; a stocking at refine 2 raised a raw ValueError
    coarse = cf.solve(small_stocking(), SMALL_LEG, model="full", points_mm={"B": 15.0, "C": 45.0})
    fine = cf.solve(small_stocking(refine=2), SMALL_LEG, model="full", points_mm={"B": 15.0, "C": 45.0})
    assert "whole tube at refine" not in str(fine.report.get("seed"))
    for point in ("B", "C"):  # the band means are mesh-independent (the refinement study's 1e-4 on a cylinder)
        assert fine.points()[point]["mean_pressure_kpa"] == pytest.approx(coarse.points()[point]["mean_pressure_kpa"], rel=5e-3)
