"""The Result of a converged state: pressures on the leg from the contact (or a soft leg's own forces),
yarn strains checked against their curve's data, the plausibility warnings of each zone."""

import numpy as np

from .. import plausibility
from ..contact import area_on_leg
from ..graduation import EDGE_MARGIN_MM, StockingResult, cut_edge_connectors
from ..observables import compression_text
from ..reduction import expand_to_tube
from ..results import BAND_LENGTH_MM, Result
from ..units import pressure_kpa as pressure_kpa_of
from ..version import provenance


def nodal_area_on_leg(model, leg, x):
    """Each node's tributary area on the deformed fabric at x, projected onto the leg (mm^2)."""
    return area_on_leg(model.current_nodal_area(x), leg, x)


def _where(model, leg, x, connector, reached):
    """(text, widens) of a connector past its yarn curve's data, for YarnCurve.check_strain: its zone, its height
    (mm, on the leg) and the girth there; widens where the girth over the zone's P0 there gives its strain (so the
    units agree and the zone is too narrow for the leg there)."""
    fabric = model.fabric
    a, b = model.connectors[connector]
    height = 0.5 * float(x[a, 2] + x[b, 2])
    if fabric.zone.uniform:
        return f"zone {fabric.zone.name!r} (leg perimeter {leg.perimeter_mm:g} mm)", False
    knit = fabric.zone
    k = int(knit.zone_index_at_course(model.mesh.connector_courses[connector]))
    girth, P0 = float(leg.girth_mm(height)), float(knit.perimeter_at(height))
    hoop = girth / P0 - 1.0
    widens = (min(girth, P0) >= plausibility.MIN_PERIMETER_MM and hoop > 0
              and abs(hoop - reached) <= 0.15 * max(reached, 0.05))
    return (f"zone {fabric.zones[k].name!r} at {height:.0f} mm (girth {girth:.0f} mm, P0 there {P0:.1f} mm)", widens)


def extrapolation_warnings(result):
    """A warning per zone whose yarn strain went past its curve's data (extrapolate='linear'): the strain reached
    and the data's end."""
    stocking = not result.fabric.zone.uniform
    return [(f"zone {name!r}: " if stocking else "")
            + f"yarn curve EXTRAPOLATED: the inlay yarn strain reaches {p['max_strain']:.4g}, past the end of the "
            f"curve's data ({p['data_end_strain']:.4g}, {p['source']}); the pressures "
            + ("in this zone " if stocking else "") + "rest on the curve's end slope continued (extrapolate='linear'), "
            "not on measured data" for name, p in result.yarn_past_data().items()]


#: a principal membrane stress below -this x the shell's plane-stress modulus (a compressive strain of about 0.1 %)
#: is compression, which a knit does not carry (it wrinkles or buckles out of the surface; the membrane does not)
COMPRESSION_STRAIN = 1e-3


def compression(model, x):
    """Where the membrane is compressed (a principal stress below -COMPRESSION_STRAIN x its plane-stress modulus),
    outside the cut edges' zones: {"smallest_principal_stretch", "direction" ("axial" | "hoop"), "height_mm" (on the
    leg), "zone", "elements", "of_elements", "from_height_mm", "to_height_mm"}, or None where no element is."""
    stretch, stress, axial = model.principal_membrane_state(x)
    modulus = np.zeros(len(stress))
    for law, index in model._law_groups:
        modulus[index] = law.plane_stress_modulus
    # the cut edges' zones (EDGE_MARGIN_MM of knit from each, where the helix ends and the seam notch fold the edge
    # rows of a free tube or an ellipse's, as a real cut edge does) are left out, as a measuring point's band is
    Z = model.mesh.material_coordinates[1][model.cells].mean(axis=1)
    inside = (Z >= Z.min() + EDGE_MARGIN_MM) & (Z <= Z.max() - EDGE_MARGIN_MM)
    compressed = (stress < -COMPRESSION_STRAIN * modulus) & inside
    if not np.any(compressed):
        return None
    z = x[model.cells, 2].mean(axis=1)  # heights on the leg (mm)
    k = int(np.flatnonzero(compressed)[np.argmin(stretch[compressed])])
    fabric = model.fabric
    zone = fabric.zone.name if fabric.zone.uniform else next(
        (zn.name for zn in fabric.zones if zn.start_height_mm <= z[k] <= zn.end_height_mm), "?")
    return {"smallest_principal_stretch": float(stretch[k]), "direction": "axial" if axial[k] else "hoop",
            "height_mm": float(z[k]), "zone": zone, "elements": int(compressed.sum()), "of_elements": len(stress),
            "from_height_mm": float(z[compressed].min()), "to_height_mm": float(z[compressed].max())}


def build_result(model, leg, x, contact, target, extrapolate, report, *, normal_force_n=None, area_mm2=None,
                 result_type=None):
    """Build the Result, checking the yarn strains against the curve's data range. normal_force_n and
    area_mm2 (per node, N and mm^2) replace what `contact` and the rigid leg give (a soft leg's)."""
    fabric = model.fabric
    edge_said = []
    if model.has_yarn:
        strain = model.connector_state(x)[0]
        # a stocking's range is checked away from its cut edges (as its bands are read); the edges' own strain past
        # the data is said apart (cut_edge_connectors)
        edge = cut_edge_connectors(model.mesh) if not fabric.zone.uniform else np.zeros(len(strain), bool)
        extrapolated = model.check_yarn_strain(np.where(edge, 0.0, strain), extrapolate,
                                               where=lambda i, reached: _where(model, leg, x, i, reached))
        edge_said = cut_edge_yarn_warnings(model, leg, x, strain, edge)
        force = model.connector_forces(x)
    else:
        strain = force = np.zeros(0)
        extrapolated = False
    t = contact.normal_force(x) if normal_force_n is None else normal_force_n
    fields = model.membrane_fields(x)
    report["compression"] = compressed = compression(model, x)
    report["provenance"] = provenance()  # what the numbers were computed with (result.json and the report show it)
    if area_mm2 is not None:
        pressure_kpa = pressure_kpa_of(t, area_mm2)
        area_on_leg = area_mm2
    elif model.sector:
        x, pressure_kpa, area_on_leg, fields, strain, force = expand_to_tube(model, leg, x, t, fields, strain, force)
    else:
        area_on_leg = nodal_area_on_leg(model, leg, x)
        pressure_kpa = pressure_kpa_of(t, area_on_leg)
    if result_type is None:
        result_type = Result if fabric.zone.uniform else StockingResult
    result = result_type(
        fabric=fabric,
        leg=leg,
        positions_mm=x,
        contact_pressure_kpa=pressure_kpa,
        nodal_area_mm2=area_on_leg,
        yarn_force_n=force,
        yarn_strain=strain,
        element_fields=fields,
        laplace=target,
        converged=True,
        extrapolated=bool(extrapolated),
        report=report,
    )
    if fabric.zone.uniform:
        parts = [("", fabric, leg.perimeter_mm)]
    else:  # each zone alone, on the leg's girth at its middle
        parts = [(f"zone {z.name!r}: ", fabric.zone_fabric(k), leg.girth_mm(0.5 * (z.start_height_mm + z.end_height_mm)))
                 for k, z in enumerate(fabric.zones)]
    warnings = []
    for prefix, part, perimeter in parts:
        found = (plausibility.fabric_warnings(part) + plausibility.leg_warnings(part, perimeter)
                 + plausibility.yarn_warnings(part, free_z=report.get("free_z", False) is True,
                                              contact_surface=report.get("contact_surface", "midsurface"),
                                              axial_stretch=report.get("axial_stretch", 1.0)))
        warnings += [prefix + w for w in found if prefix + w not in warnings]
    # a stocking's units are checked on its mean over the whole stocking (its point B is not placed yet)
    mean = result.mean_pressure_kpa if fabric.zone.uniform else result.stocking_band_mean_pressure_kpa
    result.warnings = (warnings + short_band_warnings(result) + plausibility.pressure_warnings(mean)
                       + extrapolation_warnings(result) + edge_said + ([compression_text(compressed)] if compressed else []))
    return result


def cut_edge_yarn_warnings(model, leg, x, strain, edge):
    """A warning per yarn curve whose strain goes past its data within EDGE_MARGIN_MM of a cut edge (`edge`, a mask
    over the connectors), where the range check does not read it: the strain reached, where, and what it rests on."""
    said = []
    for yarn, index in model._yarn_groups:
        near = index[edge[index]]
        if not len(near) or not yarn.past_data(strain[near]):
            continue
        k = int(near[np.argmax(strain[near])])
        text, _ = _where(model, leg, x, k, float(strain[k]))
        said.append(f"{text}, within {EDGE_MARGIN_MM:g} mm of a cut edge: the yarn strain reaches {strain[k]:.4g}, "
                    f"past its curve's data ({yarn.max_strain:.4g}, {yarn.source}); the cut edge's own disturbance "
                    "(the helix ends there and the seam steps the edge), outside every measuring point's band: the yarn "
                    "force there continues the curve's end slope, the pressures read away from the edges do not rest on it")
    return said


def short_band_warnings(result):
    """A warning where the tube is too short for the paper's band: the band it is read on instead, or that no
    band is clear of the cut edges."""
    if not result.fabric.zone.uniform or result.band_length_mm >= BAND_LENGTH_MM:
        return []
    mesh = result.fabric.mesh
    zone = (f"{mesh.edge_zone_mm:.3g} mm at each cut edge, the helix's rise per turn plus two courses, where the "
            "cut edges unload the fabric")
    if not mesh.band_clear_of_edges():
        return [f"the tube is only {result.fabric.zone.length_mm:g} mm long: no band is clear of the cut edges ({zone}); "
                f"the band is its central {result.band_length_mm:.3g} mm (two courses) and its mean and spread include "
                f"the edges' effect: model at least {result.fabric.zone.length_mm - mesh.clear_length_mm + result.band_length_mm:.3g} mm"]
    return [f"the tube is only {result.fabric.zone.length_mm:g} mm long: its band is the central "
            f"{result.band_length_mm:.3g} mm, not {BAND_LENGTH_MM:g} mm (the band keeps clear of {zone}); the band "
            "mean and its spread are of that shorter band"]
