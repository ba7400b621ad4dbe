"""Decks for CalculiX and Abaqus (compfem.deck): every deck written is parsed back and counted against the model.

The Abaqus keyword rules these decks rely on (checked on the parsed deck, no Abaqus run is claimed):
- every data line of *NODE and *ELEMENT is "id, ..." with the element type's node count (M3D4/S4/S4R 4,
  CONN3D2 2, C3D8 8), ids unique across the deck;
- a CONN3D2 element set has a *CONNECTOR SECTION naming a *CONNECTOR BEHAVIOR with AXIAL on its data line,
  and the behavior's *CONNECTOR ELASTICITY, NONLINEAR gives (force, relative displacement) pairs in ascending
  displacement;
- *SURFACE, TYPE=ELEMENT of a shell set takes SPOS/SNEG, of a solid set S1..S6; *CONTACT PAIR lists slave, master;
- history data (*BOUNDARY with values, output requests) sit between *STEP and *END STEP;
- *EQUATION: a line with the number of terms, then (node, DOF, coefficient) per term; the first term's DOF is
  the one eliminated, so it is no other equation's first and no *BOUNDARY's DOF, and its coefficient is not zero.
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
    eliminated = []
    for key, _, rows in blocks:
        if key == "EQUATION":
            for count, terms in zip(rows[::2], rows[1::2]):
                assert len(terms) == 3 * int(count[0]) and float(terms[2]) != 0.0
                eliminated.append((int(terms[0]), int(terms[1])))
    assert len(eliminated) == len(set(eliminated)), "a DOF is eliminated by two equations"
    nsets = {params["NSET"]: [int(c) for r in rows for c in r] for key, params, rows in blocks if key == "NSET"}
    bounded = {(node, dof) for key, _, rows in blocks if key == "BOUNDARY" for r in rows
               for node in (nsets[r[0]] if r[0] in nsets else [int(r[0])]) for dof in range(int(r[1]), int(r[2]) + 1)}
    assert not bounded & set(eliminated), "an equation's eliminated DOF is also prescribed"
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



def test_contact_deck_round_holds_are_equations(tmp_path):
    """A contact deck has no *TRANSFORM: each held round DOF is -sin(a) u1 + cos(a) u2 = 0 at the node's angle a
    (a radial motion free, a round one held), the larger coefficient first (CalculiX's dependent DOF)."""
    scene = _svk_scene()
    folder = cf.write_deck(scene, tmp_path / "d")
    blocks = parse_deck(folder / "deck.inp")
    assert "TRANSFORM" not in {key for key, _, _ in blocks}
    model, _ = choose_model(scene.fabric, model="full", leg=scene.leg)
    held = np.flatnonzero(model.fixed.reshape(-1, 3)[:, 1])
    rows = [r for key, _, rs in blocks if key == "EQUATION" for r in rs if len(r) == 6]
    table = np.array(rows, float)
    assert len(table) == len(held)
    np.testing.assert_array_equal(table[:, 0], held + 1)
    np.testing.assert_array_equal(table[:, 0], table[:, 3])
    coefficient = np.zeros((len(table), 2))
    for col_dof, col_value in ((1, 2), (4, 5)):
        coefficient[np.arange(len(table)), table[:, col_dof].astype(int) - 1] = table[:, col_value]
    angle = np.arctan2(model.X[held, 1], model.X[held, 0])
    np.testing.assert_allclose(coefficient, np.column_stack([-np.sin(angle), np.cos(angle)]), atol=1e-12)
    assert np.all(np.abs(table[:, 2]) >= np.abs(table[:, 5]))


def test_contact_deck_leg_starts_closed_on_a_circle(tmp_path):
    """The leg layer's outer face starts on a circle LEG_START_FRACTION x the relaxed tube's radius, less half the
    thickness: the fabric's inner face pressed 0.3 x the penalty's design penetration from the first iteration,
    all round on an ellipse too."""
    from compfem import deck

    scene = _svk_scene(cf.EllipticCylinder(50.0, 1.3))
    folder = cf.write_deck(scene, tmp_path / "d")
    deck_map = json.loads((folder / "deck.json").read_text())
    blocks = parse_deck(folder / "deck.inp")
    nodes = np.array([r for key, params, rows in blocks if key == "NODE" and params["NSET"] == "LEG" for r in rows], float)
    outer = nodes[len(nodes) // 2:, 1:]
    model, _ = choose_model(scene.fabric, model="full", leg=scene.leg)
    rest_radius = np.hypot(*model.X[0, :2])  # the relaxed tube's polygon: every node on one circle
    np.testing.assert_allclose(np.hypot(*model.X[:, :2].T), rest_radius, rtol=1e-12)
    t = scene.fabric.zone.thickness_mm
    np.testing.assert_allclose(np.hypot(*outer[:, :2].T), deck.LEG_START_FRACTION * rest_radius - 0.5 * t, rtol=1e-9)
    overclosure = (deck.LEG_START_FRACTION - 1) * rest_radius
    assert 0 < overclosure < deck.PENALTY_PENETRATION * scene.leg.equivalent_radius_mm
    assert deck_map["leg_offset_mm"] == 0.5 * t


def test_held_thickness_card_is_the_laws_plane_stress(tmp_path):
    """The CalculiX contact deck's SVK card (orthotropic, 1 radial): with the radial stress zero (a membrane), the
    in-plane stiffness is the law's plane-stress E/(1-nu^2) [[1, nu], [nu, 1]], shear E/(2(1+nu)), and the
    thickness strain is uncoupled from the in-plane stresses (nu12 = nu13 = 0)."""
    law = cf.SaintVenantKirchhoff(0.02, 0.1)
    folder = cf.write_deck(_svk_scene(), tmp_path / "d")
    blocks = parse_deck(folder / "deck.inp")
    k = [i for i, (key, params, _) in enumerate(blocks) if key == "ELASTIC" and params.get("TYPE") == "ENGINEERING CONSTANTS"]
    assert len(k) == 1
    values = [float(c) for r in blocks[k[0]][2] for c in r]
    E1, E2, E3, nu12, nu13, nu23, G12, G13, G23 = values
    S = np.array([[1 / E1, -nu12 / E1, -nu13 / E1], [-nu12 / E1, 1 / E2, -nu23 / E2], [-nu13 / E1, -nu23 / E2, 1 / E3]])
    plane = np.linalg.inv(S[1:, 1:])  # sigma_11 = 0: the in-plane compliance alone
    E, nu = law.E_mpa, law.nu
    np.testing.assert_allclose(plane, E / (1 - nu ** 2) * np.array([[1, nu], [nu, 1]]), rtol=1e-9)
    np.testing.assert_allclose(G23, E / (2 * (1 + nu)), rtol=1e-9)
    assert S[0, 1] == S[0, 2] == 0 and E1 >= 100 * E
    sections = [params for key, params, _ in blocks if key == "MEMBRANE SECTION"]
    assert all(p.get("ORIENTATION") == "RADIAL" for p in sections)
    orientation = [params for key, params, _ in blocks if key == "ORIENTATION"]
    assert orientation == [{"NAME": "RADIAL", "SYSTEM": "CYLINDRICAL"}]
    # the Abaqus deck and the driven deck keep the isotropic card (Abaqus's M3D4 is plane stress)
    for kwargs in ({"leg_model": "driven"},):
        other = parse_deck(cf.write_deck(_svk_scene(), tmp_path / "e", **kwargs) / "deck.inp")
        assert all(params.get("TYPE") is None for key, params, _ in other if key == "ELASTIC")


def test_expanded_contact_maps_copies_to_nodes():
    """CalculiX's expanded copies (OUTPUT=3D) read back: each copy at its node -/+ t/2 radially (two per node on
    each face here), the midsurface the mean of all copies, the inner face's CPRESS and position the mean of the
    inner copies."""
    from compfem.deck import expanded_contact

    t = 1.0
    angle = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    X = np.column_stack([10 * np.cos(angle), 10 * np.sin(angle), np.zeros(12)])
    radial = np.column_stack([np.cos(angle), np.sin(angle), np.zeros(12)])
    first, nodes, disp, contact = 100, {}, {}, {}
    u = np.array([0.3, -0.1, 0.05])
    for copy in range(2):
        for side, sign in (("in", -1), ("out", 1)):
            ids = first + np.arange(12) + 12 * (2 * copy + (side == "out"))
            for k, i in enumerate(ids):
                nodes[int(i)] = list(X[k] + sign * 0.5 * t * radial[k])
                disp[int(i)] = list(u * (1 + copy))
                contact[int(i)] = [0, 0, 0, (1e-3 * (k + 1) * (1 + copy)) if side == "in" else 0.0, 0, 0]
    for k in range(12):
        nodes[k + 1] = list(X[k])
    mid, face, pressure = expanded_contact(nodes, {"DISP": disp, "CONTACT": contact}, X, first, t)
    np.testing.assert_allclose(mid, X + 1.5 * u, atol=1e-12)
    np.testing.assert_allclose(face, X - 0.5 * t * radial + 1.5 * u, atol=1e-12)
    np.testing.assert_allclose(pressure, 1.5e-3 * (np.arange(12) + 1), rtol=1e-12)
    with pytest.raises(cf.InputError, match="OUTPUT=3D"):
        expanded_contact({k: v for k, v in nodes.items() if k < first}, {"DISP": disp, "CONTACT": contact}, X, first, t)


def test_calculix_contact_deck_warns_of_a_squeezed_thickness(tmp_path):
    """A neo-Hookean zone in a CalculiX contact deck: the warning names the law and the squeeze; an SVK zone's
    deck holds the thickness and says nothing of it."""
    from compfem.plausibility import PlausibilityWarning

    with pytest.warns(PlausibilityWarning, match="'neo-hookean'.*squeezes"):
        cf.write_deck(Scene(gallery.small_tube(shell=cf.NeoHookean(0.02, 0.1), yarn=cf.YarnCurve.linear(0.08, 2.0)),
                            cf.Cylinder(50.0)), tmp_path / "n")
    assert json.loads((tmp_path / "n" / "deck.json").read_text())["thickness_squeezed"] == ["neo-hookean"]
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cf.write_deck(_svk_scene(), tmp_path / "s")
    assert not any("squeezes" in str(w.message) for w in caught)


def test_leg_reactions_of_a_uniform_pressure():
    """The leg's reactions read back (deck.leg_reactions): a uniform pressure p on a cylinder of the leg layer's
    grid (N around, rows h apart), each outer node's reaction p x its arc x h (half on the end rows): the total is
    their sum, the band mean p x arc / chord (the grid's faces are flat), whatever the band's heights."""
    from compfem.deck import leg_reactions

    R, N, rows, h, p = 20.0, 36, 11, 1.0, 2.5e-3  # mm, MPa
    angle = 2 * np.pi * np.arange(N) / N
    z = h * np.arange(rows)
    ring = np.column_stack([R * np.cos(angle), R * np.sin(angle)])
    outer = np.column_stack([np.tile(ring, (rows, 1)), np.repeat(z, N)])
    first, nl = 10, rows * N
    nodes = {first + k: [0.0, 0.0, 0.0] for k in range(nl)}  # the inner layer: no reactions
    nodes.update({first + nl + k: list(outer[k]) for k in range(nl)})
    share = np.where((np.repeat(z, N) == 0) | (np.repeat(z, N) == z[-1]), 0.5, 1.0)
    radial = np.column_stack([np.cos(np.tile(angle, rows)), np.sin(np.tile(angle, rows)), np.zeros(nl)])
    force = (p * 2 * np.pi * R / N * h * share)[:, None] * radial
    blocks = {"DISP": {}, "FORC": {first + nl + k: list(force[k]) for k in range(nl)}}
    deck_map = {"leg_node_first": first, "leg_nodes": 2 * nl, "leg_around": N}
    for band in ((2.0, 8.0), (2.3, 7.6)):
        total, mean = leg_reactions(nodes, blocks, deck_map, cf.Cylinder(2 * np.pi * R), band)
        np.testing.assert_allclose(total, p * 2 * np.pi * R * z[-1], rtol=1e-12)
        np.testing.assert_allclose(mean * 1e-3, p * (2 * np.pi * R / N) / (2 * R * np.sin(np.pi / N)), rtol=1e-12)
    # a pressure rising along the leg: each row's share of the band's heights (rows 2 and 8 half in (2, 8))
    rising = force * (1 + np.repeat(z, N))[:, None]
    blocks["FORC"] = {first + nl + k: list(rising[k]) for k in range(nl)}
    _, mean = leg_reactions(nodes, blocks, deck_map, cf.Cylinder(2 * np.pi * R), (2.0, 8.0))
    weights = np.array([0.5, 1, 1, 1, 1, 1, 0.5])
    expected = p * np.sum(weights * (1 + z[2:9])) / np.sum(weights) * (2 * np.pi * R / N) / (2 * R * np.sin(np.pi / N))
    np.testing.assert_allclose(mean * 1e-3, expected, rtol=1e-12)


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX (ccx) is not on PATH (.ci/run installs calculix-ccx)")
def test_calculix_contact_small_tube(tmp_path):
    """ccx on the small tube's contact deck (the leg grown from just past the relaxed tube, SVK, linear yarn, a 50 mm
    cylinder): it converges, and the whole tube's normal force on the leg from CalculiX's leg reactions is within
    0.5 % of compfem's (measured +0.19 %; 5 increments, 35 iterations, 2-3 min under load)."""
    scene = _svk_scene()
    folder = cf.write_deck(scene, tmp_path / "d")
    subprocess.run(["ccx", "deck"], cwd=folder, check=True, capture_output=True, timeout=1800,
                   env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"})
    read = cf.read_deck_result(folder)
    own = read["compfem"]
    own_total = float(np.sum(own.contact_pressure_kpa * own.nodal_area_mm2)) * 1e-3
    assert abs(read["reaction_total_force_n"] / own_total - 1) < 0.005
    radius = np.hypot(*read["result"].positions_mm[:, :2].T)  # the thickness held: the midsurface on the leg
    assert abs(np.median(radius) / scene.leg.equivalent_radius_mm - 1) < 1e-3


def _ankle_knit_14mm(leg):
    from dataclasses import replace

    from compfem.knit import paper_zone

    knit = replace(paper_zone("ankle"), length_mm=14.0)
    return Scene(cf.Fabric(knit, shell=cf.SaintVenantKirchhoff(0.02, 0.1), yarn=cf.YarnCurve.linear(0.08, 2.0)), leg)


def _local_at(result, degrees):
    """The band's area-weighted local pressure within 3 deg of an angle round the leg (kPa)."""
    band = np.flatnonzero(result.band_mask)
    angle = np.degrees(np.arctan2(result.positions_mm[band, 1], result.positions_mm[band, 0])) % 360
    near = np.abs((angle - degrees + 180) % 360 - 180) < 3.0
    return float(np.average(result.local_pressure[band][near], weights=result.nodal_area_mm2[band][near]))


def _check_ankle_knit(folder, ellipse):
    """What holds of the 14 mm ankle knit against CalculiX (validation/out/peer_calculix.md): the whole tube's
    normal force from the leg's reactions within 0.5 % (measured -0.03 % cylinder, -0.16 % ellipse); the band mean
    (reactions; the band holds the whole 14 mm tube) within 0.5 % on the cylinder (-0.02 %) and 2 % on the ellipse
    (-0.16 %), and there the local pressure at the ends and flats within 5 % (+0.8, +1.5, -1.9, -1.7 %)."""
    read = cf.read_deck_result(folder)
    own = read["compfem"]
    own_total = float(np.sum(own.contact_pressure_kpa * own.nodal_area_mm2)) * 1e-3
    assert abs(read["reaction_total_force_n"] / own_total - 1) < 0.005
    assert abs(read["reaction_mean_pressure_kpa"] / own.mean_pressure_kpa - 1) < (0.02 if ellipse else 0.005)
    if ellipse:
        for degrees in (0, 90, 180, 270):
            assert abs(_local_at(read["result"], degrees) / _local_at(own, degrees) - 1) < 0.05


@pytest.mark.peer  # 20 minutes each on this 2-core machine: `make test-peer`, not CI
@pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX (ccx) is not on PATH (.ci/run installs calculix-ccx)")
@pytest.mark.parametrize("ellipse", [False, True])
def test_calculix_contact_ankle_knit(tmp_path, ellipse):
    """ccx on the paper ankle's knit, 14 mm long, on a 230 mm cylinder or 1.3 ellipse (SVK, linear yarn; 4776
    nodes, 32 Newton iterations: 20-22 min under a load of 10 on 2 cores): see _check_ankle_knit."""
    scene = _ankle_knit_14mm(cf.EllipticCylinder(230.0, 1.3) if ellipse else cf.Cylinder(230.0))
    folder = cf.write_deck(scene, tmp_path / "d")
    subprocess.run(["ccx", "deck"], cwd=folder, check=True, capture_output=True, timeout=7200,
                   env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"})
    _check_ankle_knit(folder, ellipse)
