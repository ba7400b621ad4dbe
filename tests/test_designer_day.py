"""A hosiery designer's day, on the command line: design a three-zone stocking to B 27, C 18 and D 14 mmHg
on a measured leg, solve what was designed, batch it over three leg sizes with the ankle's P0 varied, and
check it against a size chart. The numbers a designer reads are checked against each other and against
the standards' tables: the headline is point B, every class is the class of B's pressure, the rows are the
solve's, the graduation verdict is the profile's."""

import contextlib
import io
import json

import numpy as np
import pytest

from compfem.cli import main
from compfem.standards import STANDARDS, standard

SCENE = """# three zones on a measured leg: girths in mm, heights from the floor
[[zone]]
name = "ankle"
start_height_mm = 90
end_height_mm = 200
initial_perimeter_mm = 150
course_density_per_mm = 2.2

[[zone]]
name = "calf"
start_height_mm = 200
end_height_mm = 370
initial_perimeter_mm = 240
course_density_per_mm = 1.8

[[zone]]
name = "knee"
start_height_mm = 370
end_height_mm = 450
initial_perimeter_mm = 230
course_density_per_mm = 1.6

[leg]
shape = "profile"
heights_mm = [60, 130, 330, 420, 480]
girths_mm = [215, 210, 330, 310, 320]

[points]
B = 130
C = 330
D = 420
"""
TARGETS_MMHG = {"B": 27.0, "C": 18.0, "D": 14.0}
GIRTHS_MM = [215, 210, 330, 310, 320]
CHART = """size,point,min_girth_mm,max_girth_mm,height_mm
S,B,195,205,130
S,C,300,320,330
S,D,290,300,420
M,B,205,215,130
M,C,320,340,330
M,D,300,320,420
"""


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def day(tmp_path_factory):
    """The designed scene (designed.toml), the design's JSON and its stderr, made once for the tests below
    (capsys is per test: the module's design is captured by hand)."""
    folder = tmp_path_factory.mktemp("designer")
    (folder / "three.toml").write_text(SCENE)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["design", str(folder / "three.toml"), *(f"--target={p}={v}mmHg" for p, v in TARGETS_MMHG.items()),
                     "--write", str(folder / "designed.toml"), "--json"])
    assert code == 0, err.getvalue()
    return folder, json.loads(out.getvalue()), err.getvalue()


def test_the_design_meets_its_targets_inside_the_class_and_says_what_its_profile_does(day):
    folder, found, err = day
    for point, target in TARGETS_MMHG.items():
        assert found["targets"][point]["reached_mmhg"] == pytest.approx(target, rel=0.005)
    ral = found["classes"]["ral"]
    assert ral["class_at_B"] == "II" and ral["class_margin_mmhg"] > 0
    # one zone per target on a leg that widens from B to C: within the ankle zone the pressure rises with
    # the girth (a linear yarn gives p = 2 pi k (1/P0 - 1/C)), so the profile is not non-increasing
    profile = ral["profile"]
    assert profile["max_above_B"]["ratio_to_B"] > 1.02 and ral["graduation_passed"] is False
    ankle_calf, calf_knee = found["zone_steps"]
    assert ankle_calf["zones"] == ["ankle", "calf"] and ankle_calf["step_of_B"] > 0.1  # a ring on the leg: warned
    assert ankle_calf["step_mmhg"] == pytest.approx(ankle_calf["above_mmhg"] - ankle_calf["below_mmhg"])
    assert err.count("computed: the designed profile steps") == sum(s["step_of_B"] > 0.1 for s in found["zone_steps"])


def test_the_designed_stocking_is_headlined_and_classed_at_B(day, capsys):
    folder, found, _ = day
    code, out, _ = run(["solve", folder / "designed.toml", "--json"], capsys)
    assert code == 0
    s = json.loads(out)
    B = s["points"]["B"]
    assert s["headline_point"] == "B" and s["headline_height_mm"] == 130 and s["headline_girth_mm"] == pytest.approx(210)
    assert s["mean_pressure_kpa"] == B["mean_pressure_kpa"] == s["headline_pressure_kpa"]
    assert s["mean_pressure_mmhg"] == pytest.approx(TARGETS_MMHG["B"], rel=0.005)
    # the solve of what was written is the design's own result
    assert B["mean_pressure_mmhg"] == pytest.approx(found["targets"]["B"]["reached_mmhg"], rel=1e-6)
    for key, std in STANDARDS.items():
        assert s["compression_classes"][key] == s["classes"][key]["class_at_B"] == std.compression_class(
            B["mean_pressure_mmhg"])
    assert not any(k.startswith("band_") or k == "perimeter_mm" for k in s)  # no single-zone name for a stocking
    # the verdict is the profile's: its largest pressure above B is at or above the course rows' round mean
    rows = np.array([(r["height_mm"], r["mean_pressure_kpa"]) for r in s["profile"]])
    above = rows[(rows[:, 0] > 130 + 5) & (rows[:, 0] < 440)]
    peak = s["classes"]["ral"]["profile"]["max_above_B"]
    assert peak["ratio_to_B"] == pytest.approx(above[:, 1].max() / B["mean_pressure_kpa"], rel=0.03)
    code, text, _ = run(["solve", folder / "designed.toml"], capsys)
    assert text.splitlines()[0].startswith("headline B (130 mm, girth 210 mm): 27.0 mmHg")
    assert "graduation fails: profile rises to" in text


def test_a_batch_over_three_sizes_and_two_ankle_widths_carries_each_point(day, capsys):
    pytest.importorskip("pandas")
    import pandas as pd

    folder, found, _ = day
    designed_p0 = next(z for z in found["zones"] if z["name"] == "ankle")["initial_perimeter_mm"]
    sizes = [[round(f * g, 6) for g in GIRTHS_MM] for f in (0.95, 1.0, 1.05)]
    (folder / "plan.toml").write_text(f'base = "designed.toml"\n[vary]\n"leg.girths_mm" = {sizes}\n'
                                      f'"zone.ankle.initial_perimeter_mm" = [{designed_p0 - 4}, {designed_p0}]\n')
    code, out, err = run(["batch", folder / "plan.toml", "--serial", "--out", folder / "rows.csv"], capsys)
    assert code == 0, err
    assert out.startswith("6 scenes: 6 ok") and "pressure at B" in out
    table = pd.read_csv(folder / "rows.csv")
    mid = table[(table["leg.girths_mm"] == str(sizes[1])) & (table["zone.ankle.initial_perimeter_mm"] == designed_p0)]
    assert len(mid) == 1
    mid = mid.iloc[0]
    for point, target in TARGETS_MMHG.items():  # the designed scene's row is the design
        assert mid[f"{point}.pressure_mmhg"] == pytest.approx(found["targets"][point]["reached_mmhg"], rel=1e-6)
    for _, row in table.iterrows():
        assert row["mean_pressure_kpa"] == row["B.pressure_kpa"]
        assert row["C.ratio_to_B"] == pytest.approx(row["C.pressure_kpa"] / row["B.pressure_kpa"], rel=1e-9)
        assert str(row["class_at_B.ral"]) == str(standard("ral").compression_class(row["B.pressure_mmhg"]))
        assert row["B.girth_mm"] == pytest.approx(210 * {0: 0.95, 1: 1.0, 2: 1.05}[sizes.index(eval(row["leg.girths_mm"]))])
        assert row["graduation.ral"] in (False, "False") and pd.isna(row["graduation.fr"])  # none sourced: empty
    # a narrower ankle presses harder at B, and the calf and knee zones do not notice
    narrow = table[table["zone.ankle.initial_perimeter_mm"] < designed_p0].set_index("leg.girths_mm")
    wide = table[table["zone.ankle.initial_perimeter_mm"] == designed_p0].set_index("leg.girths_mm")
    assert (narrow["B.pressure_kpa"] > 1.03 * wide["B.pressure_kpa"]).all()
    assert np.allclose(narrow["C.pressure_kpa"], wide["C.pressure_kpa"], rtol=2e-3)


def test_the_size_chart_keeps_each_size_in_class_and_a_chart_in_cm_is_refused(day, capsys):
    folder, _, _ = day
    (folder / "chart.csv").write_text(CHART)
    code, out, err = run(["sizes", folder / "designed.toml", "--chart", folder / "chart.csv", "--class", "II",
                          "--json"], capsys)
    assert code == 0, err
    check = json.loads(out)
    assert {r["size"] for r in check["rows"]} == {"S", "M"} and check["standard"] == standard("ral").name
    for r in check["rows"]:
        assert r["class"] == standard("ral").compression_class(r["B_mmhg"]) == "II"
    cm = "\n".join(",".join(f"{float(c) / 10:g}" if k in (2, 3) else c for k, c in enumerate(line.split(",")))
                   for line in CHART.splitlines()[1:])
    (folder / "chart_cm.csv").write_text(CHART.splitlines()[0] + "\n" + cm + "\n")
    code, out, err = run(["sizes", folder / "designed.toml", "--chart", folder / "chart_cm.csv", "--class", "II"], capsys)
    assert code == 2 and err.count("\n") == 1 and "cm" in err and not out
