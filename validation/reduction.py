"""The screw-periodic sector against the whole tube, for the six paper cases.

Each case is solved twice from rest: with the model the scene analysis picks (the sector, one unit-
cell column closed by the screw identification) and with model="full" (the whole tube, seeded from
the sector's state). The table gives both band means, their difference (the issue's bound: 0.2 %),
the DOFs and wall times.

Run:  python validation/reduction.py   (writes validation/out/reduction.md; about 2 minutes)
"""

import sys
import time
from pathlib import Path

import compfem as cf
from compfem.atomic import atomic_write
from compfem.knit import PAPER_PERIMETERS_MM
from compfem.paper import machine_label

OUT = Path(__file__).resolve().parent / "out" / "reduction.md"
BOUND = 2e-3


def timed(fabric, perimeter_mm, model):
    extrapolate = "linear" if perimeter_mm == 410.0 else None
    t = time.perf_counter()
    res = cf.solve(fabric, cf.Cylinder(perimeter_mm), extrapolate=extrapolate, model=model)
    return res, time.perf_counter() - t


def main():
    lines = ["# Sector model against the whole tube", "", f"machine: {machine_label()}", "",
             "| zone | perimeter mm | sector kPa | full kPa | difference | sector DOFs | full DOFs | sector s | full s "
             "| whole tube started from |", "|---|---|---|---|---|---|---|---|---|---|"]
    worst = 0.0
    for zone in ("ankle", "calf"):
        fabric = cf.Fabric.paper(zone)
        for P in PAPER_PERIMETERS_MM[zone]:
            reduced, t_reduced = timed(fabric, P, "auto")
            full, t_full = timed(fabric, P, "full")
            diff = reduced.mean_pressure_kpa / full.mean_pressure_kpa - 1.0
            worst = max(worst, abs(diff))
            lines.append(f"| {zone} | {P:g} | {reduced.mean_pressure_kpa:.5f} | {full.mean_pressure_kpa:.5f} | "
                         f"{100 * diff:+.4f} % | {reduced.report['n_dofs']} | {full.report['n_dofs']} | "
                         f"{t_reduced:.3f} | {t_full:.2f} | {full.report['seed']} |")
            print(lines[-1], flush=True)
    lines += ["", f"Largest |difference| {100 * worst:.4f} % (bound {100 * BOUND:g} %): "
              + ("PASS" if worst <= BOUND else "FAIL"), "",
              "Times include building the model; the sector's first solve also pays for the imports' warm-up."]
    atomic_write(OUT, "\n".join(lines) + "\n")
    return 0 if worst <= BOUND else 1


if __name__ == "__main__":
    sys.exit(main())
