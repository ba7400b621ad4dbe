"""The Result of a converged state: pressures on the leg from the contact (or a soft leg's own forces),
yarn strains checked against their curve's data, the plausibility warnings of each zone."""

import numpy as np

from .. import plausibility
from ..contact import area_on_leg
from ..graduation import StockingResult
from ..reduction import expand_to_tube
from ..results import Result
from ..units import pressure_kpa as pressure_kpa_of


def nodal_area_on_leg(model, leg, x):
    """Each node's tributary area on the deformed fabric at x, projected onto the leg (mm^2)."""
    return area_on_leg(model.current_nodal_area(x), leg, x)


def build_result(model, leg, x, contact, target, extrapolate, report, *, normal_force_n=None, area_mm2=None,
                 result_type=None):
    """Build the Result, checking the yarn strains against the curve's data range. normal_force_n and
    area_mm2 (per node, N and mm^2) replace what `contact` and the rigid leg give (a soft leg's)."""
    fabric = model.fabric
    if model.has_yarn:
        strain = model.connector_state(x)[0]
        extrapolated = model.check_yarn_strain(strain, extrapolate)
        force = model.connector_forces(x)
    else:
        strain = force = np.zeros(0)
        extrapolated = False
    t = contact.normal_force(x) if normal_force_n is None else normal_force_n
    fields = model.membrane_fields(x)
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
    result.warnings = warnings + plausibility.pressure_warnings(mean)
    return result
