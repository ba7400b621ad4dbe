"""Speed on non-circular legs, as ratios to the splu yardstick of bench_static.py measured in the same
run: the paper ankle on elliptic legs (aspect 1.3 and 2.0) at 230 mm, whole tube from rest (an ellipse
is not screw-invariant, so there is no sector and no sector seed), with the check p = N kappa over the
band. Issue 14's target for the 1.3 ellipse is 6 splu-equivalents. Writes validation/out/bench_legs.txt.

Run alone:  python benchmarks/bench_legs.py
"""

import time
from pathlib import Path

import numpy as np
from bench_static import splu_reference_s

import compfem as cf
from compfem import gallery
from compfem.atomic import atomic_write
from compfem.hoop import uniform_state
from compfem.paper import machine_label

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_legs.txt"
TARGET_SPLU = 6.0


def main():
    gallery.load_kernels()
    reference, n = splu_reference_s()
    fabric = cf.Fabric.paper("ankle")
    N = uniform_state(fabric, 230.0).hoop_tension_n_per_mm
    lines = [f"machine: {machine_label()}", f"reference: splu of {n}-DOF Q1 Laplacian  {reference:.3f} s (best of 3)"]
    for aspect in (1.3, 2.0):
        leg = cf.EllipticCylinder(230.0, aspect)
        t = time.perf_counter()
        res = cf.solve(fabric, leg)
        wall = time.perf_counter() - t
        x, band = res.positions_mm, res.band_mask
        expected = 1e3 * N * leg.curvature_per_mm(np.arctan2(x[band, 1], x[band, 0]))
        worst = float(np.max(np.abs(res.contact_pressure_kpa[band] / expected - 1)))
        r = res.report
        verdict = f" (target <= {TARGET_SPLU:g}: {'met' if wall / reference <= TARGET_SPLU else 'MISSED'})" if aspect == 1.3 else ""
        lines += [f"ellipse {aspect:g}, ankle 230 mm from rest, {r['n_dofs']} DOFs: {wall:.1f} s = "
                  f"{wall / reference:.0f} splu-equivalents{verdict}; {r['newton_iterations']} Newton iterations, "
                  f"{r['steps']} load steps, {r['preconditioner_setups']} preconditioner set-ups, {r['krylov_iterations']} "
                  f"PCG iterations",
                  f"  band mean {res.mean_pressure_kpa:.4f} kPa (cylinder of the same perimeter "
                  f"{res.laplace_pressure_kpa:.4f}); band {res.band_min_pressure_kpa:.3f}-{res.band_max_pressure_kpa:.3f} "
                  f"kPa; largest |p / (N kappa) - 1| over the band {worst:.1e}"]
        print("\n".join(lines[-2:]), flush=True)
    atomic_write(OUT, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
