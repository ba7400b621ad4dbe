"""Single-fault scenes of the newer kinds: each valid example scene (a stocking, a scan, a probe, a soft leg,
a plan) with one value made wrong (a required key missing, a negative, NaN, a string where a number goes,
a value of the wrong type) is one line on stderr naming the key, exit 2, no traceback and no output file,
before any solve (the solvers are replaced by a stub that fails the test if reached)."""

import copy
import importlib
import math
import tomllib
from pathlib import Path

import pytest

import compfem
import compfem.cli
from compfem.cli import main
from compfem.scene import to_toml

SCENES = Path(__file__).resolve().parent.parent / "examples" / "scenes"
KINDS = {"stocking": "paper_stocking.toml", "scan": "makehuman_ankle_B.toml", "probe": "probe_ankle.toml",
         "soft leg": "soft_ellipse.toml"}
#: the keys a scene cannot do without: (path to the table, key)
REQUIRED = {
    "stocking": [(("zone", 0), k) for k in ("name", "start_height_mm", "end_height_mm", "initial_perimeter_mm",
                                            "course_density_per_mm")] + [(("leg",), "heights_mm"), (("leg",), "girths_mm")],
    "scan": [(("leg",), "surface")],
    "probe": [(("leg",), "perimeter_mm"), (("zone",), "course_density_per_mm")],
    "soft leg": [(("tissue", "layer", 0), "thickness_mm"), (("leg",), "perimeter_mm")],
}
#: values that may be negative: an angle round the leg
SIGNED = {"angle_deg"}


def leaves(data, path=()):
    """(path to the table, key, value) of every value of a scene's tables."""
    for key, value in data.items():
        if isinstance(value, dict):
            yield from leaves(value, path + (key,))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            for k, table in enumerate(value):
                yield from leaves(table, path + (key, k))
        else:
            yield path, key, value


def table_at(data, path):
    for step in path:
        data = data[step]
    return data


def mutations(kind, data):
    """(label, the key the message must name, the mutated tables) of one scene."""
    for path, key in REQUIRED.get(kind, []):
        changed = copy.deepcopy(data)
        del table_at(changed, path)[key]
        yield f"{key} missing", key, changed
    for path, key, value in leaves(data):
        wrong = []
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            wrong += [("a string", str(value)), ("true", True), ("a list", [value]), ("NaN", math.nan)]
            if key not in SIGNED:
                wrong.append(("negative", -3 if value > 0 else -1))
        elif isinstance(value, str):
            wrong += [("a number", 3), ("an unknown word", "bogus-value")] if key != "name" else [("a number", 3)]
        elif isinstance(value, list):
            wrong += [("a string", "1, 2"), ("a list with a string", [str(v) for v in value])]
        for label, bad in wrong:
            changed = copy.deepcopy(data)
            table_at(changed, path)[key] = bad
            yield f"{key} {label}", key, changed


def cases():
    for kind, name in KINDS.items():
        data = tomllib.loads((SCENES / name).read_text())
        for label, key, changed in mutations(kind, data):
            yield pytest.param(kind, changed, key, id=f"{kind}: {label}")


def not_solved(*args, **kwargs):
    raise AssertionError("the scene reached the solver: its fault was not found before any work")


def write_scene(tmp_path, tables):
    path = tmp_path / "scene.toml"
    path.write_text(to_toml(tables))
    return path


def check_one_line(code, err, key, written=""):
    """Exit 2, one line naming the key, no traceback, and no key the user did not write (the fabric's
    height on a leg named for a stocking's zone)."""
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("compfem: error: "), err
    assert "Traceback" not in err and key in err, err
    if "fabric_cent" not in written and key != "fabric_centre_height_mm":
        assert "fabric_cent" not in err, err


@pytest.mark.parametrize("kind, tables, key", list(cases()))
def test_a_scene_with_one_wrong_value_is_one_line_naming_it(kind, tables, key, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(compfem.cli, "solve", not_solved)
    monkeypatch.chdir(tmp_path)
    scene = write_scene(tmp_path, tables)
    if kind == "scan":  # the shipped leg by its name, from the scene's folder
        (tmp_path / "makehuman_left_leg.ply").symlink_to(compfem.legs.MAKEHUMAN_LEFT_LEG)
    out = tmp_path / "out"
    code = main(["solve", str(scene), "--export", str(out)])
    check_one_line(code, capsys.readouterr().err, key, scene.read_text())
    assert not out.exists()


def test_a_probe_on_a_soft_leg_is_named_not_a_sweep(tmp_path, capsys, monkeypatch):
    """No sweep was asked: the probe is named, and said not to be supported on a soft leg yet."""
    monkeypatch.setattr(compfem.cli, "solve", not_solved)
    tables = tomllib.loads((SCENES / "soft_ellipse.toml").read_text())
    tables["probe"] = {"kind": "rigid", "diameter_mm": 4.0, "thickness_mm": 1.0}
    out = tmp_path / "out"
    code = main(["solve", str(write_scene(tmp_path, tables)), "--export", str(out)])
    err = capsys.readouterr().err
    check_one_line(code, err, "probe")
    assert "soft leg" in err and "not supported" in err and "sweep" not in err and not out.exists()


def test_a_batch_whose_every_scene_is_an_input_error_exits_2(tmp_path, capsys, monkeypatch):
    """Scenes that build but each fail as an input error at their solve: the table says why, the status is 2."""
    def every_one_fails(members, **kwargs):
        return [(pos, {"status": "input_error", "error": "past the yarn's data"}) for pos, _ in members]

    monkeypatch.setattr(importlib.import_module("compfem.batch"), "run_task", every_one_fails)
    out = tmp_path / "results.csv"
    code = main(["batch", str(SCENES / "plan_ankle.toml"), "--out", str(out), "--serial", "--quiet"])
    captured = capsys.readouterr()
    assert code == 2 and "6 input_error" in captured.out
    check_one_line(code, captured.err, "every scene is an input error")


PLAN = tomllib.loads((SCENES / "plan_ankle.toml").read_text())


def plan_cases():
    """A plan's single faults that every scene shares: in [base] (a key not varied) or in [vary]."""
    varied = {tuple(k.split(".")) for k in PLAN["vary"]}
    for path, key, value in leaves(PLAN["base"]):
        if path + (key,) in varied:
            continue
        for label, bad in (("a number", 3), ("an unknown word", "knee")) if isinstance(value, str) else ():
            changed = copy.deepcopy(PLAN)
            table_at(changed["base"], path)[key] = bad
            yield pytest.param(changed, key, id=f"[base] {key} {label}")
    for dotted in PLAN["vary"]:
        for label, bad in (("a string in the list", ["220", 230]), ("not a list", 230), ("an empty list", [])):
            changed = copy.deepcopy(PLAN)
            changed["vary"][dotted] = bad
            yield pytest.param(changed, dotted, id=f"[vary] {dotted} {label}")
    changed = copy.deepcopy(PLAN)
    changed["base"]["zone"] = {"preset": "ankle", "initial_perimeter_mm": -148}  # every scene fails to build
    yield pytest.param(changed, "initial_perimeter_mm", id="[base] initial_perimeter_mm negative")


def plan_toml(plan):
    lines = [f"[base.{section}]\n" + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in table.items())
             for section, table in plan["base"].items()]
    lines.append("[vary]\n" + "".join(f'"{k}" = {v!r}\n'.replace("'", '"') for k, v in plan["vary"].items()))
    return "\n".join(lines)


@pytest.mark.parametrize("plan, key", list(plan_cases()))
def test_a_plan_with_one_wrong_value_is_one_line_naming_it_and_writes_nothing(plan, key, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(importlib.import_module("compfem.batch"), "run_task", not_solved)
    path = tmp_path / "plan.toml"
    path.write_text(plan_toml(plan))
    out = tmp_path / "results.csv"
    code = main(["batch", str(path), "--out", str(out), "--serial", "--quiet"])
    check_one_line(code, capsys.readouterr().err, key)
    assert not out.exists()
