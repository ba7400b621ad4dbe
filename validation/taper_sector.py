"""The screw-periodic sector on an axisymmetric taper against the whole tube: the paper ankle on linear
girth profiles of growing slope (centred at 230 mm), the band mean and the pressure row by row (1 mm rows
every 2 mm over the band) of the sector against the whole tube, beside the change of the leg's radius
over the helix's rise per turn (what the sector's criterion reads, legs.base.SCREW_TAPER_TOLERANCE) and
over one column's pitch (what it read before), and the whole tube against the hoop balance at the centre
girth (hoop.TAPER_REFERENCE_LIMIT). The yarn curve is continued past its data where the girth needs it; the
sector is forced beyond the tolerance to measure it there. Writes validation/out/taper_sector.md and .json.

Run:  python validation/taper_sector.py
"""

import math

import numpy as np

import compfem as cf
import compfem.legs.base as legs_base
from compfem.execution import avoid_huge_page_stalls
from compfem.warmup import load_kernels
from study import write_study

ROWS_MM = np.arange(138.0, 163.0, 2.0)


def row_pressures(res):
    """The mean nodal pressure (kPa) of the band's nodes within 1 mm of each of ROWS_MM."""
    near = np.abs(res.positions_mm[:, 2][None, :] - ROWS_MM[:, None]) < 1.0
    return np.array([res.contact_pressure_kpa[res.band_mask & n].mean() for n in near])


def main():
    avoid_huge_page_stalls()
    load_kernels()
    fabric = cf.Fabric.paper("ankle")
    mesh = fabric.mesh
    kept = legs_base.SCREW_TAPER_TOLERANCE
    legs_base.SCREW_TAPER_TOLERANCE = 1.0  # the sector forced, to measure it past the tolerance too
    rows = []
    cone = 2 * math.pi * math.tan(math.radians(3.4)) * 100.0  # a 3.4 deg cone's girth change over 100 mm
    for low, high in ((215.0, 245.0), (230 - cone / 2, 230 + cone / 2), (200.0, 260.0), (180.0, 280.0),
                      (160.0, 300.0), (140.0, 320.0), (120.0, 340.0)):
        leg = cf.LegProfile((100.0, 200.0), (low, high), fabric_centre_height_mm=150.0)
        per_turn = leg.screw_mismatch_mm(mesh.rise_per_turn_mm, 125.0, 175.0) / leg.equivalent_radius_mm
        per_column = leg.screw_mismatch_mm(mesh.pitch_per_column_mm, 125.0, 175.0) / leg.equivalent_radius_mm
        sector, whole = (cf.solve(fabric, leg, model=m, extrapolate="linear") for m in ("sector", "full"))
        rows.append({"girth_low_mm": low, "girth_high_mm": high,
                     "slope_deg": math.degrees(math.atan((high - low) / (2 * math.pi * 100.0))),
                     "change_per_turn": per_turn, "change_per_column": per_column,
                     "sector_kpa": sector.mean_pressure_kpa, "whole_kpa": whole.mean_pressure_kpa,
                     "laplace_kpa": whole.laplace_pressure_kpa, "cos_defect": 1 - math.cos(math.atan((high - low) / (2 * math.pi * 100.0))),
                     "reference_applies": whole.summary()["laplace_reference_applies"],
                     "row_difference": float(np.max(np.abs(row_pressures(sector) / row_pressures(whole) - 1.0))),
                     "sector_kept": per_turn <= kept})
    lines = [f"Paper ankle, girth linear from 100 to 200 mm, fabric centred at 150 mm; helix rise per turn "
             f"{mesh.rise_per_turn_mm:.4g} mm, pitch per column {mesh.pitch_per_column_mm:.3g} mm. The sector is kept "
             f"where the radius changes by at most {kept:g} of itself over the rise per turn.", "",
             "| girth mm | slope deg | radius change / turn | / column | sector kPa | whole tube kPa | band difference | "
             "largest row difference | sector kept | hoop balance at 230 mm kPa | whole tube vs it | 1 - cos | reference "
             "applies |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['girth_low_mm']:.1f}-{r['girth_high_mm']:.1f} | {r['slope_deg']:.2f} | "
                     f"{r['change_per_turn']:.2e} | {r['change_per_column']:.2e} | {r['sector_kpa']:.5f} | "
                     f"{r['whole_kpa']:.5f} | {r['sector_kpa'] / r['whole_kpa'] - 1:+.3%} | {r['row_difference']:.2e} | "
                     f"{'yes' if r['sector_kept'] else 'no'} | {r['laplace_kpa']:.5f} | {r['whole_kpa'] / r['laplace_kpa'] - 1:+.3%} | "
                     f"{r['cos_defect']:.2e} | {r['reference_applies']} |")
    write_study("taper_sector", lines, rows)


if __name__ == "__main__":
    main()
