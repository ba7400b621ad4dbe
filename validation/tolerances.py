"""What the solver's tolerances buy: three tolerance sets (Newton rtol, contact gap_rtol) on both paper
zones at their average perimeter, with the model the scene gets (sector) and with the whole tube;
wall time (best of 3, model build included, after a warm-up), Newton iterations, the band mean, its
change against the default tolerances and its error against the exact hoop balance.
Writes validation/out/tolerances.md and .json.

Run:  python validation/tolerances.py
"""

import time

import compfem as cf
from compfem.execution import avoid_huge_page_stalls
from compfem.knit import PAPER_PERIMETERS_MM
from compfem.solvers.options import SolverOptions
from compfem.warmup import load_kernels
from study import write_study

DEFAULT = SolverOptions()
TOLERANCES = {"loose": dict(rtol=1e-5, gap_rtol=1e-3), "default": dict(rtol=DEFAULT.rtol, gap_rtol=DEFAULT.gap_rtol),
              "tight": dict(rtol=1e-10, gap_rtol=1e-8)}


def measure(fabric, leg, tolerances, model, repeats=3):
    best, res = float("inf"), None
    for _ in range(repeats):
        t = time.perf_counter()
        res = cf.solve(fabric, leg, model=model, **tolerances)
        best = min(best, time.perf_counter() - t)
    return res, best


def main():
    avoid_huge_page_stalls()
    load_kernels()
    rows = []
    for zone in ("ankle", "calf"):
        fabric, leg = cf.Fabric.paper(zone), cf.Cylinder(PAPER_PERIMETERS_MM[zone][1])
        for model in ("auto", "full"):
            for name, tolerances in TOLERANCES.items():
                res, wall = measure(fabric, leg, tolerances, model)
                rows.append({"zone": zone, "perimeter_mm": leg.perimeter_mm, "model": res.report["model"]["kind"],
                             "tolerances": name, **tolerances,
                             "time_s": wall, "newton": res.report["newton_iterations"], "p_kpa": res.mean_pressure_kpa,
                             "laplace_kpa": res.laplace_pressure_kpa})
            default = next(r["p_kpa"] for r in rows[-len(TOLERANCES):] if r["tolerances"] == "default")
            for r in rows[-len(TOLERANCES):]:
                r["change_vs_default"] = r["p_kpa"] / default - 1
                r["error_vs_laplace"] = r["p_kpa"] / r["laplace_kpa"] - 1
    lines = ["| zone | perimeter mm | model | tolerances | rtol | gap_rtol | time s | Newton | kPa | vs default | vs Laplace |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['zone']} | {r['perimeter_mm']:g} | {r['model']} | {r['tolerances']} | {r['rtol']:g} | "
                     f"{r['gap_rtol']:g} | {r['time_s']:.3f} | {r['newton']} | {r['p_kpa']:.6f} | "
                     f"{r['change_vs_default']:+.1e} | {r['error_vs_laplace']:+.1e} |")
    write_study("tolerances", lines, rows)

if __name__ == "__main__":
    main()
