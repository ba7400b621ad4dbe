"""What a user trades on a real leg: the paper's ankle zone at point B of the shipped MakeHuman leg,
solved with the surface smoothed to 6, 8, 12 and 16 Fourier terms round each section, at refine 1 and
2, and with a loose solver tolerance. Per setting: the band mean, the band maximum and 95th percentile
of the local pressure (one unit cell), the smoothed surface's deviation from the input over the
fabric, and the cost (s and splu-equivalents of the same run's yardstick). Writes
validation/out/makehuman_leg.{md,json}.

Run:  python validation/makehuman_leg.py      (several minutes)
"""

import sys
import time
from pathlib import Path

import compfem as cf
from compfem.execution import avoid_huge_page_stalls
from compfem.legs import MAKEHUMAN_LEFT_LEG
from compfem.warmup import load_kernels
from study import write_study

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
from bench_static import splu_reference_s  # noqa: E402

SETTINGS = [  # (harmonics, refine, solver options)
    (6, 1, {}), (8, 1, {}), (12, 1, {}), (16, 1, {}), (8, 1, {"rtol": 1e-5}), (8, 2, {}),
]


def main():
    avoid_huge_page_stalls()
    load_kernels()
    reference, _ = splu_reference_s()
    rows = []
    for harmonics, refine, options in SETTINGS:
        t = time.perf_counter()
        leg = cf.ScannedLeg.from_file(MAKEHUMAN_LEFT_LEG, fabric_centre_height_mm=160.0, harmonics=harmonics)
        read_s = time.perf_counter() - t
        res = cf.solve(cf.Fabric.paper("ankle", refine=refine), leg, **options)
        wall = time.perf_counter() - t
        rows.append({"harmonics": harmonics, "refine": refine, "options": options, "girth_mm": leg.perimeter_mm,
                     "deviation_over_fabric_mm": res.report["leg"]["deviation_over_fabric_mm"],
                     "mean_kpa": res.mean_pressure_kpa, "cylinder_kpa": res.laplace_pressure_kpa,
                     "p95_kpa": res.band_pressure_percentile_kpa(95), "max_kpa": res.band_max_pressure_kpa,
                     "max_angle_deg": res.band_max_location["angle_deg"], "read_s": read_s, "wall_time_s": wall,
                     "splu_equivalents": wall / reference, "newton_iterations": res.report["newton_iterations"],
                     "n_dofs": res.report["n_dofs"]})
        print(rows[-1], flush=True)
    lines = [f"Paper ankle zone at z = 160 mm (point B) of the shipped MakeHuman leg, whole tube from rest. splu "
             f"yardstick of this run: {reference:.3f} s. Local pressures on one unit cell windows.", "",
             "| harmonics | refine | options | girth mm | deviation over fabric mm | band mean kPa | cylinder of that girth kPa "
             "| p95 kPa | max kPa | max at deg | s | splu-eq. | Newton | DOFs |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['harmonics']} | {r['refine']} | {r['options'] or '-'} | {r['girth_mm']:.1f} | "
                     f"{r['deviation_over_fabric_mm']:.2f} | {r['mean_kpa']:.4f} | {r['cylinder_kpa']:.4f} | {r['p95_kpa']:.3f} | "
                     f"{r['max_kpa']:.3f} | {r['max_angle_deg']:.0f} | {r['wall_time_s']:.1f} | {r['splu_equivalents']:.0f} | "
                     f"{r['newton_iterations']} | {r['n_dofs']} |")
    write_study("makehuman_leg", lines, rows)


if __name__ == "__main__":
    main()
