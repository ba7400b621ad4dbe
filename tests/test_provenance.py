"""Traceability: a yarn curve's assumptions travel with its data (result.json, scene tables), and every output
records the version, git commit and library versions it was made with (version.provenance)."""

import json
import subprocess
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import compfem as cf
from compfem import version
from compfem.cli import main
from compfem.errors import InputError
from compfem.scene import Scene, build_scene, read_scene

#: what a curve of one's own was identified under (as compfem identify records it)
ASSUMED = {"law": "hencky", "E_mpa": 0.02, "nu": 0.1, "thickness_mm": 1.0, "free_z": False, "axial_stretch": 1.0,
           "contact_surface": "midsurface"}


def _identified_curve():
    curve = cf.YarnCurve(np.linspace(0.0, 1.2, 7), 0.12 * np.linspace(0.0, 1.2, 7) ** 1.3, source="my_yarn.csv")
    curve.identified_for = dict(ASSUMED)
    return curve


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """(a result.json as export writes it, the result): its summary, its inputs under "scene", its provenance."""
    path = tmp_path_factory.mktemp("trace") / "result.json"
    res = cf.solve(cf.Fabric.paper("ankle", yarn=_identified_curve()), cf.Cylinder(200.0))
    assert res.warnings == []  # solved under the curve's own assumptions
    assert res.report["provenance"] == version.provenance()  # the result carries what it was computed with
    path.write_text(json.dumps({**res.summary(), "scene": res.inputs(), "provenance": res.report["provenance"]}))
    return path, res


@pytest.mark.slow
def test_export_writes_the_provenance_into_result_json(exported, tmp_path):
    exported[1].export(tmp_path / "run")
    data = json.loads((tmp_path / "run" / "result.json").read_text())
    assert data["provenance"] == version.provenance() and data["scene"]["yarn"]["identified_for"] == ASSUMED


def test_result_json_keeps_the_curves_assumptions_and_a_rerun_under_others_warns(exported, capsys):
    path, res = exported
    data = json.loads(path.read_text())
    assert data["scene"]["yarn"]["identified_for"] == ASSUMED
    again = Scene.read(path)
    assert again.fabric.yarn.identified_for == ASSUMED
    assert again.tables()["yarn"]["identified_for"] == ASSUMED  # and on to its next result.json
    # the same law: silent; another law (as from the CSV): warned on stderr and in the JSON
    assert main(["solve", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["warnings"] == []
    assert main(["solve", str(path), "--shell-law", "neo-hookean", "--json"]) == 0
    out, err = capsys.readouterr()
    warned = json.loads(out)["warnings"]
    assert len(warned) == 1 and "identified under other assumptions" in warned[0] and "law neo-hookean" in warned[0]
    assert "identified under other assumptions" in err


def test_a_scene_states_a_curves_assumptions_and_unknown_ones_are_refused(tmp_path):
    curve = tmp_path / "y.csv"
    curve.write_text("strain,force_n\n0.5,0.05\n1.0,0.12\n")
    scene = tmp_path / "s.toml"
    scene.write_text(f'[zone]\npreset = "ankle"\n[yarn]\ncurve = "{curve.name}"\n'
                     '[yarn.identified_for]\nlaw = "svk"\nE_mpa = 0.03\n[leg]\nperimeter_mm = 200\n')
    assert Scene.read(scene).fabric.yarn.identified_for == {"law": "svk", "E_mpa": 0.03}
    scene.write_text(scene.read_text().replace('law = "svk"', 'colour = "red"'))
    with pytest.raises(InputError, match=r"\[yarn\] identified_for: unknown key 'colour' \(allowed: law, E_mpa"):
        Scene.read(scene)
    data = read_scene(scene)
    data["yarn"]["identified_for"] = {"E_mpa": "0.03"}
    with pytest.raises(InputError, match="identified_for E_mpa must be a number"):
        build_scene(data)


def test_provenance_names_the_checkout_commit_and_the_library_versions():
    record = version.provenance()
    assert record["compfem_version"] == cf.__version__
    assert record["libraries"] == {name: metadata.version(name) for name in version.LIBRARIES}
    root = Path(version.__file__).resolve().parents[2]
    if (root / ".git").exists():
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True).stdout
        assert record["git_commit"] == head.strip() and isinstance(record["git_dirty"], bool)
    record["libraries"]["numpy"] = "edited"
    assert version.provenance()["libraries"]["numpy"] == metadata.version("numpy")  # a copy each call
    label = version.provenance_label()
    assert label.startswith(f"compfem {cf.__version__} (") and f"pyamg {metadata.version('pyamg')}" in label


def test_provenance_without_a_checkout_or_without_git(tmp_path, monkeypatch):
    assert version._git_state(tmp_path) == (None, None)  # an installed wheel: no checkout above it

    def no_git(*args, **kwargs):
        raise FileNotFoundError("git")

    monkeypatch.setattr(subprocess, "run", no_git)
    assert version._git_state(Path(version.__file__).resolve().parents[2]) == (None, None)
    record = {"compfem_version": "0.1.0", "git_commit": None, "git_dirty": None, "libraries": {"numpy": "2.0"}}
    assert version.provenance_label(record) == "compfem 0.1.0 (not a git checkout); numpy 2.0"


def test_every_output_records_the_provenance(exported, tmp_path, capsys):
    path, res = exported
    record = version.provenance()
    assert main(["solve", "--zone", "ankle", "--perimeter", "200", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["provenance"] == record
    scene = Scene(cf.Fabric.paper("ankle", shell=cf.NeoHookean(0.02, 0.1)), cf.Cylinder(200.0))
    folder = cf.write_deck(scene, tmp_path / "deck")
    assert f"** provenance: {version.provenance_label()}\n" in (folder / "deck.inp").read_text()
    assert json.loads((folder / "deck.json").read_text())["provenance"] == record


def test_a_batch_row_records_the_provenance_of_the_process_that_solved_it():
    scene = Scene(cf.Fabric.paper("ankle"), cf.Cylinder(200.0))
    table = cf.batch([scene], client="serial", progress=False)
    assert list(table["provenance"]) == [version.provenance_label()]
