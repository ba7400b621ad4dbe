"""Decks for CalculiX and Abaqus (compfem.deck): every deck written is parsed back and counted against the model.

The Abaqus keyword rules these decks rely on (checked on the parsed deck, no Abaqus run is claimed):
- every data line of *NODE and *ELEMENT is "id, ..." with the element type's node count (M3D4/S4/S4R 4,
  CONN3D2 2, C3D8 8), ids unique across the deck;
- a CONN3D2 element set has a *CONNECTOR SECTION naming a *CONNECTOR BEHAVIOR with AXIAL on its data line,
  and the behavior's *CONNECTOR ELASTICITY, NONLINEAR gives (force, relative displacement) pairs in ascending
  displacement;
- *SURFACE, TYPE=ELEMENT of a shell set takes SPOS/SNEG, of a solid set S1..S6; *CONTACT PAIR lists slave, master;
- history data (*BOUNDARY with values, output requests) sit between *STEP and *END STEP.
"""

import json
import shutil
import subprocess

import numpy as np
import pytest

import compfem as cf
from compfem import gallery
from compfem.cli import main
from compfem.deck import deck_counts, parse_deck, read_frd
from compfem.reduction import choose_model
from compfem.scene import Scene

NODES_PER_TYPE = {"M3D4": 4, "S4": 4, "S4R": 4, "SPRINGA": 2, "CONN3D2": 2, "C3D8": 8}


def _svk_scene(leg=None, **fabric):
    fab = gallery.small_tube(shell=cf.SaintVenantKirchhoff(0.02, 0.1), yarn=cf.YarnCurve.linear(0.08, 2.0), **fabric)
    return Scene(fab, leg or cf.Cylinder(50.0))


def _check_counts(folder, scene):
    counts = deck_counts(folder / "deck.inp")
    model, _ = choose_model(scene.fabric, model="full", leg=scene.leg)
    mesh = model.mesh
    assert counts["fabric_nodes"] == mesh.n_nodes
    assert counts["connectors"] == len(mesh.connectors)
    assert counts["contact_faces"] == mesh.n_elements
    assert sum(counts["elements"].get(t, 0) for t in ("M3D4", "S4", "S4R")) == mesh.n_elements
    assert counts["leg_faces"] == counts["elements"]["C3D8"]
    deck_map = json.loads((folder / "deck.json").read_text())
    assert deck_map["nodes"] == mesh.n_nodes and deck_map["connectors"] == len(mesh.connectors)
    return counts, model


def _check_rules(path):
    """The keyword rules of the module doc, on the parsed deck."""
    blocks = parse_deck(path)
    ids = {"NODE": [], "ELEMENT": []}
    in_step = False
    behaviors = {params["NAME"]: k for k, (key, params, _) in enumerate(blocks) if key == "CONNECTOR BEHAVIOR"}
    for k, (key, params, rows) in enumerate(blocks):
        if key == "STEP":
            in_step = True
        if key == "END STEP":
            in_step = False
        if key in ("NODE FILE", "CONTACT FILE", "OUTPUT", "NODE OUTPUT", "CONTACT OUTPUT", "STATIC"):
            assert in_step, key
        if key == "ELEMENT":
            assert all(len(r) == 1 + NODES_PER_TYPE[params["TYPE"]] for r in rows)
        if key in ids:
            ids[key] += [int(r[0]) for r in rows]
        if key == "CONNECTOR SECTION":
            assert rows[0] == ["AXIAL"] and params["BEHAVIOR"] in behaviors
        if key == "CONNECTOR ELASTICITY" or (key == "SPRING" and "NONLINEAR" in params):
            table = np.array(rows, float)
            assert np.all(np.diff(table[:, 1]) > 0) and np.all(table[:, 0] >= 0)
            assert all("." in c for r in rows for c in r)  # reals with a decimal point (CalculiX reads ints as DOFs)
        if key == "SURFACE":
            assert rows[0][1] in ("SNEG", "SPOS", "S2")
    for key, values in ids.items():
        assert len(values) == len(set(values)), f"{key} ids repeat"
    return blocks


@pytest.mark.parametrize("format, law", [("calculix", cf.SaintVenantKirchhoff(0.02, 0.1)), ("abaqus", cf.Hencky()),
                                         ("calculix", cf.NeoHookean(0.02, 0.1)), ("abaqus", cf.NeoHookean(0.02, 0.1))])
def test_deck_counts_and_rules(tmp_path, format, law):
    scene = Scene(gallery.small_tube(shell=law, yarn=cf.YarnCurve.linear(0.08, 2.0)), cf.Cylinder(50.0))
    folder = cf.write_deck(scene, tmp_path / "d", format=format)
    counts, model = _check_counts(folder, scene)
    blocks = _check_rules(folder / "deck.inp")
    keys = counts["keywords"]
    assert ("SPRING" in keys) == (format == "calculix") and ("CONNECTOR ELASTICITY" in keys) == (format == "abaqus")
    assert ("HYPERELASTIC" in keys) == (law.name == "neo-hookean")
    text = (folder / "deck.inp").read_text()
    assert text.startswith(f"** compfem {cf.__version__}") and '"perimeter_mm": 50.0' in text
    # the held DOFs are compfem's: every axial DOF, node 1's and the yarn ends' round DOF
    sets = {params["NSET"]: [int(c) for r in rows for c in r] for key, params, rows in blocks if key == "NSET"}
    assert len(sets["HELD_AXIAL"]) == model.mesh.n_nodes
    assert sorted(sets["HELD_ROUND"]) == sorted(np.flatnonzero(model.fixed.reshape(-1, 3)[:, 1]) + 1)


def test_leg_path_from_inside_to_the_leg(tmp_path):
    """The leg's nodes start inside the relaxed tube and end on the leg, less half the thickness (midsurface)."""
    scene = _svk_scene(cf.EllipticCylinder(50.0, 1.3))
    folder = cf.write_deck(scene, tmp_path / "d")
    _check_counts(folder, scene)
    blocks = parse_deck(folder / "deck.inp")
    deck_map = json.loads((folder / "deck.json").read_text())
    first = deck_map["leg_node_first"]
    nodes = np.array([r for key, params, rows in blocks if key == "NODE" and params["NSET"] == "LEG" for r in rows], float)
    motion = np.zeros((len(nodes), 3))
    step = [k for k, b in enumerate(blocks) if b[0] == "STEP"][0]
    for key, _, rows in blocks[step:]:
        if key == "BOUNDARY":
            table = np.array([r for r in rows if int(r[0]) >= first], float)
            motion[table[:, 0].astype(int) - first, table[:, 1].astype(int) - 1] = table[:, 3]
    start, end = nodes[:, 1:], nodes[:, 1:] + motion
    outer = slice(len(nodes) // 2, None)
    tube_radius = scene.fabric.zone.initial_perimeter_mm / (2 * np.pi)
    assert np.hypot(*start[outer, :2].T).max() < tube_radius
    # on the ellipse, t/2 inside along the normal (the radial gap over the gradient's length, to first order)
    distance = scene.leg.gap(end[outer]) / np.linalg.norm(scene.leg.gap_gradient(end[outer]), axis=1)
    np.testing.assert_allclose(distance, -0.5 * scene.fabric.zone.thickness_mm, atol=2e-3)


def test_stocking_deck_has_its_zones(tmp_path):
    leg = cf.LegProfile((60, 120, 330, 450), (240, 230, 370, 360))
    scene = Scene(gallery.paper_stocking(), leg)
    with pytest.raises(cf.InputError, match="hencky.*calculix"):
        cf.write_deck(scene, tmp_path / "no")
    assert not (tmp_path / "no").exists()
    folder = cf.write_deck(scene, tmp_path / "d", format="abaqus")
    counts, model = _check_counts(folder, scene)
    assert counts["elements"]["CONN3D2"] == len(model.connectors)


@pytest.mark.parametrize("scene, match", [
    (lambda: _svk_scene().replace(fabric=gallery.small_tube(shell=gallery.ThinNeoHookean())), "numpy only"),
    (lambda: _svk_scene().replace(fabric=gallery.small_tube()), "hencky.*calculix"),
    (lambda: _svk_scene(cf.SoftLeg(cf.Cylinder(100.0), cf.NeoHookeanTissue(20.0, 0.45))), "rigid"),
])
def test_bad_scene_one_line_nothing_written(tmp_path, capsys, scene, match):
    scene = scene()
    with pytest.raises(cf.InputError, match=match):
        cf.write_deck(scene, tmp_path / "d")
    assert list(tmp_path.iterdir()) == []
    toml = tmp_path.parent / f"{tmp_path.name}.toml"
    from compfem.scene import to_toml

    toml.write_text(to_toml(scene.tables()))
    assert main(["deck", str(toml), "--out", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "error" in err
    assert list(tmp_path.iterdir()) == []


def test_cli_deck_and_read_errors(tmp_path, capsys):
    out = tmp_path / "d"
    assert main(["deck", "--zone", "ankle", "--shell-law", "svk", "--perimeter", "230", "--out", str(out)]) == 0
    assert (out / "deck.inp").is_file() and "written" in capsys.readouterr().out
    assert main(["deck", "--zone", "ankle", "--shell-law", "svk", "--perimeter", "230", "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["deck-read", str(out)]) == 2  # no ccx results yet
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "deck.frd" in err


def test_read_frd_blocks(tmp_path):
    """The .frd reader on a hand-written file of CalculiX's fixed columns."""
    path = tmp_path / "x.frd"
    path.write_text("    2C                             2                                     1\n"
                    " -1         1 1.00000E+00 0.00000E+00 0.00000E+00\n"
                    " -1         2 0.00000E+00 1.00000E+00 2.00000E+00\n"
                    " -3\n"
                    "    1PSTEP                         1           1           1\n"
                    " -4  DISP        4    1\n"
                    " -5  D1          1    2    1    0\n"
                    " -1         1 5.00000E-01-1.00000E-01 0.00000E+00\n"
                    " -1         2 0.00000E+00 2.50000E-01 0.00000E+00\n"
                    " -3\n")
    nodes, blocks = read_frd(path)
    assert nodes[2] == [0.0, 1.0, 2.0]
    assert blocks["DISP"][1] == [0.5, -0.1, 0.0]


def test_driven_deck_no_leg_springs_on_their_own_nodes(tmp_path):
    """leg_model='driven': no leg and no contact; every fabric node's and yarn node's radial DOF prescribed to the
    leg's radius, the springs on the yarn nodes, whose round and axial DOFs are tied to their fabric node's."""
    scene = _svk_scene()
    folder = cf.write_deck(scene, tmp_path / "d", leg_model="driven")
    counts = deck_counts(folder / "deck.inp")
    model, _ = choose_model(scene.fabric, model="full", leg=scene.leg)
    n = model.mesh.n_nodes
    assert "C3D8" not in counts["elements"] and "CONTACT PAIR" not in counts["keywords"]
    deck_map = json.loads((folder / "deck.json").read_text())
    assert deck_map["leg_model"] == "driven" and deck_map["yarn_node_first"] == n + 1
    yarn_nodes = np.unique(model.connectors)
    blocks = _check_rules(folder / "deck.inp")
    springs = np.array([r for key, params, rows in blocks if key == "ELEMENT" and params["TYPE"] == "SPRINGA"
                        for r in rows], int)
    np.testing.assert_array_equal(springs[:, 1:], model.connectors + n + 1)
    equations = [rows for key, _, rows in blocks if key == "EQUATION"][0]
    terms = np.array([r for r in equations if len(r) == 6], float)
    assert len(terms) == 2 * len(yarn_nodes)
    np.testing.assert_array_equal(terms[:, 0] - n, terms[:, 3])  # yarn node k + n tied to fabric node k
    step = [k for k, b in enumerate(blocks) if b[0] == "STEP"][0]
    radial = np.array([r for key, _, rows in blocks[step:] if key == "BOUNDARY" for r in rows], float)
    assert np.all(radial[:, 1] == 1) and len(radial) == n + len(yarn_nodes)
    r0 = np.hypot(*model.X[:, :2].T)
    np.testing.assert_allclose(radial[:n, 3], scene.leg.equivalent_radius_mm - r0)
    with pytest.raises(cf.InputError, match="Cylinder"):
        cf.write_deck(_svk_scene(cf.EllipticCylinder(50.0, 1.3)), tmp_path / "e", leg_model="driven")


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX (ccx) is not on PATH (.ci/run installs calculix-ccx)")
def test_calculix_driven_small_tube(tmp_path):
    """ccx on the small tube with its inlay (SVK, linear yarn), driven onto a 50 mm cylinder: the band mean from
    CalculiX's reactions within 0.5 % of compfem's (measured +0.18 %, about 1 s)."""
    scene = _svk_scene()
    folder = cf.write_deck(scene, tmp_path / "d", leg_model="driven")
    subprocess.run(["ccx", "deck"], cwd=folder, check=True, capture_output=True, timeout=300,
                   env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"})
    read = cf.read_deck_result(folder)
    assert abs(read["mean_difference_percent"]) < 0.5

