"""Input decks of a scene for CalculiX and Abaqus, and the peer's results read back onto compfem's mesh.

`write_deck(scene, folder, format="calculix" | "abaqus")` writes `<folder>/deck.inp` and `<folder>/deck.json`
(the numbering map and what the deck carries). The deck is compfem's whole-tube model as it stands:

- fabric: one membrane element per compfem element (M3D4 by default, S4 or S4R with a shell section on
  request), node and element numbers compfem's + 1; each zone's law its own element set and section;
- inlay connectors: CalculiX SPRINGA with *SPRING, NONLINEAR; Abaqus CONN3D2 AXIAL with *CONNECTOR
  ELASTICITY, NONLINEAR; the yarn curve sampled as force against elongation (mm) per rest length, zero force
  below zero elongation (slack), continued with its end slope to 3 x its last strain (both codes hold a
  table's last force beyond it);
- the leg: its `surface_mesh()` as a one-element layer of C3D8 bricks whose every node's motion is
  prescribed (a rigid body or an analytical surface moves rigidly and cannot grow), on straight lines from a
  circle just past the relaxed tube (LEG_START_FRACTION: the contact closed all round from the first
  iteration; with it open CalculiX 2.20 did not converge) to the leg's section; frictionless and elastic, the
  end state is compfem's, whose leg grows from rest;
- frictionless surface-to-surface penalty contact of the fabric's inner face (SNEG) on the layer's outer face;
  the membrane's faces lie half its thickness off its nodes, so for compfem's default midsurface contact the
  layer lies half the knitted thickness inside the leg;
- compfem's constraints: axial DOFs held (or not: free_z), node 1's and the yarn ends' circumferential DOF held
  (yarn_ends="anchored") by *EQUATION in global axes (a driven deck: in a cylindrical *TRANSFORM);
- CalculiX's SVK membrane in a contact deck keeps its thickness (`_held_thickness_card`): CalculiX expands
  M3D4 into a brick of the 3D law, which the contact pressure would squeeze; other laws warn of it;
- output: the expanded shell's own nodes (OUTPUT=3D: CPRESS on the inner face) and the leg nodes' reactions
  (RF: the contact forces of CalculiX's equilibrium, which CPRESS only samples).

`leg="driven"` (a circular cylinder only) leaves the leg and the contact out: every fabric node's radial DOF is
prescribed from its rest radius to the leg's radius, on a straight line, and the reactions of those DOFs are the
contact forces (read back with `read_deck_result`). The connectors then sit on their own nodes, one per fabric
node at the same place, whose radial DOF is prescribed alike and whose round and axial DOFs are tied to the
fabric node's by *EQUATION: CalculiX expands M3D4/S4 into bricks and reports a reaction of a shell node without
the force of a spring on that node, so a spring's force is read at its own node. On the cylinder the state is
the contact's (the fabric lies on the leg all round). Both converge in CalculiX 2.20
(validation/out/peer_calculix.md).

Left out: compfem's linearised bending (M3D4 has none; S4 carries the shell's own), a soft leg, probes, extra
items, a leg that follows its centreline, and laws a code cannot express (refused, naming code and law).
"""

import json
import re
import math
import os
import shutil
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from .errors import InputError
from .plausibility import issue
from .graduation import StockingResult
from .hoop import uniform_state
from .reduction import choose_model
from .results import Result
from .scene import Scene
from .solvers.result import nodal_area_on_leg
from .version import __version__, provenance, provenance_label

#: said with a CalculiX contact deck of a law whose thickness the deck cannot hold (see _held_thickness_card)
SQUEEZED = ("shell law {law!r} in a CalculiX contact deck: CalculiX expands M3D4 into a brick of the 3D law, whose "
            "thickness the contact pressure squeezes (by about p/E; compfem's membrane keeps its thickness), so "
            "CalculiX's midsurface lies inside the leg and its pressure reads low (the small tube in SVK read 7 % "
            "low so); only an svk zone's card holds the thickness")

FORMATS = ("calculix", "abaqus")
ELEMENTS = ("M3D4", "S4", "S4R")
#: how the deck holds the fabric on the leg: "contact" (the growing brick leg, frictionless penalty contact) or
#: "driven" (a circular cylinder only: every fabric node's radial DOF prescribed to the leg's radius, no contact;
#: the prescribed DOFs' reactions are the contact forces)
LEG_MODELS = ("contact", "driven")
YARN_NODE_GAP = 100000  # driven decks: a yarn node's number = fabric node + leg_node_first + this - 1
DECK_FILE, MAP_FILE = "deck.inp", "deck.json"
#: penalty stiffness: the hoop balance's pressure presses the leg this fraction of its radius in
PENALTY_PENETRATION = 1e-4
#: the leg starts at this fraction of the radius where it touches the relaxed tube: a little past it, so that the
#: contact is closed from the first iteration (with the contact open CalculiX 2.20 does not converge: the fabric
#: has no radial stiffness there)
LEG_START_FRACTION = 1.0 + 0.3 * PENALTY_PENETRATION
LEG_LAYER_MM = 1.0  # radial depth of the prescribed brick layer that carries the leg's surface
LEG_MARGIN_MM = 5.0  # the leg's surface reaches this far past the fabric's edges
YARN_SAMPLES = 48  # points of the yarn curve's data range in each spring table
REST_LENGTH_RTOL = 1e-4  # connectors whose rest lengths differ by less share one force-elongation table
YARN_CONTINUED = 3.0  # the table runs to this multiple of the curve's last strain, on its end slope
#: the leg layer's modulus: every leg node's motion is prescribed, so it only adds the layer's own stretch to the
#: leg nodes' reactions (the contact force read from them): 1e-7 MPa stretched 55 % over 1 mm on a 36.6 mm radius
#: is 1.5e-6 kPa against the ankle's 2.4 kPa
LEG_YOUNG_MPA = 1e-7


# -- the scene checked for a deck ---------------------------------------------------------------------
def _law_card(law, code):
    """The material cards of a membrane law in `code`, or InputError naming the code and the law."""
    name = type(law).__name__
    if law.name == "neo-hookean":
        mu, lam = law.E_mpa / (2 * (1 + law.nu)), law.E_mpa * law.nu / ((1 + law.nu) * (1 - 2 * law.nu))
        bulk = lam + 2 * mu / 3
        return [f"*HYPERELASTIC, NEO HOOKE", f"{mu / 2:.9e}, {2 / bulk:.9e}"]
    if law.name == "svk" and code == "calculix":
        return ["*ELASTIC", f"{law.E_mpa:.9e}, {law.nu:.9e}"]  # under NLGEOM: Green-Lagrange strain, PK2 stress
    if law.name == "hencky" and code == "abaqus":
        return ["*ELASTIC", f"{law.E_mpa:.9e}, {law.nu:.9e}"]  # under NLGEOM: log (Hencky) strain
    other = {"calculix": "CalculiX's *ELASTIC under NLGEOM is St Venant-Kirchhoff (svk)",
             "abaqus": "Abaqus's *ELASTIC under NLGEOM is Hencky's log strain (hencky)"}[code]
    raise InputError(f"shell law {law.name!r} ({name}) cannot be written for {code}: {other}; "
                     "neo-hookean goes in both (*HYPERELASTIC, NEO HOOKE)")


#: CalculiX's membrane of a contact deck: the through-thickness modulus over the in-plane one (see
#: _held_thickness_card)
THICKNESS_STIFFENING = 1e3


def _held_thickness_card(law):
    """CalculiX cards of an SVK membrane whose thickness the contact pressure does not squeeze: orthotropic
    *ELASTIC (under NLGEOM still St Venant-Kirchhoff) in a cylindrical orientation (1 radial = the relaxed tube's
    thickness, 2 round, 3 axial): in-plane E and nu as the law's, the radial modulus THICKNESS_STIFFENING x E and
    uncoupled (nu12 = nu13 = 0), so the in-plane plane-stress response is the law's. CalculiX expands M3D4 into a
    brick of the 3D law, which the contact pressure compresses through its thickness (p/E: 17 % for the small
    tube at 3.4 kPa on E 20 kPa, its midsurface 0.08 mm inside the leg, the band mean 7 % low); compfem's membrane
    keeps its thickness."""
    E, nu = law.E_mpa, law.nu
    G = E / (2 * (1 + nu))
    E1 = THICKNESS_STIFFENING * E
    return ["*ELASTIC, TYPE=ENGINEERING CONSTANTS",
            f"{E1:.9e}, {E:.9e}, {E:.9e}, 0.0, 0.0, {nu:.9e}, {G:.9e}, {G:.9e}", f"{G:.9e}"]


def check_scene(scene, format):
    """InputError unless `scene` can be written as a `format` deck (a rigid leg, laws the code has)."""
    if format not in FORMATS:
        raise InputError(f"deck format must be one of {FORMATS}, got {format!r}")
    if not isinstance(scene, Scene):
        raise InputError(f"write_deck takes a compfem.scene.Scene, got {type(scene).__name__}")
    leg = scene.leg
    if leg is None:
        raise InputError("the deck needs a leg: [leg] in the scene or a Scene(fabric, leg)")
    if leg.procedure != "rigid" or getattr(leg, "footprint", None) is not None:
        raise InputError(f"the leg ({type(leg).__name__}, procedure {leg.procedure!r}) is not a rigid surface: a deck "
                         "carries a rigid leg only (no tissue, no probe)")
    if leg.centreline(np.zeros(1)) is not None:
        raise InputError("a leg that follows its centreline (centreline = true) has no deck: give the straight axis")
    if scene.items:
        raise InputError("the scene's [[item]] tables have no deck form: drop them for a deck")
    fabric = scene.fabric
    for _, law, _, mask in fabric.material_groups(fabric.mesh.element_courses):
        if not np.any(mask):
            continue
        if not law.kernel_code:
            raise InputError(f"shell law {law.name!r} ({type(law).__name__}) is written in numpy only: neither CalculiX "
                             "nor Abaqus has it (hencky for abaqus, svk for calculix, neo-hookean for both)")
        _law_card(law, format)


# -- the deck ---------------------------------------------------------------------------------------
def _rows(fmt, *columns):
    """Text of a table: one line per row of the columns (numpy only, no per-row Python)."""
    table = np.column_stack(columns)
    if not len(table):
        return ""
    ints = [k for k, spec in enumerate(re.findall(r"%[-+ 0-9.]*([a-z])", fmt)) if spec == "d"]
    values = table.astype(object)
    values[:, ints] = table[:, ints].astype(np.int64)
    return ((fmt + "\n") * len(table)) % tuple(values.ravel().tolist())  # one formatting pass, no loop per row


def _ints(values, per_line=16):
    """Integers, per_line to a line, comma separated (set definitions)."""
    values = np.asarray(values, int).ravel()
    lines = [", ".join(map(str, values[k:k + per_line])) for k in range(0, len(values), per_line)]
    return "\n".join(lines) + ("\n" if lines else "")


def _leg_grid(leg, heights_mm, around, offset_mm):
    """(outer, inner, surface) points (rows * around, 3) of `leg`: its surface, offset by -offset_mm along its
    normal (outer) and by a further LEG_LAYER_MM (inner)."""
    points, _ = leg.surface_mesh(heights_mm, points_around=around, frame="leg")
    points = points.reshape(len(heights_mm), around + 1, 3)[:, :around].reshape(-1, 3)  # the seam column once
    normal = leg.gap_gradient(points)
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    outer = points - offset_mm * normal
    return outer, outer - LEG_LAYER_MM * normal, points


def _start_grid(surface, X, offset_mm):
    """(outer, inner) start points of the leg layer: each of the leg's `surface` points moved radially (about the
    z axis) onto a circle of LEG_START_FRACTION x the relaxed tube's radius at its height (the rest positions X),
    less offset_mm (outer) and a further LEG_LAYER_MM (inner): the contact closed all round from the start, on
    a non-circular leg too (the leg's nodes then go on straight lines from the circle to the leg's section;
    frictionless and elastic, the end state is the path's end, as compfem's wrap from rest)."""
    order = np.argsort(X[:, 2], kind="stable")
    rest_radius = np.interp(surface[:, 2], X[order, 2], np.hypot(X[order, 0], X[order, 1]))
    radial = np.zeros_like(surface)
    radial[:, :2] = surface[:, :2] / np.hypot(surface[:, 0], surface[:, 1])[:, None]
    outer = radial * (LEG_START_FRACTION * rest_radius - offset_mm)[:, None]
    outer[:, 2] = surface[:, 2]
    return outer, outer - LEG_LAYER_MM * radial


def _penalty_mpa_per_mm(scene, model):
    """Contact penalty (MPa/mm): the hoop balance's pressure presses PENALTY_PENETRATION of the radius in."""
    fabric, leg = scene.fabric, scene.leg
    parts = [(fabric, leg.perimeter_mm)] if fabric.zone.uniform else [
        (fabric.zone_fabric(k), leg.girth_mm(0.5 * (z.start_height_mm + z.end_height_mm)))
        for k, z in enumerate(fabric.zones)]
    pressures = [uniform_state(part, perimeter, extrapolate="linear").pressure_kpa for part, perimeter in parts]
    pressure_mpa = max(max(pressures), 0.1) * 1e-3
    return pressure_mpa / (PENALTY_PENETRATION * leg.equivalent_radius_mm)


def _spring_tables(model):
    """[(connector indices, elongation mm (k,), force N (k,))]: one table per zone's curve and rest length."""
    tables = []
    for yarn, index in model._yarn_groups:
        lengths = model.rest_length[index]
        # rest lengths within REST_LENGTH_RTOL of each other share a table (a stocking's vary course by course)
        keys, inverse = np.unique(np.round(np.log(lengths) / REST_LENGTH_RTOL), return_inverse=True)
        strain_data = np.linspace(0.0, yarn.max_strain, YARN_SAMPLES + 1)
        strain = np.concatenate([[-0.5], strain_data, [YARN_CONTINUED * yarn.max_strain]])
        force = yarn.force_and_stiffness(strain, extrapolate="linear")[0]
        for k in range(len(keys)):
            members = index[inverse == k]
            tables.append((members, strain * float(np.mean(model.rest_length[members])), force))
    return tables


def _round_equations(points, ids):
    """*EQUATION cards holding the nodes `ids` (at `points`, mm) round the z axis: -sin(a) u1 + cos(a) u2 = 0 in
    global axes (a contact deck has no *TRANSFORM: CalculiX turns a transformed shell node's DOFs into MPCs,
    which made the contact decks slow); the larger coefficient's DOF first (the dependent one)."""
    if not len(ids):
        return ""
    a = np.arctan2(points[:, 1], points[:, 0])
    c1, c2 = -np.sin(a), np.cos(a)
    first_x = np.abs(c1) >= np.abs(c2)
    d1, d2 = np.where(first_x, 1, 2), np.where(first_x, 2, 1)
    k1, k2 = np.where(first_x, c1, c2), np.where(first_x, c2, c1)
    return "*EQUATION\n" + _rows("2\n%d, %d, %.12e, %d, %d, %.12e", ids, d1, k1, ids, d2, k2)


def _write_contact(w, format, penalty):
    """The leg's material and the contact cards: the fabric's inner face (slave) on the leg layer's outer face
    (master), frictionless penalty."""
    w(f"*MATERIAL, NAME=LEG\n*ELASTIC\n{LEG_YOUNG_MPA:.3e}, 0.0\n*SOLID SECTION, ELSET=LEG, MATERIAL=LEG\n")
    w("*SURFACE, NAME=FABRIC_INNER, TYPE=ELEMENT\nFABRIC_ELEMENTS, SNEG\n")
    w("*SURFACE, NAME=LEG_OUTER, TYPE=ELEMENT\nLEG, S2\n")
    w("*SURFACE INTERACTION, NAME=FRICTIONLESS\n")
    if format == "calculix":
        w(f"*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR\n{penalty:.6e}, 1.0e-9\n")
    else:
        w("*SURFACE BEHAVIOR, PENALTY\n*FRICTION\n0.0\n")
    w("*CONTACT PAIR, INTERACTION=FRICTIONLESS, TYPE=SURFACE TO SURFACE\nFABRIC_INNER, LEG_OUTER\n")


def build_deck(scene, format="calculix", *, element="M3D4", leg_model="contact"):
    """(deck text, map dict) of `scene` for `format` (see the module doc); InputError for a scene without one."""
    check_scene(scene, format)
    if element not in ELEMENTS:
        raise InputError(f"element must be one of {ELEMENTS}, got {element!r}")
    if leg_model not in LEG_MODELS:
        raise InputError(f"leg_model must be one of {LEG_MODELS}, got {leg_model!r}")
    if leg_model == "driven":
        from .legs import Cylinder

        if type(scene.leg) is not Cylinder or scene.axial_stretch != 1.0 or scene.free_z:
            raise InputError(f"leg_model='driven' takes a circular Cylinder leg with the axial DOFs held (free_z false, "
                             f"axial_stretch 1); got {type(scene.leg).__name__}, free_z {scene.free_z}, axial_stretch "
                             f"{scene.axial_stretch:g}: use leg_model='contact'")
    fabric, leg = scene.fabric, scene.leg
    model, _ = choose_model(fabric, free_z=scene.free_z, model="full", leg=leg, axial_stretch=scene.axial_stretch)
    mesh = model.mesh
    n, ne, nc = mesh.n_nodes, mesh.n_elements, len(model.connectors)
    thickness = fabric.zone.thickness_mm
    # the fabric's face lies t/2 inside its nodes: for midsurface contact the deck's leg lies t/2 inside the leg
    offset = 0.5 * thickness if scene.contact_surface == "midsurface" else 0.0
    radius_final = leg.equivalent_radius_mm
    X = model.X
    z_low, z_high = X[:, 2].min() - LEG_MARGIN_MM, X[:, 2].max() + LEG_MARGIN_MM
    rows = max(2, int(math.ceil((z_high - z_low) / float(np.mean(mesh.node_height_mm))))) + 1
    heights = np.linspace(z_low, z_high, rows)
    around = mesh.columns
    outer1, inner1, surface = _leg_grid(leg, heights, around, offset)
    outer0, inner0 = _start_grid(surface, X, offset)
    radius_start = float(np.mean(np.hypot(outer0[:, 0], outer0[:, 1]))) + offset
    leg_points = np.vstack([inner0, outer0])
    leg_motion = np.vstack([inner1 - inner0, outer1 - outer0])
    nl = len(outer0)
    leg_node0 = n + 1
    leg_ids = leg_node0 + np.arange(2 * nl)
    i, j = (a.ravel() for a in np.meshgrid(np.arange(around), np.arange(rows - 1), indexing="xy"))
    quad = np.column_stack([j * around + i, j * around + (i + 1) % around, (j + 1) * around + (i + 1) % around,
                            (j + 1) * around + i])
    bricks = np.column_stack([quad, quad + nl]) + leg_node0  # 1-4 inner, 5-8 outer: face S2 is the outer face
    spring0, brick0 = ne + 1, ne + nc + 1
    brick_ids = brick0 + np.arange(len(bricks))
    penalty = _penalty_mpa_per_mm(scene, model)
    fixed = model.fixed.reshape(-1, 3)
    driven = leg_model == "driven"
    yarn_nodes = np.unique(model.connectors) if driven and nc else np.zeros(0, int)  # compfem node numbers
    yarn0 = n + 1  # driven: the yarn node of fabric node k (1-based) is yarn0 + k - 1
    radial = radius_final - np.hypot(X[:, 0], X[:, 1])  # driven: each node's prescribed radial displacement
    code = {"calculix": "CalculiX", "abaqus": "Abaqus"}[format]

    out = []
    w = out.append
    scene_line = json.dumps(scene.tables(), sort_keys=True, default=str)
    w(f"** compfem {__version__} {code} deck, written {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
    w(f"** provenance: {provenance_label()}\n")
    w(f"** scene: {scene_line[:2000]}\n")
    w(f"** options: element={element} contact_surface={scene.contact_surface} free_z={scene.free_z} "
      f"axial_stretch={scene.axial_stretch:g} penalty_mpa_per_mm={penalty:.6g}\n")
    w(f"** numbering: fabric node = compfem node + 1 (1..{n}); fabric element = compfem element + 1 (1..{ne}); "
      f"connector = {spring0} + compfem connector ({spring0}..{spring0 + nc - 1})"
      + ("\n" if driven else f"; leg nodes {leg_node0}.., leg bricks {brick0}..\n"))
    if driven:
        w(f"** leg_model=driven: no leg, no contact; every fabric node's radial DOF prescribed to radius "
          f"{radius_final:.6g} mm, its reaction the contact force; connectors on their own nodes {yarn0}.. (fabric "
          f"node + {yarn0 - 1}), radial DOF prescribed alike, round and axial DOFs tied to the fabric node's\n")
    else:
        w(f"** units: mm, N, MPa; the leg grows from equivalent radius {radius_start:.6g} to {radius_final:.6g} mm\n")
    w("*HEADING\n")
    w(f"compfem {__version__} deck of {type(fabric).__name__} on {type(leg).__name__} ({format})\n")
    w("*NODE, NSET=FABRIC\n")
    w(_rows("%d, %.9e, %.9e, %.9e", np.arange(1, n + 1), X))
    if driven:
        w("*NODE, NSET=YARN_NODES\n")
        w(_rows("%d, %.9e, %.9e, %.9e", yarn0 + yarn_nodes, X[yarn_nodes]))
    else:
        w("*NODE, NSET=LEG\n")
        w(_rows("%d, %.9e, %.9e, %.9e", leg_ids, leg_points))
    element_groups = []
    for g, (law, index) in enumerate(model._law_groups):
        name = f"SHELL{g + 1}"
        element_groups.append((name, law, index))
        w(f"*ELEMENT, TYPE={element}, ELSET={name}\n")
        w(_rows("%d, %d, %d, %d, %d", index + 1, model.cells[index] + 1))
    w("*ELSET, ELSET=FABRIC_ELEMENTS\n" + "".join(f"{name}\n" for name, _, _ in element_groups))
    tables = _spring_tables(model)
    for k, (index, _, _) in enumerate(tables):
        w(f"*ELEMENT, TYPE={'SPRINGA' if format == 'calculix' else 'CONN3D2'}, ELSET=YARN{k + 1}\n")
        w(_rows("%d, %d, %d", spring0 + index, model.connectors[index] + (yarn0 if driven else 1)))
    if not driven:
        w("*ELEMENT, TYPE=C3D8, ELSET=LEG\n")
        w(_rows("%d, %d, %d, %d, %d, %d, %d, %d, %d", brick_ids, bricks))
    for g, (name, law, index) in enumerate(element_groups):
        held = format == "calculix" and not driven and law.name == "svk"
        card = _held_thickness_card(law) if held else _law_card(law, format)
        w(f"*MATERIAL, NAME=KNIT{g + 1}\n" + "\n".join(card) + "\n")
        section = "*MEMBRANE SECTION" if element == "M3D4" else "*SHELL SECTION"
        w(f"{section}, ELSET={name}, MATERIAL=KNIT{g + 1}" + (", ORIENTATION=RADIAL" if held else "")
          + f"\n{law.thickness_mm:.9e}\n")
    if any(format == "calculix" and not driven and law.name == "svk" for _, law, _ in element_groups):
        w("*ORIENTATION, NAME=RADIAL, SYSTEM=CYLINDRICAL\n0.0, 0.0, 0.0, 0.0, 0.0, 1.0\n")
    for k, (index, elongation, force) in enumerate(tables):
        if format == "calculix":
            w(f"*SPRING, ELSET=YARN{k + 1}, NONLINEAR\n\n")  # the blank line: a SPRINGA has no DOF line
        else:
            w(f"*CONNECTOR SECTION, ELSET=YARN{k + 1}, BEHAVIOR=YARN{k + 1}\nAXIAL\n")
            w(f"*CONNECTOR BEHAVIOR, NAME=YARN{k + 1}\n*CONNECTOR ELASTICITY, COMPONENT=1, NONLINEAR\n")
        w(_rows("%.9e, %.9e", force, elongation))  # force, elongation (mm): reals, with a decimal point
    if not driven:
        _write_contact(w, format, penalty)
    axial = np.flatnonzero(fixed[:, 2]) + 1
    round_ = np.flatnonzero(fixed[:, 1]) + 1
    if driven:
        # compfem's constraints, in cylindrical coordinates about the leg axis (1 radial, 2 round, 3 axial)
        w("*TRANSFORM, NSET=FABRIC, TYPE=C\n0.0, 0.0, 0.0, 0.0, 0.0, 1.0\n")
    if len(yarn_nodes):
        w("*TRANSFORM, NSET=YARN_NODES, TYPE=C\n0.0, 0.0, 0.0, 0.0, 0.0, 1.0\n")
        # a yarn node's round and axial DOFs are its fabric node's (the yarn node dependent, listed first)
        pairs = np.repeat(yarn_nodes, 2)
        dofs = np.tile([2, 3], len(yarn_nodes))
        w("*EQUATION\n" + _rows("2\n%d, %d, 1.0, %d, %d, -1.0", yarn0 + pairs, dofs, pairs + 1, dofs))
    w("*NSET, NSET=HELD_AXIAL\n" + _ints(axial))
    w("*NSET, NSET=HELD_ROUND\n" + _ints(round_))
    if driven:
        w("*BOUNDARY\nHELD_ROUND, 2, 2, 0.0\n")
    else:
        w(_round_equations(X[round_ - 1], round_) + "*BOUNDARY\n")
    if scene.axial_stretch == 1.0:
        w("HELD_AXIAL, 3, 3, 0.0\n")
    w("*STEP, NLGEOM, INC=100000\n*STATIC\n" + ("0.1, 1.0, 1.0e-5, 0.25" if driven else "0.2, 1.0, 1.0e-5, 0.25")
      + "\n*BOUNDARY\n")
    if scene.axial_stretch != 1.0:  # the held axial DOFs ramped to their stretched heights, with the leg
        dz = (scene.axial_stretch - 1.0) * (X[axial - 1, 2] - model.height_offset_mm)
        w(_rows("%d, 3, 3, %.9e", axial, dz))
    if driven:
        w(_rows("%d, 1, 1, %.9e", np.arange(1, n + 1), radial))
        w(_rows("%d, 1, 1, %.9e", yarn0 + yarn_nodes, radial[yarn_nodes]))
    else:
        for dof in range(3):
            w(_rows(f"%d, {dof + 1}, {dof + 1}, %.9e", leg_ids, leg_motion[:, dof]))
    if driven and format == "calculix":
        # reactions: of the fabric nodes (the shells' forces) and of the yarn nodes (the springs'), global axes
        w("*NODE FILE\nU, RF\n*EL FILE\nS\n*NODE PRINT, NSET=FABRIC, TOTALS=ONLY\nRF\n")
    elif driven:
        w("*OUTPUT, FIELD\n*NODE OUTPUT\nU, RF\n*ELEMENT OUTPUT\nS\n")
    elif format == "calculix":
        # OUTPUT=3D: the expanded shell's own nodes (a 2D .frd averages a node's inner and outer face's CPRESS)
        w("*NODE FILE, OUTPUT=3D\nU, RF\n*CONTACT FILE\nCDIS, CSTR\n")
        w("*CONTACT PRINT, SLAVE=FABRIC_INNER, MASTER=LEG_OUTER, TOTALS=ONLY\nCF\n")
    else:
        w("*OUTPUT, FIELD\n*NODE OUTPUT\nU, RF\n*CONTACT OUTPUT\nCPRESS, CNORMF, COPEN\n*ELEMENT OUTPUT\nS\n")
    w("*END STEP\n")
    deck_map = {
        "compfem_version": __version__, "provenance": provenance(), "format": format, "element": element, "scene": scene.tables(),
        "leg_model": leg_model, "yarn_node_first": int(yarn0) if driven else None,
        "yarn_nodes": int(len(yarn_nodes)),
        "nodes": n, "elements": ne, "connectors": nc, "leg_nodes": 0 if driven else int(2 * nl),
        "leg_bricks": 0 if driven else int(len(bricks)), "contact_faces": 0 if driven else ne,
        "leg_faces": 0 if driven else int(len(bricks)), "leg_around": int(around), "leg_node_first": None if driven else int(leg_node0),
        "connector_first": int(spring0), "leg_brick_first": int(brick0), "penalty_mpa_per_mm": penalty,
        "leg_radius_start_mm": radius_start, "leg_radius_final_mm": radius_final, "leg_offset_mm": offset,
        "spring_tables": len(tables), "written": time.strftime("%Y-%m-%d %H:%M:%S"),
        "thickness_squeezed": sorted({law.name for _, law, _ in element_groups
                                      if format == "calculix" and not driven and law.name != "svk"}),
    }
    return "".join(out), deck_map


def write_deck(scene, folder, format="calculix", *, element="M3D4", leg_model="contact", overwrite=False):
    """Write a scene as an input deck for CalculiX or Abaqus, to cross-check compfem with another code.

    The folder gets deck.inp and deck.json (the map back onto compfem's mesh, read by
    `read_deck_result`). Nothing is written for a scene a code cannot take, or if writing fails (a
    temporary folder is renamed into place).

    Parameters
    ----------
    scene : Scene
        The scene: a rigid leg, and shell laws the code has (svk or neo-hookean for CalculiX, hencky
        or neo-hookean for Abaqus).
    folder : str or path-like
        The folder to create (its parent must exist).
    format : str, optional
        "calculix" (default) or "abaqus".
    element : str, optional
        The fabric's element: "M3D4" (membrane, default), "S4" or "S4R".
    leg_model : str, optional
        "contact" (the leg grown inside the tube, frictionless penalty contact; not yet converged in
        CalculiX 2.20) or "driven" (a circular cylinder only: every fabric node's radial DOF prescribed
        from its rest radius to the leg's, its reactions the contact forces; the deck checked against
        CalculiX).
    overwrite : bool, optional
        Replace an existing folder.

    Returns
    -------
    pathlib.Path
        The folder.

    Raises
    ------
    InputError
        An existing folder without overwrite, a missing parent, an unknown format, element or leg
        model, or a scene the code cannot take (a soft leg, a probe, a centreline, items, a law it
        has not).

    See Also
    --------
    read_deck_result : Read the peer's results back and compare.

    Examples
    --------
    >>> import compfem as cf
    >>> import pathlib, tempfile
    >>> fabric = cf.Fabric.paper("ankle", shell=cf.SaintVenantKirchhoff(E_mpa=0.02, nu=0.1))
    >>> scene = cf.Scene(fabric, cf.Cylinder(perimeter_mm=230))
    >>> folder = cf.write_deck(scene, pathlib.Path(tempfile.mkdtemp()) / "ankle", leg_model="driven")
    >>> sorted(path.name for path in folder.iterdir())
    ['deck.inp', 'deck.json']
    """
    folder = Path(folder)
    if folder.exists() and not overwrite:
        raise InputError(f"deck folder {folder} exists: choose another or pass overwrite=True (--overwrite)")
    if not folder.parent.is_dir():
        raise InputError(f"deck folder {folder}: its parent folder does not exist")
    text, deck_map = build_deck(scene, format, element=element, leg_model=leg_model)
    tmp = Path(tempfile.mkdtemp(dir=folder.parent, prefix=f".{folder.name}."))
    try:
        (tmp / DECK_FILE).write_text(text)
        (tmp / MAP_FILE).write_text(json.dumps(deck_map, indent=1, default=str))
        os.chmod(tmp, 0o755)
        if folder.exists():
            shutil.rmtree(folder)
        tmp.replace(folder)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if leg_model == "contact" and format == "calculix":
        issue([SQUEEZED.format(law=name) for name in deck_map["thickness_squeezed"]])
    return folder


# -- reading decks (the tests' check of what is written) ----------------------------------------------
def parse_deck(path):
    """[(keyword, {parameter: value}, [data rows as lists of strings])] of an input deck, comments dropped."""
    blocks = []
    for line in Path(path).read_text().splitlines():
        if line.startswith("**"):
            continue
        if line.startswith("*"):
            head, *params = [p.strip() for p in line[1:].split(",")]
            blocks.append((head.upper(), {p.split("=")[0].upper(): (p.split("=")[1] if "=" in p else True)
                                          for p in params if p}, []))
        elif line.strip() and blocks:
            blocks[-1][2].append([c.strip() for c in line.split(",") if c.strip()])
    return blocks


def deck_counts(path):
    """{nodes, fabric_nodes, leg_nodes, elements by type, connectors, contact_faces, leg_faces} of a parsed deck."""
    blocks = parse_deck(path)
    nsets, elsets, types = {}, {}, {}
    for key, params, rows in blocks:
        if key == "NODE":
            nsets.setdefault(params.get("NSET"), []).extend(int(r[0]) for r in rows)
        elif key == "ELEMENT":
            ids = [int(r[0]) for r in rows]
            elsets.setdefault(params["ELSET"], []).extend(ids)
            types[params["TYPE"]] = types.get(params["TYPE"], 0) + len(ids)
        elif key == "ELSET":
            elsets[params["ELSET"]] = [e for r in rows for name in r for e in elsets.get(name, [])]
    surfaces = {params["NAME"]: sum(len(elsets.get(r[0], [])) for r in rows)
                for key, params, rows in blocks if key == "SURFACE"}
    return {"nodes": sum(len(v) for v in nsets.values()), "fabric_nodes": len(nsets.get("FABRIC", [])),
            "leg_nodes": len(nsets.get("LEG", [])), "elements": types,
            "connectors": types.get("SPRINGA", 0) + types.get("CONN3D2", 0),
            "contact_faces": surfaces.get("FABRIC_INNER", 0), "leg_faces": surfaces.get("LEG_OUTER", 0),
            "keywords": sorted({key for key, _, _ in blocks})}


# -- the peer's results -------------------------------------------------------------------------------
def read_frd(path):
    """(node coordinates {id: (3,)}, the last block of each result name {name: {id: values}}) of a CalculiX .frd."""
    nodes, last, current, mode = {}, {}, None, None
    with open(path) as fh:
        for line in fh:
            if line.startswith("    2C"):
                mode = "nodes"
            elif line.startswith(" -4"):
                current, mode = {}, "results"
                last[line[5:13].strip()] = current
            elif line.startswith(" -3"):
                mode = None
            elif line.startswith(" -1") and mode is not None:
                text = line[13:].rstrip("\n")
                values = [float(text[12 * k:12 * k + 12]) for k in range(len(text) // 12)]
                if mode == "nodes":
                    nodes[int(line[3:13])] = values[:3]
                else:
                    current[int(line[3:13])] = values
    return nodes, last


def _table(block, n, width):
    """Values of nodes 1..n of a result block as an (n, width) array (0 where a node has none)."""
    out = np.zeros((n, width))
    ids = np.array([k for k in block if k <= n], int)
    if len(ids):
        out[ids - 1] = np.array([block[k][:width] for k in ids])
    return out


def expanded_contact(nodes, blocks, X, first_expanded, thickness_mm):
    """CalculiX's expanded shell nodes (OUTPUT=3D) read back onto the fabric's nodes: (midsurface positions (n, 3),
    inner-face positions (n, 3), inner-face contact pressure CPRESS (n,) MPa), each the mean over the node's copies.

    CalculiX expands a membrane node into a copy on each face for every normal its elements give it; a copy's
    rest position is its node's -/+ half the thickness along that normal. A copy is matched to its node by the
    nearest rest position moved half the thickness back, out (an inner copy) or in (an outer copy), radially
    about the z axis."""
    from scipy.spatial import cKDTree

    ids = np.array([k for k in nodes if k >= first_expanded], int)
    if not len(ids):
        raise InputError("the .frd has no expanded shell nodes: the deck's *NODE FILE must say OUTPUT=3D")
    rest = np.array([nodes[k] for k in ids])
    radial = np.zeros_like(rest)
    radial[:, :2] = rest[:, :2] / np.hypot(rest[:, 0], rest[:, 1])[:, None]
    tree = cKDTree(X)
    d_in, near_in = tree.query(rest + 0.5 * thickness_mm * radial)
    d_out, near_out = tree.query(rest - 0.5 * thickness_mm * radial)
    inner = d_in <= d_out
    node = np.where(inner, near_in, near_out)
    n = len(X)
    disp = np.array([blocks["DISP"].get(k, [0.0, 0.0, 0.0])[:3] for k in ids])
    pressure = np.array([blocks["CONTACT"].get(k, [0.0] * 4)[3] for k in ids])
    x = rest + disp

    def mean(values, where):
        count = np.bincount(node[where], minlength=n)
        if values.ndim == 1:
            total = np.bincount(node[where], values[where], minlength=n)
        else:
            total = np.column_stack([np.bincount(node[where], values[where, k], minlength=n)
                                     for k in range(values.shape[1])])
        if np.any(count == 0):
            raise InputError(f"{int(np.sum(count == 0))} fabric nodes have no expanded copy in the .frd")
        return total / (count if values.ndim == 1 else count[:, None])

    everywhere = np.ones(len(ids), bool)
    return mean(x, everywhere), mean(x, inner), mean(pressure, inner)


def _band_heights(mesh, x, band):
    """(low, high) mm: the band's first and last node height in each element column (the ends of compfem's
    trapezoid rule along it), averaged over the columns (a helical mesh's columns start at different heights)."""
    nodes = np.flatnonzero(band)
    column = (mesh.node_columns % mesh.columns)[nodes]
    z = x[nodes, 2]
    count = np.bincount(column, minlength=mesh.columns) > 0
    low = np.full(mesh.columns, np.inf)
    high = np.full(mesh.columns, -np.inf)
    np.minimum.at(low, column, z)
    np.maximum.at(high, column, z)
    return float(np.mean(low[count])), float(np.mean(high[count]))


def leg_reactions(nodes, blocks, deck_map, leg, band_z_mm):
    """(total normal force on the leg, N; band mean pressure, kPa) from the reactions of the leg layer's outer nodes
    (all prescribed: their reactions are the contact forces of CalculiX's equilibrium, which its CPRESS output only
    samples). The band mean: the normal reactions over the outer face's area of the leg's rows, each row weighted
    by the share of its height interval (half the spacing either side) within the band's heights band_z_mm
    (low, high): the force per height integrated over the band, of an axially uniform state's leg (cylinder,
    ellipse), not of a tapered one."""
    first, nl = deck_map["leg_node_first"], deck_map["leg_nodes"] // 2
    around = deck_map["leg_around"]
    ids = first + nl + np.arange(nl)
    P = np.array([nodes[k] for k in ids]) + np.array([blocks["DISP"].get(k, [0.0] * 3)[:3] for k in ids])
    F = np.array([blocks["FORC"].get(k, [0.0] * 3)[:3] for k in ids])
    normal = leg.gap_gradient(P)
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    normal_force = np.sum(F * normal, axis=1)
    rows = nl // around
    i, j = (a.ravel() for a in np.meshgrid(np.arange(around), np.arange(rows - 1), indexing="xy"))
    quad = np.column_stack([j * around + i, j * around + (i + 1) % around, (j + 1) * around + (i + 1) % around,
                            (j + 1) * around + i])
    a, b, c, d = (P[quad[:, k]] for k in range(4))
    quad_area = 0.5 * np.linalg.norm(np.cross(c - a, d - b), axis=1)
    area = np.bincount(quad.ravel(), np.repeat(quad_area / 4, 4), minlength=nl)
    row_z = P[:, 2].reshape(rows, around).mean(axis=1)
    spacing = float(np.mean(np.diff(row_z)))
    low, high = band_z_mm
    share = np.clip((np.minimum(row_z + spacing / 2, high) - np.maximum(row_z - spacing / 2, low)) / spacing, 0, 1)
    weight = np.repeat(share, around)
    mean = float(np.sum(weight * normal_force) / np.sum(weight * area) * 1e3) if np.any(weight > 0) else None
    return float(np.sum(normal_force)), mean


def read_deck_result(folder, *, compare=True):
    """Read a peer code's results in a deck's folder onto compfem's mesh, and compare.

    CalculiX: deck.frd, after ``ccx deck`` in the folder.

    Parameters
    ----------
    folder : str or path-like
        A folder written by `write_deck`, with the peer's results.
    compare : bool, optional
        Also solve the scene with compfem and give the differences.

    Returns
    -------
    dict
        ``mean_pressure_kpa`` (kPa: the band mean as `solve` defines it, from the peer's contact pressure
        and positions; a driven deck's from the radial reactions of its prescribed DOFs over each node's
        area on the leg; a contact deck's from CPRESS on the fabric's inner face), ``band_min_pressure_kpa``,
        ``band_max_pressure_kpa``; a contact deck also ``reaction_total_force_n`` (N) and
        ``reaction_mean_pressure_kpa`` (kPa: the leg's reactions, see `leg_reactions`; the band mean on a
        cylinder or ellipse only, or the whole tube's force over the band's area where the band holds every
        node); the peer's Result
        (``result``); with compare, compfem's own Result (``compfem``), ``compfem_mean_pressure_kpa``,
        the nodal difference peer - compfem (``difference_kpa``, kPa) and ``mean_difference_percent``.

    Raises
    ------
    InputError
        No readable deck.json, no deck.frd or no results in it, or meshes that differ.
    """
    folder = Path(folder)
    try:
        deck_map = json.loads((folder / MAP_FILE).read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{folder}: no readable {MAP_FILE} (a folder written by compfem deck): {exc}") from None
    frd = folder / "deck.frd"
    if deck_map.get("format") != "calculix" or not frd.is_file():
        raise InputError(f"{folder}: no CalculiX results (deck.frd); run `ccx deck` in the folder first")
    from .legs import Cylinder, EllipticCylinder
    from .scene import build_scene

    scene = build_scene(deck_map["scene"])
    fabric, leg = scene.fabric, scene.leg
    model, _ = choose_model(fabric, free_z=scene.free_z, model="full", leg=leg, axial_stretch=scene.axial_stretch)
    n = deck_map["nodes"]
    nodes, blocks = read_frd(frd)
    driven = deck_map.get("leg_model", "contact") == "driven"
    needed = ("DISP", "FORC") if driven else ("DISP", "CONTACT")
    if any(name not in blocks for name in needed):
        raise InputError(f"{frd}: no {' and '.join(needed)} results (did ccx finish? see deck.sta)")
    X = np.asarray(model.X, float)  # the deck's rest positions (a 3D .frd leaves some shell nodes out)
    if driven:
        x = X + _table(blocks["DISP"], n, 3)
        area = nodal_area_on_leg(model, leg, x)
    else:
        # the pressure on the fabric's inner face, as a force on the leg per compfem's area there
        x, face, face_pressure = expanded_contact(nodes, blocks, X, deck_map["leg_node_first"] + deck_map["leg_nodes"],
                                                 fabric.zone.thickness_mm)
        area = nodal_area_on_leg(model, leg, x)
        force_n = face_pressure * model.current_nodal_area(face)
    if driven:
        # the contact force of a node: the radial reaction of its prescribed DOF plus its yarn node's (the springs')
        force = _table(blocks["FORC"], n, 3)
        if deck_map.get("yarn_node_first"):
            yarn = {k - deck_map["yarn_node_first"] + 1: v for k, v in blocks["FORC"].items()
                    if k >= deck_map["yarn_node_first"]}
            force += _table(yarn, n, 3)
        outward = x[:, :2] / np.hypot(x[:, 0], x[:, 1])[:, None]
        normal_n = np.maximum(np.sum(force[:, :2] * outward, axis=1), 0.0)
        pressure_kpa = np.divide(normal_n, area, out=np.zeros(n), where=area > 0) * 1e3
    else:
        pressure_kpa = np.divide(np.maximum(force_n, 0.0), area, out=np.zeros(n), where=area > 0) * 1e3
    strain = model.connector_state(x)[0] if model.has_yarn else np.zeros(0)
    result_type = Result if fabric.zone.uniform else StockingResult
    peer = result_type(fabric=fabric, leg=leg, positions_mm=x, contact_pressure_kpa=pressure_kpa, nodal_area_mm2=area,
                  yarn_force_n=model.connector_forces(x), yarn_strain=strain, element_fields=model.membrane_fields(x),
                  laplace=uniform_state(fabric, leg.perimeter_mm, extrapolate="linear") if fabric.zone.uniform else None,
                  converged=True, extrapolated=False,
                  report={"model": {"kind": "full", "reason": f"read from {frd}"}, "peer": deck_map})
    if not fabric.zone.uniform:
        peer.point_heights_mm = dict(scene.points_mm) or None
    total, reaction = ((None, None) if driven or "FORC" not in blocks
                       else leg_reactions(nodes, blocks, deck_map, leg, _band_heights(model.mesh, x, peer.band_mask)))
    if total is not None and np.all(peer.band_mask):
        # the band holds every node (a tube no longer than the band): its force is the whole tube's, over its area
        reaction = total / float(np.sum(peer.band_weights * area)) * 1e3
    elif not isinstance(leg, (Cylinder, EllipticCylinder)):
        reaction = None  # the reactions' band mean is an axially uniform state's
    out = {"folder": str(folder), "format": "calculix", "mean_pressure_kpa": peer.mean_pressure_kpa,
           "reaction_mean_pressure_kpa": reaction, "reaction_total_force_n": total,
           "band_min_pressure_kpa": peer.band_min_pressure_kpa, "band_max_pressure_kpa": peer.band_max_pressure_kpa,
           "result": peer}
    if compare:
        from .solvers.static import solve

        own = solve(scene)
        own_local = own.local_pressure
        if own.positions_mm.shape != x.shape:
            raise InputError(f"{folder}: compfem's result has {len(own.positions_mm)} nodes, the deck {n}")
        out.update(compfem=own, compfem_mean_pressure_kpa=own.mean_pressure_kpa,
                   difference_kpa=pressure_kpa - own.contact_pressure_kpa,
                   local_difference_kpa=peer.local_pressure - own_local,
                   mean_difference_percent=100 * (peer.mean_pressure_kpa / own.mean_pressure_kpa - 1))
    return out


def difference_result(read):
    """A Result whose contact pressure is the local pressure difference peer - compfem (kPa) on the peer's
    positions, to export like any result."""
    peer = read["result"]
    return replace(peer, contact_pressure_kpa=read["local_difference_kpa"])

