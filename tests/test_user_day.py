"""A first user's day (the exact inputs a textile engineer typed): plausibility warnings, errors that
point to the fix, scene values of the wrong kind, no contact in words, the class of every solve,
traceable and replaceable exports, CSV details. Each case checks the exit status and the words."""

import json
import math

import pytest

import compfem as cf
from compfem.cli import main
from compfem.plausibility import PlausibilityWarning

USER = ["--P0", "160", "--course-density", "1.3", "--thickness", "1.2", "--E", "0.03", "--nu", "0.2"]
# the user's own yarn: strain 0, 0.05, 0.1, 0.2 ... 1.2 with these forces (N)
YARN_STRAINS = (0, 0.05, *(round(0.1 * k, 1) for k in range(1, 13)))
YARN_FORCES_N = (0, 0, 0.004, 0.015, 0.03, 0.046, 0.064, 0.084, 0.105, 0.128, 0.153, 0.18, 0.212, 0.25)


def write_yarn(path, *, percent=False, bom=False, header=True):
    scale = 100 if percent else 1
    lines = (["strain,force_n"] if header else []) + [f"{scale * e:g},{f:g}" for e, f in zip(YARN_STRAINS, YARN_FORCES_N)]
    path.write_bytes(("\ufeff" if bom else "").encode() + "\n".join(lines).encode() + b"\n")
    return path


def run(argv, capsys):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_the_users_design_gives_the_hoop_balance(tmp_path, capsys):
    yarn = write_yarn(tmp_path / "yarn.csv")
    code, out, err = run(["solve", *USER, "--yarn-curve", str(yarn), "--perimeter", "240", "--json"], capsys)
    summary = json.loads(out)
    assert code == 0 and summary["warnings"] == [] and err == ""
    assert summary["mean_pressure_mmhg"] == pytest.approx(18.32, abs=0.01)
    assert summary["mean_pressure_kpa"] == pytest.approx(summary["laplace_pressure_kpa"], rel=1e-3)
    assert summary["compression_classes"] == {"fr": "2", "ral": "I", "uk": "II"}  # 18.3 mmHg


def test_yarn_strain_in_percent_is_an_error_unless_its_unit_is_given(tmp_path, capsys):
    yarn = write_yarn(tmp_path / "yarn_percent.csv", percent=True)
    code, out, err = run(["solve", *USER, "--yarn-curve", str(yarn), "--perimeter", "240", "--json"], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1 and "percent" in err and "--strain-unit percent" in err
    code, out, err = run(["solve", *USER, "--yarn-curve", str(yarn), "--strain-unit", "percent", "--perimeter", "240",
                          "--json"], capsys)
    assert code == 0 and err == "" and json.loads(out)["mean_pressure_mmhg"] == pytest.approx(18.32, abs=0.01)
    code, out, err = run(["solve", *USER, "--yarn-curve", str(yarn), "--strain-unit", "fraction", "--perimeter", "240",
                          "--json"], capsys)
    summary = json.loads(out)
    assert code == 0 and summary["mean_pressure_mmhg"] < 3  # said to be fractions: read as given, a soft yarn
    assert any("percent" in w for w in summary["warnings"])
    assert "compfem: warning:" in err and "percent" in err and err.count("\n") == len(summary["warnings"])


def test_centimetres_for_millimetres_are_warnings(capsys):
    code, out, err = run(["solve", "--P0", "16", "--course-density", "13", "--thickness", "0.12", "--perimeter", "24",
                          "--length", "5", "--json"], capsys)
    summary = json.loads(out)
    assert code == 0
    text = " ".join(summary["warnings"])
    for needle in ("P0", "per cm", "thickness_mm", "leg perimeter_mm", "mmHg"):
        assert needle in text
    assert summary["mean_pressure_mmhg"] > 100


def test_a_strain_far_past_the_data_blames_the_input_near_suggests_extrapolation(capsys):
    code, _, err = run(["solve", "--P0", "16", "--course-density", "1.3", "--perimeter", "240"], capsys)
    assert code == 2 and "likely mistake" in err and "extrapolate" not in err.split("likely mistake")[0]
    assert err.count("\n") >= 1 and "Traceback" not in err
    code, _, err = run(["solve", "--zone", "ankle", "--perimeter", "320"], capsys)  # strain 1.16, data end 1.09
    assert code == 2 and "--extrapolate linear" in err


def test_no_contact_is_said_in_words(capsys):
    code, out, _ = run(["solve", *USER, "--perimeter", "150"], capsys)
    assert code == 0 and "no contact" in out and "fits inside the relaxed fabric" in out and "10 mm" in out
    code, out, _ = run(["solve", *USER, "--perimeter", "150", "--json"], capsys)
    summary = json.loads(out)
    assert summary["contact"] is False and "no contact" in summary["note"]


def test_every_solve_prints_its_class_and_model(capsys):
    code, out, _ = run(["solve", "--zone", "ankle", "--perimeter", "230"], capsys)
    assert code == 0 and "France (NF G30-102) 2" in out and "RAL-GZ 387" in out and "BS 6612" in out
    assert "sector model:" in out and "screw-invariant" in out


def test_sweep_standard_and_unknown_standard_key(tmp_path, capsys):
    code, out, _ = run(["sweep", "--zone", "ankle", "--perimeters", "230,240", "--standard", "uk"], capsys)
    assert code == 0 and "UK (BS 6612)" in out
    with pytest.raises(cf.InputError, match="fr, ral, uk"):
        cf.sweep(cf.Fabric.paper("ankle"), [230.0], standard="RAL-GZ")
    assert cf.sweep(cf.Fabric.paper("ankle"), [230.0], standard="RAL").rows[0]["compression_class"] is None


SCENE = {"zone": {"initial_perimeter_mm": 160, "course_density_per_mm": 1.3, "thickness_mm": 1.2, "helices": 2,
                  "length_mm": 50, "preset": "ankle"},
         "shell": {"law": "hencky", "E_mpa": 0.03, "nu": 0.2},
         "yarn": {"curve": "default", "extrapolate": "none"},
         "leg": {"perimeter_mm": 240},
         "solver": {"free_z": False, "refine": 1, "contact_surface": "midsurface"}}
BAD_VALUES = {"quoted number": '"3"', "bool": "true", "list": "[1, 2]", "table": "{ a = 1 }", "negative": "-3",
              "nan": "nan"}


def toml_value(value):
    return json.dumps(value) if isinstance(value, str) else str(value).lower()


def scene_text(section, key, raw):
    lines = []
    for name, table in SCENE.items():
        lines.append(f"[{name}]")
        lines += [f"{k} = {raw if (name, k) == (section, key) else toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


GRID = [(s, k, kind) for s, table in SCENE.items() for k in table for kind in BAD_VALUES]


def test_the_grid_covers_every_key_six_ways():
    assert len(GRID) == 6 * sum(len(t) for t in SCENE.values()) >= 90


@pytest.mark.parametrize("section, key, kind", GRID)
def test_every_scene_value_of_the_wrong_kind_is_one_line_exit_2(section, key, kind, tmp_path, capsys):
    """Each key set in turn to a quoted number, a bool, a list, a table, -3 or nan: never a traceback;
    either a one-line error naming the key (exit 2) or, where the value is allowed, a solve."""
    path = tmp_path / "scene.toml"
    path.write_text(scene_text(section, key, BAD_VALUES[kind]))
    code = main(["solve", str(path), "--json"])
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    if kind == "bool" and key == "free_z":  # the one key for which a bool is right
        assert code == 0
        return
    assert code == 2, captured
    assert captured.err.count("\n") == 1
    assert key.split("_mm")[0].split("_per")[0] in captured.err or section in captured.err


def test_a_quoted_number_says_to_drop_the_quotes(tmp_path, capsys):
    path = tmp_path / "scene.toml"
    path.write_text(scene_text("leg", "perimeter_mm", '"240"'))
    code, _, err = run(["solve", str(path)], capsys)
    assert code == 2 and "[leg] perimeter_mm must be a number (write it without quotes)" in err


def test_a_stale_export_folder_is_refused_or_replaced_as_a_whole(tmp_path, capsys):
    out = tmp_path / "exp"
    base = ["solve", "--P0", "60", "--course-density", "1", "--length", "12", "--perimeter", "80", "--export", str(out)]
    assert main([*base, "--format", "xdmf"]) == 0
    assert (out / "fabric.h5").is_file()
    capsys.readouterr()
    code, _, err = run(base, capsys)
    assert code == 2 and "earlier export" in err and "--overwrite" in err
    assert (out / "fabric.h5").is_file()  # nothing touched
    assert main([*base, "--overwrite"]) == 0
    names = {p.name for p in out.iterdir()}
    assert "fabric.h5" not in names and "fabric.xdmf" not in names and "fabric.vtu" in names


def test_result_json_records_every_input_and_reruns(tmp_path, capsys):
    yarn = write_yarn(tmp_path / "yarn.csv")
    out = tmp_path / "exp"
    assert main(["solve", *USER, "--yarn-curve", str(yarn), "--perimeter", "240", "--contact-surface", "inner",
                 "--export", str(out)]) == 0
    saved = json.loads((out / "result.json").read_text())
    scene = saved["scene"]
    assert scene["compfem_version"] == cf.__version__
    assert scene["zone"]["initial_perimeter_mm"] == 160 and scene["shell"] == {"law": "hencky", "E_mpa": 0.03, "nu": 0.2}
    assert scene["yarn"]["curve"].endswith("yarn.csv") and len(scene["yarn"]["sha256"]) == 64
    assert scene["yarn"]["force_n"][-1] == 0.25 and scene["solver"]["contact_surface"] == "inner"
    assert scene["solver"]["rtol"] == cf.SolverOptions().rtol
    yarn.unlink()  # the re-run needs only the result.json
    capsys.readouterr()
    code, printed, _ = run(["solve", str(out / "result.json"), "--json"], capsys)
    assert code == 0 and json.loads(printed)["mean_pressure_kpa"] == pytest.approx(saved["mean_pressure_kpa"], rel=1e-12)


def test_a_result_of_the_shipped_curve_reruns_with_the_shipped_curve(tmp_path, capsys):
    out = tmp_path / "exp"
    assert main(["solve", "--zone", "ankle", "--perimeter", "230", "--shell-law", "svk", "--export", str(out)]) == 0
    assert json.loads((out / "result.json").read_text())["scene"]["yarn"]["curve"] == "default"
    capsys.readouterr()
    code, printed, err = run(["solve", str(out / "result.json"), "--json"], capsys)
    assert code == 0 and "identified under other assumptions" in err  # its assumptions came along


def test_csv_with_a_byte_order_mark_and_without_a_header(tmp_path):
    with_bom = cf.YarnCurve.from_csv(write_yarn(tmp_path / "bom.csv", bom=True))
    headerless = cf.YarnCurve.from_csv(write_yarn(tmp_path / "plain.csv", header=False))
    assert with_bom.sha256 == headerless.sha256 and with_bom.max_strain == 1.2


def test_warnings_reach_python_callers_too():
    with pytest.warns(PlausibilityWarning, match="cm"):
        res = cf.solve(cf.Fabric(cf.Zone(16.0, 1.3, length_mm=5.0)), cf.Cylinder(24.0))
    assert any("P0" in w for w in res.warnings) and math.isfinite(res.mean_pressure_kpa)
