"""Inputs and results that are possible but implausible for a knitted compression fabric.

Impossible inputs are InputErrors where they are made; these are allowed and computed, but each
gets a warning naming the input, the usual range and the likely mistake (units, percent for a
fraction). The warnings are kept in the result (`Result.warnings`, the JSON's "warnings") and, from
`solve`, `sweep` and `slide`, also issued as PlausibilityWarning (so they reach stderr).
"""

import warnings

from .materials.yarn import identification_assumptions
from .units import kpa_to_mmhg

MIN_PERIMETER_MM = 50.0  # below this a perimeter is not a leg's (an ankle is about 200 mm round)
MAX_HOOP_STRAIN = 3.0  # compression knits are stretched by about 0.1 to 1.5
MAX_COURSE_DENSITY_PER_MM = 5.0  # compression knits have about 0.5 to 3 courses per mm
MIN_THICKNESS_MM = 0.2  # compression knits are about 0.4 to 2 mm thick
MAX_YARN_DATA_STRAIN = 5.0  # an elastane inlay yarn's data rarely reach a strain of 3
MAX_PRESSURE_MMHG = 100.0  # medical stockings give about 10 to 60 mmHg


class PlausibilityWarning(UserWarning):
    """An input or result outside what a knitted compression fabric usually has."""


MIN_ZONE_LENGTH_MM = 20.0  # a stocking's zone spans centimetres of leg (an ankle zone is about 100 mm)


def knit_warnings(initial_perimeter_mm, course_density_per_mm):
    """Warnings about a knit's P0 (mm) and Cd (/mm): a units mistake (cm, per cm) is the usual cause."""
    out = []
    if initial_perimeter_mm < MIN_PERIMETER_MM:
        out.append(f"initial_perimeter_mm (P0) = {initial_perimeter_mm:g} mm is below {MIN_PERIMETER_MM:g} mm; "
                   f"a stocking's relaxed perimeter is usually 100-600 mm: was it given in cm?")
    if course_density_per_mm > MAX_COURSE_DENSITY_PER_MM:
        out.append(f"course_density_per_mm (Cd) = {course_density_per_mm:g} /mm is above "
                   f"{MAX_COURSE_DENSITY_PER_MM:g} /mm; knitted compression fabrics have about 0.5-3 courses per mm: "
                   f"was it given per cm?")
    return out


def stocking_zone_warnings(zone):
    """Warnings about a stocking zone's inputs (stocking.StockingZone), each naming the zone: its P0 and Cd
    (knit_warnings) and its heights (a zone shorter than MIN_ZONE_LENGTH_MM: heights in cm?)."""
    out = knit_warnings(zone.initial_perimeter_mm, zone.course_density_per_mm)
    if zone.end_height_mm - zone.start_height_mm < MIN_ZONE_LENGTH_MM:
        out.append(f"start_height_mm {zone.start_height_mm:g} to end_height_mm {zone.end_height_mm:g} make a zone "
                   f"{zone.end_height_mm - zone.start_height_mm:g} mm long, below {MIN_ZONE_LENGTH_MM:g} mm; a "
                   "stocking's zones span about 50-300 mm of leg: were the heights given in cm?")
    return [f"zone {zone.name!r}: {m}" for m in out]


def fabric_warnings(fabric):
    """Warnings about a Fabric's inputs (a list of messages)."""
    zone = fabric.zone
    out = knit_warnings(zone.initial_perimeter_mm, zone.course_density_per_mm)
    if zone.thickness_mm < MIN_THICKNESS_MM:
        out.append(f"thickness_mm = {zone.thickness_mm:g} mm is below {MIN_THICKNESS_MM:g} mm; compression knits "
                   f"are about 0.4-2 mm thick: was it given in cm?")
    if fabric.yarn is not None and fabric.yarn.max_strain >= MAX_YARN_DATA_STRAIN:
        out.append(f"yarn curve ({fabric.yarn.source}): its strains reach {fabric.yarn.max_strain:g}; strain is a "
                   f"fraction (0.5 = 50 %) and inlay yarn data usually end below 3: is the strain column in percent?")
    if fabric.yarn is not None:
        out += fabric.yarn.warnings()  # a force that falls with strain
    return out


def leg_warnings(fabric, perimeter_mm):
    """Warnings about a leg perimeter (mm) for this fabric."""
    out = []
    if perimeter_mm < MIN_PERIMETER_MM:
        out.append(f"leg perimeter_mm = {perimeter_mm:g} mm is below {MIN_PERIMETER_MM:g} mm; legs are about "
                   f"150-700 mm round: was it given in cm?")
    strain = perimeter_mm / fabric.zone.initial_perimeter_mm - 1.0
    if strain > MAX_HOOP_STRAIN:
        out.append(f"hoop strain {strain:.3g} (leg {perimeter_mm:g} mm on P0 {fabric.zone.initial_perimeter_mm:g} mm) "
                   f"is above {MAX_HOOP_STRAIN:g}; compression stockings stretch by about 0.1-1.5: are the leg "
                   f"perimeter and P0 in the same unit (mm)?")
    return out


def yarn_warnings(fabric, *, free_z, contact_surface, axial_stretch=1.0):
    """Warnings where a solve makes other assumptions than those its identified yarn curve was identified
    under (its pressures then differ from what the curve was fitted to)."""
    assumed = getattr(fabric.yarn, "identified_for", None) if fabric.yarn is not None else None
    if not assumed:
        return []
    used = identification_assumptions(fabric.shell, free_z=free_z, axial_stretch=axial_stretch,
                                      contact_surface=contact_surface)
    differ = [f"{k} {used[k]} (identified with {assumed[k]})" for k in assumed
              if k in used and (used[k] != assumed[k] if not isinstance(used[k], float)
                                else abs(used[k] - float(assumed[k])) > 1e-12 * max(1.0, abs(used[k])))]
    if not differ:
        return []
    return [f"the yarn curve ({fabric.yarn.source}) was identified under other assumptions than this solve's: "
            + ", ".join(differ) + "; the pressures it was fitted to are not reproduced (identify the curve under "
            "these assumptions: compfem identify, cf.identify_yarn)"]


def pressure_warnings(pressure_kpa):
    """Warnings about a band-mean pressure (kPa)."""
    mmhg = kpa_to_mmhg(pressure_kpa)
    if mmhg > MAX_PRESSURE_MMHG:
        return [f"band mean pressure {mmhg:.4g} mmHg is above {MAX_PRESSURE_MMHG:g} mmHg; medical compression "
                f"stockings give about 10-60 mmHg: check the units of the inputs (mm, /mm, MPa, strain as a fraction)"]
    return []


def issue(messages, stacklevel=3):
    """Issue each message as a PlausibilityWarning."""
    for message in messages:
        warnings.warn(message, PlausibilityWarning, stacklevel=stacklevel)
