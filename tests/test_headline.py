"""What a stocking reports is what the standards read (issue 30, items 1, 2, 7 and 13): its headline is point B
(the class, the pressure and the girth, in the summary, the text and the maps' titles), a batch of stockings has a
column per measuring point and standard, a size chart in cm or with a point off the stocking is an error, and the
command line says its version, what solve does and the one default standard."""

import json
import math
import warnings

import pytest
from conftest import run_cli

import compfem as cf
from compfem import gallery, observables, standards
from compfem.export import map_title
from compfem.plausibility import PlausibilityWarning
from compfem.scene import build_scene
from compfem.sizes import SizeChart
from compfem.standards import STANDARDS, standard
from compfem.units import kpa_to_mmhg

POINTS = {"B": 120.0, "C": 330.0}


@pytest.fixture(scope="module")
def stocking():
    """The paper's two zones on the paper's size M leg (B 230 mm at 120 mm, C 370 mm at 330 mm)."""
    return cf.solve(gallery.paper_stocking(), gallery.paper_size_leg(), points_mm=POINTS)


# -- item 1: the headline of a stocking is point B -----------------------------------------------------

def test_a_stockings_headline_is_point_B_and_no_key_holds_the_whole_stocking_mean(stocking):
    s = stocking.summary()
    B = stocking.points()["B"]
    pB = stocking.point_pressure(120.0)[0]  # the band mean over 10 mm of fabric at B
    assert s["headline_point"] == "B" and s["headline_height_mm"] == 120.0
    assert s["headline_girth_mm"] == pytest.approx(230.0) == stocking.leg.girth_mm(120.0)
    assert s["headline_pressure_kpa"] == pytest.approx(pB, rel=1e-12) == B["mean_pressure_kpa"]
    assert s["headline_pressure_mmhg"] == pytest.approx(kpa_to_mmhg(pB), rel=1e-12)
    # the class is the class at B, under every standard, of that one number
    at_B = {k: standard(k).compression_class(kpa_to_mmhg(pB)) for k in STANDARDS}
    assert s["compression_classes"] == at_B == {k: s["classes"][k]["class_at_B"] for k in STANDARDS}
    # mean_pressure_kpa (the attribute and the key) is B's too; the mean over the stocking is named so
    assert stocking.mean_pressure_kpa == s["mean_pressure_kpa"] == pytest.approx(pB, rel=1e-12)
    whole = stocking.stocking_band_mean_pressure_kpa
    assert s["stocking_band_mean_pressure_kpa"] == whole and abs(whole / pB - 1.0) > 0.1  # the calf pulls it down
    for key, value in s.items():
        if isinstance(value, float) and math.isclose(value, whole, rel_tol=1e-9):
            assert key.startswith("stocking_band_"), key
    assert not {"perimeter_mm", "hoop_strain", "band_min_pressure_kpa", "contact_std_pressure_kpa"} & set(s)
    json.dumps(s)


def test_a_stockings_text_and_map_titles_say_B(stocking):
    s = stocking.summary()
    mmhg, kpa = s["headline_pressure_mmhg"], s["headline_pressure_kpa"]
    label = f"B (120 mm, girth 230 mm): {mmhg:.1f} mmHg = {kpa:.3f} kPa"
    assert observables.headline_label(stocking) == label and map_title(stocking) == f"stocking, {label}"
    text = observables.render_text(stocking, s)
    assert text.splitlines()[0].startswith(f"headline {label}; class at B: ")
    ral = s["compression_classes"]["ral"] or standard("ral").classify(mmhg)
    assert f"{standard('ral').name} {ral}" in text.splitlines()[0]
    assert f"{stocking.stocking_band_mean_pressure_kpa:.4f}" not in text


def test_a_single_zones_headline_and_keys_are_unchanged():
    res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0))
    s = res.summary()
    assert observables.headline_pressure_kpa(res) == res.mean_pressure_kpa == s["mean_pressure_kpa"]
    assert {"zone", "perimeter_mm", "mean_pressure_kpa", "std_pressure_kpa", "hoop_strain", "band_max_location",
            "compression_classes"} <= set(s) and not any(k.startswith(("headline_", "stocking_band")) for k in s)
    assert s["compression_classes"] == {k: standard(k).compression_class(res.mean_pressure_mmhg) for k in STANDARDS}
    assert map_title(res) == f"ankle, leg perimeter 230 mm: band mean {res.mean_pressure_kpa:.3f} kPa = " \
                             f"{res.mean_pressure_mmhg:.1f} mmHg"


def test_a_measuring_point_given_outside_the_stocking_is_an_input_error():
    # the stocking covers 90-400 mm: a point must lie 10 mm inside its cut edges
    with pytest.raises(cf.InputError, match=r"C = 395 mm lie outside the stocking's 100-390 mm"):
        cf.solve(gallery.paper_stocking(), gallery.paper_size_leg(), points_mm={"B": 120.0, "C": 395.0})


# -- item 2: batches of stockings -----------------------------------------------------------------------

STOCKING_PLAN = """
[[base.zone]]
name = "ankle"
start_height_mm = 90
end_height_mm = 200
initial_perimeter_mm = 148
course_density_per_mm = 1.467
[[base.zone]]
name = "calf"
start_height_mm = 200
end_height_mm = 400
initial_perimeter_mm = 196
course_density_per_mm = 1.067
[base.leg]
shape = "profile"
heights_mm = [60, 120, 330, 450]
girths_mm = [240, 230, 370, 360]
[base.points]
B = 120
C = 330
[vary]
"""


def test_a_batch_of_stockings_has_a_column_per_point_and_standard(tmp_path, stocking):
    pytest.importorskip("pandas")
    plan = tmp_path / "plan.toml"
    plan.write_text(STOCKING_PLAN + '"zone.ankle.initial_perimeter_mm" = [140, 148]\n'
                    '"leg.girths_mm" = [[240, 230, 370, 360], [230, 220, 350, 340]]\n')
    table = cf.batch(cf.Plan.read(plan), "serial", progress=False)
    assert list(table["status"]) == ["ok"] * 4
    columns = list(table.columns)
    for p in ("B", "C"):
        assert [f"{p}.height_mm", f"{p}.girth_mm", f"{p}.pressure_kpa", f"{p}.pressure_mmhg", f"{p}.ratio_to_B"] \
            == columns[columns.index(f"{p}.height_mm"):columns.index(f"{p}.height_mm") + 5]
    assert {f"class_at_B.{k}" for k in STANDARDS} | {f"graduation.{k}" for k in STANDARDS} <= set(columns)
    assert not any(c.startswith("compression_class.") for c in columns)  # a stocking's class is at B
    # row 2: P0 148 on the size M leg, the module's stocking: the same numbers
    row = table.loc[2]
    assert row["zone.ankle.initial_perimeter_mm"] == 148 and row["B.girth_mm"] == pytest.approx(230.0)
    points, checks = stocking.points(), stocking.classes()
    assert row["B.pressure_kpa"] == pytest.approx(points["B"]["mean_pressure_kpa"], rel=1e-6)
    assert row["C.pressure_kpa"] == pytest.approx(points["C"]["mean_pressure_kpa"], rel=1e-6)
    assert row["mean_pressure_kpa"] == row["B.pressure_kpa"]  # the headline, not the whole stocking's mean
    for k in STANDARDS:
        assert (row[f"class_at_B.{k}"] if isinstance(row[f"class_at_B.{k}"], str) else None) == checks[k]["class_at_B"]
        graduation = row[f"graduation.{k}"]
        assert (None if graduation is None or graduation != graduation else bool(graduation)) \
            == checks[k]["graduation_passed"]
    assert checks["fr"]["graduation_passed"] is None  # no NF G30-102 rule sourced: not "passes"
    assert checks["ral"]["graduation_passed"] is False  # the paper stocking's profile rises above B
    for _, r in table.iterrows():
        assert r["C.ratio_to_B"] == pytest.approx(r["C.pressure_kpa"] / r["B.pressure_kpa"], rel=1e-12)
        assert r["B.ratio_to_B"] == 1.0
        klass = standard("ral").compression_class(r["B.pressure_mmhg"])
        assert (r["class_at_B.ral"] if isinstance(r["class_at_B.ral"], str) else None) == klass
    # a narrower ankle knit presses harder at B and leaves C alone (to the transition's reach)
    for leg in (0, 1):
        narrow, wide = table.loc[leg], table.loc[2 + leg]
        assert narrow["B.pressure_kpa"] > 1.05 * wide["B.pressure_kpa"]
        assert narrow["C.pressure_kpa"] == pytest.approx(wide["C.pressure_kpa"], rel=1e-3)


def test_a_plan_varies_a_zone_by_name_or_number_and_a_wrong_key_says_the_closest(tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text(STOCKING_PLAN + '"zone.calf.course_density_per_mm" = [1.0]\n')
    by_name = cf.Plan.read(plan).cases()[0]
    plan.write_text(STOCKING_PLAN + '"zone.2.course_density_per_mm" = [1.0]\n')
    by_number = cf.Plan.read(plan).cases()[0]
    assert by_name.data["zone"][1]["course_density_per_mm"] == 1.0 == by_number.data["zone"][1]["course_density_per_mm"]
    assert build_scene(by_name.data) == build_scene(by_number.data)
    assert build_scene(by_name.data).fabric.zones[1].course_density_per_mm == 1.0
    for key, closest in (("zone.ankel.initial_perimeter_mm", "'zone.ankle.initial_perimeter_mm'"),
                         ("zone.initial_perimeter_mm", "'zone.1.initial_perimeter_mm'"),
                         ("leg.girth_mm", "'leg.girths_mm'")):
        plan.write_text(STOCKING_PLAN + f'"{key}" = [1.0]\n')
        with pytest.raises(cf.InputError, match="did you mean") as err:
            cf.Plan.read(plan)
        message = str(err.value)
        assert closest in message and message.count("'zone.") + message.count("'leg.") <= 4, message  # 1-3 keys
        assert "tissue.around" not in message
    plan.write_text(STOCKING_PLAN + '"zone.1.initial_perimeter_mm" = [140]\n"zone.ankle.initial_perimeter_mm" = [150]\n')
    with pytest.raises(cf.InputError, match="the same zone's initial_perimeter_mm"):
        cf.Plan.read(plan)
    one_zone = tmp_path / "one.toml"
    one_zone.write_text("[base.zone]\npreset = 'ankle'\n[vary]\n'leg.perimetr_mm' = [230]\n")
    with pytest.raises(cf.InputError, match=r"did you mean 'leg.perimeter_mm'") as err:
        cf.Plan.read(one_zone)
    assert "solver.max_newton" not in str(err.value)


def test_single_zone_batch_rows_carry_each_standards_class():
    pytest.importorskip("pandas")
    table = cf.batch([cf.Scene(cf.Fabric.paper("ankle"), cf.Cylinder(p)) for p in (220.0, 240.0)], "serial",
                     progress=False)
    for _, row in table.iterrows():
        for k in STANDARDS:
            expected = standard(k).compression_class(row["mean_pressure_mmhg"])
            assert (row[f"compression_class.{k}"] if isinstance(row[f"compression_class.{k}"], str) else None) == expected
    assert not any(c.startswith(("class_at_B.", "B.")) for c in table.columns)


# -- item 7: size charts ---------------------------------------------------------------------------------

def test_a_size_chart_in_cm_is_an_input_error_and_one_line_exit_2(tmp_path):
    chart = tmp_path / "cm.csv"
    chart.write_text("size,point,min_girth_mm,max_girth_mm,height_mm\nM,B,22,24,120\nM,C,33,41,330\n")
    with pytest.raises(cf.InputError, match=r"size 'M' point B: girths 22-24 mm are not a leg's.*cm"):
        SizeChart.from_csv(chart)
    plot = tmp_path / "sizes.png"
    out = run_cli("sizes", "examples/scenes/paper_stocking.toml", "--chart", str(chart), "--plot", str(plot))
    assert out.returncode == 2 and out.stdout == "" and len(out.stderr.strip().splitlines()) == 1
    assert "was the chart in cm" in out.stderr and "Traceback" not in out.stderr and not plot.exists()


def test_a_chart_point_off_the_stocking_and_the_sigel_profile_are_refused_before_any_solve(tmp_path):
    chart = SizeChart({"M": {"B": (220.0, 240.0, 120.0), "C": (330.0, 410.0, 450.0)}})
    with pytest.raises(cf.InputError, match=r"size 'M' point C at 450 mm lies outside the stocking's 100-390 mm"):
        chart.check(gallery.paper_stocking())
    fine = SizeChart({"M": {"B": (220.0, 240.0, 120.0), "C": (330.0, 410.0, 330.0)}})
    with pytest.raises(cf.InputError, match="reference profile, not a class standard"):
        fine.check(gallery.paper_stocking(), standard="sigel")
    with pytest.raises(cf.InputError, match="the labelled class: .* got 'V'"):
        fine.check(gallery.paper_stocking(), standard="ral", labelled_class="V")


def test_a_size_checks_warnings_are_said_once_per_cause():
    from compfem.sizes import once_per_cause

    said = once_per_cause([("M min", ["leg 220 mm: was it in cm?", "P0 is small"]),
                           ("M mid", ["leg 230 mm: was it in cm?", "P0 is small"]), ("M max", ["P0 is small"])])
    assert said == ["leg 220 mm: was it in cm? (and so at 1 more of the chart's legs: M min, M mid)",
                    "P0 is small (and so at 2 more of the chart's legs: M min, M mid, M max)"]
    chart = SizeChart({"M": {"B": (225.0, 235.0, 120.0), "C": (360.0, 380.0, 330.0)}})
    thin = gallery.paper_stocking(thickness_mm=0.15)  # implausible (below 0.2 mm), in both zones
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlausibilityWarning)
        check = chart.check(thin, standard="ral")
    issued = [str(w.message) for w in caught if issubclass(w.category, PlausibilityWarning)]
    # per zone: its thickness, and its yarn curve identified at 1 mm: four causes, each said once for three legs
    assert len(issued) == 4 == len(check.warnings) and issued == check.warnings
    assert all("2 more of the chart's legs: M min, M mid, M max" in w for w in issued)
    assert sum("thickness_mm = 0.15 mm" in w for w in issued) == 2
    assert check.to_json()["warnings"] == issued
    assert [r["B_kpa"] for r in check.rows] == sorted(r["B_kpa"] for r in check.rows)


# -- item 13: help, version, defaults ----------------------------------------------------------------------

def test_version_and_solves_help_say_what_it_is_and_does():
    out = run_cli("--version")
    assert out.returncode == 0 and out.stdout.strip() == f"compfem {cf.__version__}"
    out = run_cli("solve", "--help")
    text = " ".join(out.stdout.split())
    assert out.returncode == 0
    for words in ("graduated stocking", "measuring points B", "scanned surface", "probe", "soft leg", "class at B"):
        assert words in text, words


@pytest.mark.parametrize("key", ["ral", "uk"])
def test_every_command_takes_the_one_default_standard(monkeypatch, key):
    monkeypatch.setattr(standards, "DEFAULT_STANDARD", key)
    name = f"{key.upper()}, {standard(key).name}"
    for command in ((), ("solve",), ("sweep",), ("sizes",), ("design",), ("batch",)):
        out = run_cli(*command, "--help")
        assert out.returncode == 0 and name in " ".join(out.stdout.split()), command
    sw = cf.sweep(cf.Fabric.paper("ankle"), [230.0], progress=False)
    assert sw.standard == key
    assert sw.rows[0]["compression_class"] == standard(key).compression_class(sw.rows[0]["mean_pressure_mmhg"])


def test_a_preset_zone_is_custom_only_when_its_knitting_changes():
    def name(**zone):
        return build_scene({"zone": {"preset": "ankle", **zone}, "leg": {"perimeter_mm": 230}}).fabric.zone.name

    assert name() == "ankle" and name(length_mm=100) == "ankle" and name(thickness_mm=1.2) == "ankle"
    assert name(initial_perimeter_mm=148) == "ankle"  # the preset's own P0
    assert name(initial_perimeter_mm=150) == "custom" and name(course_density_per_mm=1.3) == "custom"
    assert build_scene(None, zone="ankle", length=80, perimeter=230).fabric.zone.name == "ankle"
    assert build_scene(None, P0=150, course_density=1.3, perimeter=230).fabric.zone.name == "custom"


def test_the_batch_summary_line_gives_the_pressure_range_in_kpa_and_mmhg():
    import pandas as pd

    from compfem.batch import summary_line

    frame = pd.DataFrame({"status": ["ok", "ok", "not_converged"], "mean_pressure_kpa": [3.012, 3.517, None],
                          "B.pressure_kpa": [3.012, 3.517, None]})
    line = summary_line(frame, 12.34, "results.parquet")
    assert line == ("3 scenes: 2 ok, 1 not_converged in 12.3 s; pressure at B 3.012 to 3.517 kPa = "
                    f"{kpa_to_mmhg(3.012):.1f} to {kpa_to_mmhg(3.517):.1f} mmHg -> results.parquet")
    assert "22.6 to 26.4 mmHg" in line
