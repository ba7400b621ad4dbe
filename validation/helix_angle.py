"""When the Laplace reference stops vouching for the FE: the paper ankle at 230 mm with more and more
inlay helices (each yarn climbs `helices` courses per turn), the FE band mean (sector and whole tube)
against the hoop-aligned balance, with tan^2 of the helix angle (the result says the reference does
not apply above 1e-3). Writes validation/out/helix_angle.md and .json.

Run:  python validation/helix_angle.py
"""

import compfem as cf
from compfem.execution import avoid_huge_page_stalls
from compfem.hoop import HELIX_REFERENCE_LIMIT
from compfem.warmup import load_kernels
from study import write_study


def main():
    avoid_huge_page_stalls()
    load_kernels()
    rows = []
    for helices in (2, 6, 12, 24, 48, 60):
        fabric = cf.Fabric(cf.Zone(148.0, 1.467, helices=helices, name="ankle"))
        leg = cf.Cylinder(230.0)
        sector, full = (cf.solve(fabric, leg, extrapolate="linear", model=m) for m in ("auto", "full"))
        tan2 = (fabric.zone.helix_rise_mm / fabric.zone.initial_perimeter_mm) ** 2
        rows.append({"helices": helices, "helix_angle_deg": fabric.zone.helix_angle_deg, "tan2": tan2,
                     "laplace_kpa": sector.laplace_pressure_kpa, "sector_kpa": sector.mean_pressure_kpa,
                     "full_kpa": full.mean_pressure_kpa, "reference_applies": sector.summary()["laplace_reference_applies"]})
    lines = [f"Reference said not to apply where tan^2 > {HELIX_REFERENCE_LIMIT:g}.", "",
             "| helices | helix angle deg | tan^2 | Laplace kPa | sector kPa | vs Laplace | whole tube kPa | vs Laplace | "
             "reference applies |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['helices']} | {r['helix_angle_deg']:.2f} | {r['tan2']:.1e} | {r['laplace_kpa']:.5f} | "
                     f"{r['sector_kpa']:.5f} | {r['sector_kpa'] / r['laplace_kpa'] - 1:+.2%} | {r['full_kpa']:.5f} | "
                     f"{r['full_kpa'] / r['laplace_kpa'] - 1:+.2%} | {r['reference_applies']} |")
    write_study("helix_angle", lines, rows)


if __name__ == "__main__":
    main()
