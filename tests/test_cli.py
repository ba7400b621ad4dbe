"""The compfem command: one-line errors with exit status 2, JSON output, scene files."""

import json

import pytest

from compfem.cli import main


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["solve", "--zone", "ankle", "--perimeter", "-5"], "perimeter"),
        (["solve", "--zone", "ankle", "--perimeter", "nan"], "perimeter"),
        (["solve", "--zone", "knee", "--perimeter", "230"], "zone"),
        (["solve", "--zone", "ankle", "--perimeter", "230", "--E", "-1"], "E"),
        (["solve", "--zone", "ankle", "--perimeter", "230", "--nu", "0.7"], "nu"),
        (["solve", "--zone", "ankle", "--perimeter", "400"], "data range"),
        (["solve", "--zone", "ankle"], "perimeter"),
        (["solve", "--perimeter", "230"], "zone"),
        (["solve", "--zone", "ankle", "--perimeter", "abc"], "perimeter"),
        (["solve", "--zone", "ankle", "--perimeter", "230", "--yarn-curve", "/nonexistent.csv"], "nonexistent"),
        (["solve", "--zone", "ankle", "--perimeter", "230", "--shell-law", "rubber"], "shell law"),
        (["solve", "--zone", "ankle", "--perimeter", "230", "--refine", "0"], "refine"),
    ],
)
def test_bad_input_one_line_exit_2(argv, needle, capsys):
    with pytest.raises(SystemExit) as info:
        raise SystemExit(main(argv))
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_malformed_scene_file(tmp_path, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_text("[zone]\npreset = 'ankle'\nbogus = 3\n")
    assert main(["solve", str(scene), "--perimeter", "230"]) == 2
    assert "bogus" in capsys.readouterr().err
    scene.write_text("[zone\n")
    assert main(["solve", str(scene)]) == 2
    assert "TOML" in capsys.readouterr().err


def test_json_output_no_contact(capsys):
    assert main(["solve", "--zone", "calf", "--perimeter", "190", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("mean_pressure_kpa", "std_pressure_kpa", "laplace_pressure_kpa", "mean_pressure_mmhg",
                "hoop_strain", "converged", "newton_iterations", "wall_time_s", "n_dofs", "extrapolated"):
        assert key in out
    assert out["contact"] is False and out["mean_pressure_kpa"] == 0.0


def test_scene_file_solve(tmp_path, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_text("[zone]\ninitial_perimeter_mm = 60\ncourse_density_per_mm = 1.0\nlength_mm = 12\n"
                     "[yarn]\ncurve = 'none'\n[leg]\nperimeter_mm = 80\n")
    assert main(["solve", str(scene), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["converged"] and out["contact"] and out["mean_pressure_kpa"] > 0


def test_without_dask_the_batch_says_how_to_install_it(tmp_path):
    """(From test_batch, which needs pandas and dask and is skipped without them.)"""
    import subprocess
    import sys

    plan = tmp_path / "plan.toml"
    plan.write_text('[base.zone]\npreset = "ankle"\n[base.leg]\nperimeter_mm = 230\n[vary]\n"leg.perimeter_mm" = [220, 230]\n')
    code = ("import sys; sys.modules['distributed'] = None\n"
            "from compfem.cli import main\n"
            f"sys.exit(main(['batch', {str(plan)!r}, '--out', {str(tmp_path / 'r.csv')!r}]))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 2
    assert run.stderr.strip() == "compfem: error: batches run on Dask, which is not installed: pip install 'compfem[distributed]'"


def test_python_dash_m_compfem_is_the_command():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "compfem", "solve", "--zone", "ankle", "--P0", "-3", "--perimeter", "230"],
                         capture_output=True, text=True)
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "P0" in out.stderr


def test_output_piped_into_a_reader_that_leaves_is_no_traceback():
    import subprocess
    import sys

    out = subprocess.run(f"{sys.executable} -m compfem paper | head -n 1", shell=True, capture_output=True, text=True)
    assert out.stdout.startswith("Table 3") and "Traceback" not in out.stderr and "Error" not in out.stderr
