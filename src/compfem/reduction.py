"""Model only what the scene requires: the screw-periodic sector model and its expansion to the tube.

A uniform zone on a cylindrical leg, loaded by frictionless contact only, is invariant under the
tube's screw motion: one element column further round, one helix pitch higher. Its equilibrium is
then the same in every column, and one unit-cell column closed by the screw identification
(mesh.SectorMesh) is exact for it: the 32k-DOF paper ankle becomes a few hundred DOFs. What the
sector leaves out is what breaks the symmetry at the cut edges of the modelled tube: the ends of the
inlay helices (held circumferentially in the full model) and the seam notch where the helix starts;
both lie outside the central band the pressure is read on.
"""

import numpy as np

from . import dofs
from .contact import area_on_leg
from .errors import InputError
from .legs.base import SCREW_TAPER_TOLERANCE
from .model import Model
from .units import pressure_kpa

MODEL_CHOICES = ("auto", "full", "sector")


def leg_placement_mm(fabric, leg):
    """Height (mm) of the tube's lower edge on `leg`: its centre at leg.fabric_centre_height_mm (0 on a
    leg without a height range). InputError if the fabric reaches outside the leg's height range."""
    if leg is None or leg.height_range_mm is None:
        return 0.0 if fabric.lower_edge_height_mm is None else fabric.lower_edge_height_mm
    height = fabric.mesh.height_mm
    low = fabric.lower_edge_height_mm
    if low is None:
        low = leg.fabric_centre_height_mm - 0.5 * height
        leg.check_covers(low, low + height)
    else:
        check_zones_on_leg(fabric, leg, low + height)
    return low


def check_zones_on_leg(stocking, leg, top_mm):
    """InputError naming the zone and its height key unless every zone of a stocking, and the tube's top
    courses up to top_mm (mm), lie on the leg's surface (its height range)."""
    lo, hi = leg.height_range_mm
    span = f"the leg's surface spans {lo:.4g} to {hi:.4g} mm (heights from the floor along the leg's axis)"
    for zone in stocking.zones:
        if zone.start_height_mm < lo - 1e-9:
            raise InputError(f"zone {zone.name!r}: start_height_mm {zone.start_height_mm:g} is below the leg: {span}")
        if zone.end_height_mm > hi + 1e-9:
            raise InputError(f"zone {zone.name!r}: end_height_mm {zone.end_height_mm:g} is above the leg: {span}")
    if top_mm > hi + 1e-9:
        top = stocking.zones[-1]
        raise InputError(f"zone {top.name!r}: end_height_mm {top.end_height_mm:g} leaves no room for the tube's last "
                         f"courses (the helices' finish, up to {top_mm:.4g} mm): {span}; end the zone at "
                         f"{hi - (top_mm - top.end_height_mm):.4g} mm at most")


def leg_screw_breaker(leg, mesh, low_mm):
    """Why `leg` is not invariant under the screw motion of `mesh` placed from height low_mm, or None. The
    sector's one column stands for every column of a turn, which spans the helix's rise per turn: the leg's
    taper is judged over that rise (not over the pitch of one column, a turn's columns-th part)."""
    return leg.screw_symmetry_breaker(mesh.rise_per_turn_mm, low_mm, low_mm + mesh.height_mm)


def symmetry_breakers(fabric, *, free_z=False, leg=None, inertia=False, items=()):
    """Why the scene is not screw-invariant (a list of reasons; empty if it is): each part of the scene
    (leg, fabric, load, item) says what of its own breaks the tube's screw motion."""
    reasons = []
    if leg is not None:
        reasons.append(leg_screw_breaker(leg, fabric.mesh, leg_placement_mm(fabric, leg)))
    reasons += fabric.screw_symmetry_breakers()
    for item in items:
        reasons += item.screw_symmetry_breakers()
    if free_z:
        reasons.append("free_z: the axial stretch would change the helix pitch the screw offset carries")
    if inertia:
        reasons.append("inertia: the stability of the uniform state involves modes that are not "
                       "screw-invariant, which a sector cannot represent")
    return [r for r in reasons if r]


def choose_model(fabric, *, free_z=False, model="auto", leg=None, inertia=False, axial_stretch=1.0, items=()):
    """(Model, report dict) for the scene: the sector when it is exact, else the whole tube.

    model  "auto" (default), "full", "sector" (an InputError if the scene is not screw-invariant),
           or a prebuilt Model (used as given).
    """
    if isinstance(model, Model):
        return model, _describe(model, "model given by the caller")
    if model is None:
        model = "auto"
    if model not in MODEL_CHOICES:
        raise InputError(f"model must be one of {MODEL_CHOICES} or a Model, got {model!r}")
    reasons = symmetry_breakers(fabric, free_z=free_z, leg=leg, inertia=inertia, items=items)
    if model == "sector" and reasons:
        raise InputError("model='sector' is not exact for this scene: " + "; ".join(reasons))
    placed = {"height_offset_mm": leg_placement_mm(fabric, leg), "centreline": None if leg is None else leg.centreline}
    if model == "full" or reasons:
        why = "full model requested" if model == "full" else "not screw-invariant: " + "; ".join(reasons)
        m = Model(fabric, free_z=free_z, axial_stretch=axial_stretch, **placed)
        return m, _describe(m, why)
    exact = screw_exact(fabric, leg)  # an image's gap is then its master's exactly: both touch, as the whole tube's do
    m = Model(fabric, free_z=free_z, sector_columns=fabric.refine, axial_stretch=axial_stretch, images_touch=exact,
              **placed)
    if exact:
        reason = ("uniform zone on a cylindrical leg under frictionless contact: the tube is screw-invariant, so "
                  "one unit-cell column with the screw identification is exact (the helix ends and seam notch "
                  "at the cut edges, outside the band, are left out)")
    else:
        what = "uniform zone" if fabric.zone.uniform else "stocking (its zones knitted in one tube)"
        where = ("a cylindrical leg" if leg is None or "translation" in leg.symmetry() else
                 f"an axisymmetric leg that tapers (its radius changes by less than {SCREW_TAPER_TOLERANCE:g} of itself "
                 "over the helix's rise per turn)")
        reason = (f"{what} on {where}: one unit-cell column with the screw identification, its state read on "
                  "the tube at each node's height (what changes over one turn of the helix is left out)")
    return m, _describe(m, reason)


def _describe(model, reason):
    mesh = model.mesh
    if not model.sector:
        return {"kind": "full", "reason": reason, "columns": mesh.columns}
    return {"kind": "sector", "reason": reason, "columns": mesh.sector_columns, "tube_columns": mesh.columns,
            "screw_angle_deg": float(np.degrees(mesh.screw_angle_rad)), "screw_rise_mm": mesh.screw_rise_mm,
            "dofs": model.n_dofs}


def screw_exact(fabric, leg):
    """Whether the tube and the leg are both invariant under the screw motion: a knit the same in every
    course on a leg invariant under rotation and translation (a cylinder, an elliptic or faceted prism)."""
    return fabric.zone.screw_invariant and (leg is None or {"rotation", "translation"} <= leg.symmetry())


def _at_tube_heights(values, sector_z, sector_group, tube_z, tube_group, index):
    """Sector values (n, ...) at the tube's items: values[index] (the screw map), except that an item whose
    reference height lies within its sector column's heights takes the value interpolated at its height."""
    out = values[index].copy()
    for k in np.unique(tube_group):
        s = np.flatnonzero(sector_group == k)
        s = s[np.argsort(sector_z[s], kind="stable")]
        z = sector_z[s]
        t = np.flatnonzero((tube_group == k) & (tube_z >= z[0]) & (tube_z <= z[-1]))
        j = np.clip(np.searchsorted(z, tube_z[t]), 1, len(z) - 1)
        w = ((tube_z[t] - z[j - 1]) / np.maximum(z[j] - z[j - 1], 1e-300)).reshape((-1,) + (1,) * (values.ndim - 1))
        out[t] = (1.0 - w) * values[s[j - 1]] + w * values[s[j]]
    return out


def expand_to_tube(model, leg, x, normal_force_n, fields, yarn_strain, yarn_force_n):
    """A sector's state on the whole tube: (positions (n, 3) mm, contact pressure kPa, nodal area on the
    leg mm^2, element fields, yarn strain, yarn force), all laid out on fabric.mesh.

    Where the scene is screw-invariant (screw_exact) every tube node is its sector node turned and raised
    (exact). On a leg that tapers, or along a stocking, the state depends on the height on the leg, not on
    the course: a tube node one turn round its helix lies a helix pitch above its sector node, where the
    leg is wider. There each tube node, element and connector takes the sector's state interpolated at its
    own reference height within its sector column (items above the sector's top row or below its lowest
    keep the screw map: they are the cut edges' own rows)."""
    sector, tube = model.mesh, model.fabric.mesh
    node, element, connector = sector.full_tube_maps(tube)
    by_height = not screw_exact(model.fabric, leg)
    m, nz = sector.sector_columns, sector.element_rows + 1
    tube_column = tube._identification[1] // nz
    ref_sector, ref_tube = sector.reference_positions, tube.reference_positions

    def to_tube(values, sector_z, sector_group, tube_z, tube_group, index):
        if not by_height:
            return values[index]
        return _at_tube_heights(values, sector_z, sector_group, tube_z, tube_group, index)

    def nodal(values):
        return to_tube(values, ref_sector[:, 2], np.arange(len(ref_sector)) // nz,
                       ref_tube[:, 2], tube_column % m, node)

    def per_element(values):
        mid_sector, mid_tube = ref_sector[sector.cells, 2].mean(axis=0), ref_tube[tube.cells, 2].mean(axis=0)
        return to_tube(values, mid_sector, np.arange(sector.n_elements) // (nz - 1), mid_tube,
                       (np.arange(tube.n_elements) // (nz - 1)) % m, element)

    def per_connector(values):
        ends_sector, ends_tube = ref_sector[sector.connectors, 2].mean(axis=1), ref_tube[tube.connectors, 2].mean(axis=1)
        rows = sector.zone.rows
        return to_tube(values, ends_sector, np.arange(len(sector.connectors)) // rows, ends_tube,
                       (np.arange(len(tube.connectors)) // rows) % m, connector)

    # an image node and its master are one node of the tube: pool their forces and areas
    shares = model.element_nodal_areas(x)  # (n_el, 4) on the sector
    area_on_leg_mm2 = area_on_leg(np.bincount(model.cells.ravel(), shares.ravel(), minlength=len(x)), leg, x)
    master = sector.master_node
    pooled_force = np.bincount(master, normal_force_n, minlength=len(x))
    pooled_area = np.bincount(master, area_on_leg_mm2, minlength=len(x))
    pressure = pressure_kpa(pooled_force[master], np.maximum(pooled_area[master], 1e-300))

    # each node's displacement from its knitted place, in cylindrical components, carried to the tube
    q, q_ref = dofs.to_cylindrical(x), dofs.to_cylindrical(ref_sector)
    shift = np.column_stack([q[:, 0], np.remainder(q[:, 1] - q_ref[:, 1] + np.pi, 2 * np.pi) - np.pi,
                             q[:, 2] - q_ref[:, 2] * model.axial_stretch, pressure])
    shift_tube = nodal(shift)
    q_tube_ref = dofs.to_cylindrical(ref_tube)
    x_tube = dofs.to_cartesian(np.column_stack([shift_tube[:, 0], q_tube_ref[:, 1] + shift_tube[:, 1],
                                                q_tube_ref[:, 2] * model.axial_stretch + shift_tube[:, 2]]))
    area_tube = area_on_leg(np.bincount(tube.cells.T.ravel(), per_element(shares).ravel(), minlength=tube.n_nodes),
                            leg, x_tube)
    fields = {k: per_element(v) for k, v in fields.items()}
    if yarn_strain.size:
        yarn_strain, yarn_force_n = per_connector(yarn_strain), per_connector(yarn_force_n)
    return x_tube, shift_tube[:, 3], area_tube, fields, yarn_strain, yarn_force_n
