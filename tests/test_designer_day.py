"""A hosiery designer's day, docs/for-designers.md run as written: design a three-zone stocking to B 27, C 18
and D 14 mmHg on a measured leg, solve what was designed, batch it over three leg sizes with the ankle's P0
varied, check it against a size chart. The numbers a designer reads are checked against each other and
against the standards' tables: the headline is point B, every class is the class of B's pressure, the rows
are the solve's, the graduation verdict is the profile's; the page's printed lines and class tables are
what compfem prints and classifies."""

import contextlib
import io
import json
import re
import shlex
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from compfem.cli import main
from compfem.standards import STANDARDS, standard

ROOT = Path(__file__).resolve().parent.parent
PAGE = (ROOT / "docs" / "for-designers.md").read_text()
BLOCKS = re.findall(r"```(\w+)\n(.*?)```", PAGE, re.S)
COMMANDS = [line[2:] for lang, body in BLOCKS if lang == "console" for line in body.splitlines() if line.startswith("$ ")]
PLAN = next(body for lang, body in BLOCKS if lang == "toml" and "[vary]" in body)
TARGETS_MMHG = {"B": 27.0, "C": 18.0, "D": 14.0}


def run(argv):
    """(exit code, stdout, stderr) of the command line in this process."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def day(tmp_path_factory):
    """The page's commands run in a fresh folder holding the examples: {command name: (stdout, stderr)}."""
    folder = tmp_path_factory.mktemp("designer")
    shutil.copytree(ROOT / "examples" / "scenes", folder / "examples" / "scenes")
    (folder / "sizes_plan.toml").write_text(PLAN)
    outputs = {}
    with contextlib.chdir(folder):
        for command in COMMANDS:
            argv = shlex.split(command)
            assert argv[0] == "compfem"
            code, out, err = run(argv[1:])
            assert code == 0, (command, err)
            outputs[argv[1]] = (out, err)
    return folder, outputs


def test_the_page_runs_the_whole_day():
    assert [shlex.split(c)[1] for c in COMMANDS] == ["design", "solve", "batch", "sizes", "report"]


def test_the_design_meets_its_targets_inside_the_class_and_says_what_its_profile_does(day):
    folder, outputs = day
    code, out, err = run(["design", folder / "examples/scenes/three_zone_stocking.toml",
                          *(f"--target={p}={v}mmHg" for p, v in TARGETS_MMHG.items()), "--json"])
    assert code == 0
    found = json.loads(out)
    for point, target in TARGETS_MMHG.items():
        assert found["targets"][point]["reached_mmhg"] == pytest.approx(target, rel=0.005)
    ral = found["classes"]["ral"]
    assert ral["class_at_B"] == "II" and ral["class_margin_mmhg"] > 0
    # one zone per target on a leg that widens from B to C: within the ankle zone the pressure rises with
    # the girth (a linear yarn gives p = 2 pi k (1/P0 - 1/girth)), so the profile does not fall from B
    assert ral["profile"]["max_above_B"]["ratio_to_B"] > 1.02 and ral["graduation_passed"] is False
    ankle_calf, calf_knee = found["zone_steps"]
    assert ankle_calf["zones"] == ["ankle", "calf"] and ankle_calf["step_of_B"] > 0.1  # a ring on the leg: warned
    assert ankle_calf["step_mmhg"] == pytest.approx(ankle_calf["above_mmhg"] - ankle_calf["below_mmhg"])
    assert err.count("computed: the designed profile steps") == sum(s["step_of_B"] > 0.1 for s in found["zone_steps"])
    # the page's design run printed the same, and its quoted lines are what design prints
    page_out, page_err = outputs["design"]
    for line in PAGE.split("$ compfem design", 1)[1].split("```text\n", 1)[1].split("```", 1)[0].splitlines():
        if line.strip() != "..." and not line.startswith("compfem: warning"):
            assert line in page_out.splitlines(), line
    assert "computed: the designed profile steps from 30.1 to 12.6 mmHg" in page_err


def test_the_designed_stocking_is_headlined_and_classed_at_B(day):
    folder, outputs = day
    code, out, _ = run(["solve", folder / "designed.toml", "--json"])
    assert code == 0
    s = json.loads(out)
    B = s["points"]["B"]
    assert s["headline_point"] == "B" and s["headline_height_mm"] == 130 and s["headline_girth_mm"] == pytest.approx(210)
    assert s["mean_pressure_kpa"] == B["mean_pressure_kpa"] == s["headline_pressure_kpa"]
    assert s["mean_pressure_mmhg"] == pytest.approx(TARGETS_MMHG["B"], rel=0.005)
    for key, std in STANDARDS.items():
        assert s["compression_classes"][key] == s["classes"][key]["class_at_B"] == std.compression_class(
            B["mean_pressure_mmhg"])
    assert not any(k.startswith("band_") or k == "perimeter_mm" for k in s)  # no single-zone name for a stocking
    # the verdict is the profile's: its largest pressure above B is the course rows' largest round mean
    rows = np.array([(r["height_mm"], r["mean_pressure_kpa"]) for r in s["profile"]])
    above = rows[(rows[:, 0] > 130 + 5) & (rows[:, 0] < 440)]
    peak = s["classes"]["ral"]["profile"]["max_above_B"]
    assert peak["ratio_to_B"] == pytest.approx(above[:, 1].max() / B["mean_pressure_kpa"], rel=0.03)
    text = outputs["solve"][0]
    headline = text.splitlines()[0]
    assert headline.startswith("headline B (130 mm, girth 210 mm): 27.0 mmHg")
    assert headline in PAGE  # the page quotes what solve prints
    assert "graduation fails: profile rises to" in text


def test_the_report_carries_the_headline_and_class_solve_printed(day):
    folder, outputs = day
    page = (folder / "report.html").read_text()
    mmhg = re.search(r"headline B \(130 mm, girth 210 mm\): ([0-9.]+ mmHg)", outputs["solve"][0]).group(1)
    assert mmhg in page
    assert "http://" not in page and "https://" not in page  # self-contained


def test_a_batch_over_three_sizes_and_two_ankle_widths_carries_each_point(day):
    pd = pytest.importorskip("pandas")
    folder, outputs = day
    assert outputs["batch"][0].startswith("6 scenes: 6 ok") and "pressure at B" in outputs["batch"][0]
    table = pd.read_csv(folder / "rows.csv")
    sizes = [json.loads(g) for g in dict.fromkeys(table["leg.girths_mm"])]
    assert [s[1] for s in sizes] == [199.5, 210, 220.5]  # B's girth of the three sizes
    mid = table[(table["leg.girths_mm"] == table["leg.girths_mm"][2]) & (table["zone.ankle.initial_perimeter_mm"] == 133.8)]
    for point, target in TARGETS_MMHG.items():  # the middle size with the designed ankle (to 0.05 mm) is the design
        assert mid[f"{point}.pressure_mmhg"].item() == pytest.approx(target, rel=0.005)
    for _, row in table.iterrows():
        assert row["mean_pressure_kpa"] == row["B.pressure_kpa"]
        assert row["B.girth_mm"] == pytest.approx(json.loads(row["leg.girths_mm"])[1])
        assert row["C.ratio_to_B"] == pytest.approx(row["C.pressure_kpa"] / row["B.pressure_kpa"], rel=1e-9)
        assert str(row["class_at_B.ral"]) == str(standard("ral").compression_class(row["B.pressure_mmhg"]))
        assert not row["graduation.ral"] and pd.isna(row["graduation.fr"])  # none sourced for NF G30-102: empty
    # a narrower ankle presses harder at B, and the calf and knee zones do not notice
    narrow = table[table["zone.ankle.initial_perimeter_mm"] < 133].set_index("leg.girths_mm")
    wide = table[table["zone.ankle.initial_perimeter_mm"] > 133].set_index("leg.girths_mm")
    assert (narrow["B.pressure_kpa"] > 1.03 * wide["B.pressure_kpa"]).all()
    assert np.allclose(narrow["C.pressure_kpa"], wide["C.pressure_kpa"], rtol=2e-3)
    assert np.allclose(narrow["D.pressure_kpa"], wide["D.pressure_kpa"], rtol=2e-3)


def test_the_size_chart_keeps_each_size_in_class_and_a_chart_in_cm_is_refused(day):
    folder, outputs = day
    assert (folder / "sizes.png").is_file()
    chart = folder / "examples/scenes/three_zone_sizes.csv"
    code, out, err = run(["sizes", folder / "designed.toml", "--chart", chart, "--class", "II", "--json"])
    assert code == 0, err
    check = json.loads(out)
    assert {r["size"] for r in check["rows"]} == {"S", "M"} and check["standard"] == standard("ral").name
    for r in check["rows"]:
        assert r["class"] == standard("ral").compression_class(r["B_mmhg"]) == "II" and r["in_class"]
    lines = [line for line in chart.read_text().splitlines() if line and not line.startswith("#")]
    in_cm = [lines[0]] + [",".join(f"{float(c) / 10:g}" if k in (2, 3) else c for k, c in enumerate(line.split(",")))
                          for line in lines[1:]]
    (folder / "chart_cm.csv").write_text("\n".join(in_cm) + "\n")
    code, out, err = run(["sizes", folder / "designed.toml", "--chart", folder / "chart_cm.csv", "--class", "II"])
    assert code == 2 and err.count("\n") == 1 and "cm" in err and not out


def test_the_pages_class_tables_are_the_ones_compfem_classifies_by():
    # the page includes the tables docs/_ext/compfem_docs.py generates from standards.toml at build time
    assert "```{include} _generated/class_tables.part.md" in PAGE
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    from compfem_docs import class_tables_md

    tables = re.findall(r"\n([^\n|]+) \(([^)]+)\):\n\n\| class.*?\n\|[-| ]+\n((?:\|.*\n)+)", "\n" + class_tables_md())
    assert [name for name, _, _ in tables] == [s.name.split(" (")[0] for s in STANDARDS.values()]
    for (_, _, body), std in zip(tables, STANDARDS.values()):
        rows = [[c.strip() for c in line.strip("|").split("|")] for line in body.strip().splitlines()]
        assert [r[0] for r in rows] == list(std.classes_mmhg)
        for name, published, classified in rows:
            low, high = std.classes_mmhg[name]
            numbers = [float(x) for x in re.findall(r"\d+(?:\.\d+)?", classified)]
            assert numbers == ([low] if high is None else [low, high])
            plow, phigh = std.published_mmhg[name]
            if published.startswith("> "):  # "> 36" published; at one decimal its low is 36.1
                plow = round(plow - std.resolution_mmhg, 6)
            assert [float(x) for x in re.findall(r"\d+(?:\.\d+)?", published)] == [plow] + ([] if phigh is None else [phigh])
