"""The speed-accuracy trade in the model itself: both paper zones at their average perimeter meshed
with 1, 2 and 4 elements per unit-cell edge, with the model the scene gets (the sector) and with the
whole tube (refine 1 and 2). The band mean, the band's standard deviation and nodal peak, the DOFs
and the wall time (model build included). Tolerances change nothing a user can see
(validation/tolerances.py); refinement changes the local distribution, not the band mean.
Writes validation/out/speed_accuracy.md and .json.

Run:  python validation/speed_accuracy.py
"""

import time

import compfem as cf
from compfem.execution import avoid_huge_page_stalls
from compfem.knit import PAPER_PERIMETERS_MM
from compfem.warmup import load_kernels
from study import write_study

PLAN = [(model, refine) for model in ("auto", "full") for refine in (1, 2, 4) if model == "auto" or refine <= 2]


def main():
    avoid_huge_page_stalls()
    load_kernels()
    rows = []
    for zone in ("ankle", "calf"):
        leg = cf.Cylinder(PAPER_PERIMETERS_MM[zone][1])
        for model, refine in PLAN:
            t = time.perf_counter()
            res = cf.solve(cf.Fabric.paper(zone, refine=refine), leg, model=model)
            wall = time.perf_counter() - t
            band = res.band_mask
            rows.append({"zone": zone, "perimeter_mm": leg.perimeter_mm, "model": res.report["model"]["kind"],
                         "refine": refine, "dofs": res.report["n_dofs"], "time_s": wall,
                         "mean_kpa": res.mean_pressure_kpa, "std_kpa": res.std_pressure_kpa,
                         "peak_kpa": float(res.contact_pressure_kpa[band].max()),
                         "contact_fraction": res.band_contact_fraction, "laplace_kpa": res.laplace_pressure_kpa})
    lines = ["| zone | model | refine | DOFs | time s | band mean kPa | vs Laplace | band std kPa | band peak kPa | "
             "contact fraction |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['zone']} {r['perimeter_mm']:g} mm | {r['model']} | {r['refine']} | {r['dofs']} | "
                     f"{r['time_s']:.2f} | {r['mean_kpa']:.5f} | {r['mean_kpa'] / r['laplace_kpa'] - 1:+.1e} | "
                     f"{r['std_kpa']:.3f} | {r['peak_kpa']:.3f} | {r['contact_fraction']:.2f} |")
    write_study("speed_accuracy", lines, rows)

if __name__ == "__main__":
    main()
