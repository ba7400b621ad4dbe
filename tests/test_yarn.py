"""Inlay yarn curve: PCHIP law, slack in compression, data range, CSV validation."""

import numpy as np
import pytest

from compfem.errors import InputError, YarnStrainOutOfRange
from compfem.materials.yarn import YarnCurve, default_yarn_curve


def test_default_curve_passes_through_zero_and_is_monotone():
    c = default_yarn_curve()
    eps = np.linspace(0, c.max_strain, 400)
    F, dF = c.force_and_stiffness(eps)
    assert F[0] == 0.0
    assert np.all(np.diff(F) >= 0)
    assert np.all(dF >= 0)


def test_slack_in_compression():
    c = default_yarn_curve()
    F, dF = c.force_and_stiffness(np.array([-0.5, -1e-9]))
    assert np.all(F == 0) and np.all(dF == 0)


def test_stiffness_and_work_match_finite_differences():
    c = default_yarn_curve()
    eps = np.linspace(0.05, 1.0, 11)
    h = 1e-7
    F, dF = c.force_and_stiffness(eps)
    Fp, _ = c.force_and_stiffness(eps + h)
    Fm, _ = c.force_and_stiffness(eps - h)
    assert np.allclose(dF, (Fp - Fm) / (2 * h), rtol=1e-5)
    assert np.allclose(F, (c.work(eps + h) - c.work(eps - h)) / (2 * h), rtol=1e-6)


def test_beyond_data_raises_with_range_unless_extrapolated():
    c = default_yarn_curve()
    with pytest.raises(YarnStrainOutOfRange, match=r"strain 1\.5 .*\[0, 1\.09184\]"):
        c(np.array([1.5]))
    F, dF = c.force_and_stiffness(np.array([c.max_strain + 0.1]), extrapolate="linear")
    end_F, end_dF = c.force_and_stiffness(np.array([c.max_strain]))
    assert np.isclose(dF[0], end_dF[0]) and np.isclose(F[0], end_F[0] + 0.1 * end_dF[0])


@pytest.mark.parametrize(
    "text, message",
    [
        ("strain,force_n\n0.1,0.01\n0.05,0.02\n", "line 3: strains must increase"),
        ("strain,force_n\n0.1,-0.01\n", "line 2: strain and force_n must be finite and >= 0"),
        ("strain,force_n\n0.1,abc\n", "line 2: expected two numbers"),
        ("strain,force_n\n0.1,nan\n", "line 2: strain and force_n must be finite"),
        ("epsilon,F\n0.1,0.01\n", "line 1: header must be 'strain,force_n'"),
        ("# only comments\n", "no data rows"),
        ("strain,force_n\n0.1,0.2,0.3\n", "line 2: expected two numbers"),
    ],
)
def test_csv_errors_name_file_and_line(tmp_path, text, message):
    p = tmp_path / "curve.csv"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        YarnCurve.from_csv(p)
    assert str(p) in str(info.value) and message in str(info.value)


def test_csv_roundtrip(tmp_path):
    p = tmp_path / "curve.csv"
    p.write_text("# test\nstrain,force_n\n0.5,0.05\n1.0,0.12\n")
    c = YarnCurve.from_csv(p)
    assert np.isclose(c(np.array([0.5]))[0], 0.05) and c.max_strain == 1.0


# -- a designer's own files: separators, units, a falling force ------------------------------------------
STRAINS, FORCES_N = (0.1, 0.3, 0.6, 1.0), (0.004, 0.03, 0.084, 0.18)


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def reference():
    return YarnCurve(STRAINS, FORCES_N)


@pytest.mark.parametrize("text, needle", [
    ("strain;force_n\n0.1;0.004\n", "semicolon-separated"),
    ("0,1;0,004\n0,3;0,03\n", "semicolon-separated"),
    ("strain\tforce_n\n0.1\t0.004\n", "tab-separated"),
    ("0.1 0.004\n0.3 0.03\n", "space-separated"),
    ("strain,force_n\n0,1,0,004\n", "decimal commas"),
])
def test_another_separator_or_decimal_commas_are_named_as_such(tmp_path, text, needle):
    with pytest.raises(InputError, match=needle) as info:
        YarnCurve.from_csv(write(tmp_path, "y.csv", text))
    assert "header" not in str(info.value) and ("--delimiter" in str(info.value) or "decimal points" in str(info.value))


@pytest.mark.parametrize("delimiter, text", [
    (";", "strain;force_n\n" + "".join(f"{e};{f}\n" for e, f in zip(STRAINS, FORCES_N)).replace(".", ",")),
    ("tab", "".join(f"{e}\t{f}\n" for e, f in zip(STRAINS, FORCES_N))),
    ("space", "".join(f"{e}  {f}\n" for e, f in zip(STRAINS, FORCES_N))),
])
def test_the_delimiter_reads_the_file_and_decimal_commas_with_it(tmp_path, delimiter, text):
    curve = YarnCurve.from_csv(write(tmp_path, "y.csv", text), delimiter=delimiter)
    assert curve.sha256 == reference().sha256


def test_strains_that_look_like_percent_are_refused_unless_the_unit_is_given(tmp_path):
    p = write(tmp_path, "pct.csv", "strain,force_n\n" + "".join(f"{100 * e:g},{f}\n" for e, f in zip(STRAINS, FORCES_N)))
    with pytest.raises(InputError, match=r"looks like percent.*--strain-unit percent"):
        YarnCurve.from_csv(p)
    assert np.allclose(YarnCurve.from_csv(p, strain_unit="percent").strain, reference().strain, rtol=1e-15)
    assert YarnCurve.from_csv(p, strain_unit="fraction").max_strain == 100.0  # said to be fractions: read so
    header = write(tmp_path, "h.csv", "strain_percent,force_n\n10,0.004\n30,0.03\n60,0.084\n100,0.18\n")
    assert np.allclose(YarnCurve.from_csv(header).strain, reference().strain, rtol=1e-15)
    with pytest.raises(InputError, match="strain_unit"):
        YarnCurve.from_csv(p, strain_unit="permille")


def test_forces_in_centinewtons_millinewtons_or_grams_force(tmp_path):
    for unit, per_n in (("cN", 100.0), ("mN", 1000.0), ("gf", 1 / 0.00980665)):
        p = write(tmp_path, f"{unit}.csv", "".join(f"{e},{f * per_n!r}\n" for e, f in zip(STRAINS, FORCES_N)))
        assert np.allclose(YarnCurve.from_csv(p, force_unit=unit).force_n, reference().force_n, rtol=1e-12)
    header = write(tmp_path, "h.csv", "strain,force_cN\n" + "".join(f"{e},{100 * f!r}\n" for e, f in zip(STRAINS, FORCES_N)))
    assert np.allclose(YarnCurve.from_csv(header).force_n, reference().force_n, rtol=1e-12)
    with pytest.raises(InputError, match="header says the forces are in cN"):
        YarnCurve.from_csv(header, force_unit="N")
    with pytest.raises(InputError, match="force_unit must be one of"):
        YarnCurve.from_csv(header, force_unit="kg")


def test_a_force_that_falls_with_strain_is_warned_in_the_result(tmp_path):
    import compfem as cf
    from compfem import plausibility

    falls = YarnCurve.from_csv(write(tmp_path, "f.csv", "0.1,0.05\n0.3,0.02\n0.5,0.2\n"))
    assert len(falls.warnings()) == 1 and "falls with strain" in falls.warnings()[0] and "0.3" in falls.warnings()[0]
    assert reference().warnings() == [] and default_yarn_curve().warnings() == []
    fabric = cf.Fabric(cf.Zone(60.0, 1.0, length_mm=12.0, helices=0), yarn=falls)
    assert any("falls with strain" in w for w in plausibility.fabric_warnings(fabric))


def run_cli(argv, capsys):
    from compfem.cli import main

    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


SMALL = ["--P0", "60", "--course-density", "1", "--length", "12", "--helices", "0", "--perimeter", "66", "--json"]


def test_the_cli_reads_a_designers_curve_with_its_options(tmp_path, capsys):
    import json

    plain = write(tmp_path, "n.csv", "".join(f"{e},{f}\n" for e, f in zip(STRAINS, FORCES_N)))
    semi = write(tmp_path, "cn.csv", "".join(f"{100 * e:g};{100 * f:g}\n".replace(".", ",") for e, f in zip(STRAINS, FORCES_N)))
    code, out, err = run_cli(["solve", *SMALL, "--yarn-curve", str(semi)], capsys)
    assert code == 2 and err.count("\n") == 1 and "semicolon-separated" in err and "--delimiter ';'" in err
    code, out, err = run_cli(["solve", *SMALL, "--yarn-curve", str(semi), "--delimiter", ";"], capsys)
    assert code == 2 and err.count("\n") == 1 and "--strain-unit percent" in err
    code, out, err = run_cli(["solve", *SMALL, "--yarn-curve", str(semi), "--delimiter", ";", "--strain-unit", "percent",
                              "--force-unit", "cN"], capsys)
    converted = json.loads(out)
    code_n, out_n, _ = run_cli(["solve", *SMALL, "--yarn-curve", str(plain)], capsys)
    assert code == code_n == 0 and converted["mean_pressure_kpa"] == pytest.approx(json.loads(out_n)["mean_pressure_kpa"], rel=1e-9)
    code, out, err = run_cli(["solve", *SMALL, "--force-unit", "cN"], capsys)  # no file to read so
    assert code == 2 and err.count("\n") == 1 and "force_unit" in err


def test_a_scene_names_how_its_curve_is_read(tmp_path):
    from compfem.scene import build_scene, read_scene

    write(tmp_path, "cn.csv", "".join(f"{e};{100 * f:g}\n".replace(".", ",") for e, f in zip(STRAINS, FORCES_N)))
    zone = "[zone]\ninitial_perimeter_mm = 60\ncourse_density_per_mm = 1.0\nlength_mm = 12\nhelices = 0\n"
    scene = write(tmp_path, "s.toml", zone + '[yarn]\ncurve = "cn.csv"\ndelimiter = ";"\nforce_unit = "cN"\n')
    assert build_scene(read_scene(scene)).fabric.yarn.sha256 == reference().sha256
    bad = write(tmp_path, "b.toml", zone + '[yarn]\ncurve = "cn.csv"\nforce_unit = "kN"\n')
    with pytest.raises(InputError, match="force_unit must be one of"):
        read_scene(bad)
    stocking = write(tmp_path, "st.toml", '''
[[zone]]
name = "ankle"
start_height_mm = 0
end_height_mm = 20
initial_perimeter_mm = 60
course_density_per_mm = 1.0
yarn = { curve = "cn.csv", delimiter = ";", force_unit = "cN" }
[stocking]
helices = 0
[leg]
shape = "profile"
heights_mm = [0, 40]
girths_mm = [66, 66]
''')
    assert build_scene(read_scene(stocking)).fabric.zones[0].yarn.sha256 == reference().sha256


def test_a_single_zone_past_the_data_names_its_zone_and_keeps_the_units_hint_far_past():
    import compfem as cf

    fabric = cf.Fabric.paper("ankle")
    with pytest.raises(YarnStrainOutOfRange, match=r"strain 1\.1\d* in zone 'ankle' \(leg perimeter 320 mm\) is "
                                                   r"beyond .*--extrapolate linear"):
        cf.solve(fabric, cf.Cylinder(320.0))
    far = cf.Fabric(cf.Zone(16.0, 1.3, length_mm=30.0, name="z"))
    with pytest.raises(YarnStrainOutOfRange, match=r"in zone 'z' \(leg perimeter 240 mm\) .*different units"):
        cf.solve(far, cf.Cylinder(240.0))
