"""Speed on non-circular legs, as ratios to the splu yardstick of bench_static.py measured in the same
run: the paper ankle on elliptic legs (aspect 1.3 and 2.0) at 230 mm, whole tube from rest (an ellipse
is not screw-invariant, so there is no sector and no sector seed), with the check p = N kappa over the
band; a sweep of the 1.3 ellipse over 220/230/240 mm against one solve from rest; reading and smoothing
the shipped MakeHuman leg; the scenes examples/scenes/makehuman_ankle_B and makehuman_calf_C. Issue 14's
targets: 6 splu-equivalents for the 1.3 ellipse, 1.5 single solves for the sweep, 10 for each MakeHuman
scene, 1 s for the scan. Writes validation/out/bench_legs.txt.

Run alone:  python benchmarks/bench_legs.py
"""

import time
from pathlib import Path

import numpy as np
from bench_static import splu_reference_s

import compfem as cf
from compfem.atomic import atomic_write
from compfem.execution import avoid_huge_page_stalls
from compfem.hoop import uniform_state
from compfem.paper import machine_label
from compfem.scene import build_scene, read_scene
from compfem.warmup import load_kernels

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_legs.txt"
TARGET_SPLU = 6.0
TARGET_SWEEP = 1.5
TARGET_SCENE_SPLU = 10.0
TARGET_READ_S = 1.0
SCENES = Path(__file__).resolve().parent.parent / "examples" / "scenes"


def verdict(value, target):
    return f"(target <= {target:g}: {'met' if value <= target else 'MISSED'})"


def main():
    avoid_huge_page_stalls()
    load_kernels()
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
        target = " " + verdict(wall / reference, TARGET_SPLU) if aspect == 1.3 else ""
        if aspect == 1.3:
            single = wall
        lines += [f"ellipse {aspect:g}, ankle 230 mm from rest, {r['n_dofs']} DOFs: {wall:.1f} s = "
                  f"{wall / reference:.0f} splu-equivalents{target}; {r['newton_iterations']} Newton iterations, "
                  f"{r['steps']} load steps, {r['preconditioner_setups']} preconditioner set-ups, {r['krylov_iterations']} "
                  f"PCG iterations",
                  f"  band mean {res.mean_pressure_kpa:.4f} kPa (cylinder of the same perimeter "
                  f"{res.laplace_pressure_kpa:.4f}); band {res.band_min_pressure_kpa:.3f}-{res.band_max_pressure_kpa:.3f} "
                  f"kPa; largest |p / (N kappa) - 1| over the band {worst:.1e}"]
        print("\n".join(lines[-2:]), flush=True)
    t = time.perf_counter()
    swept = cf.sweep(fabric, [220.0, 230.0, 240.0], leg=cf.EllipticCylinder(230.0, 1.3), progress=False)
    ratio = (time.perf_counter() - t) / single
    lines.append(f"sweep of the 1.3 ellipse over 220/230/240 mm: {ratio:.2f} single solves from rest "
                 f"{verdict(ratio, TARGET_SWEEP)}; band means " + ", ".join(f"{r['mean_pressure_kpa']:.4f}" for r in swept.rows))
    print(lines[-1], flush=True)
    t = time.perf_counter()
    cf.ScannedLeg.from_file(cf.legs.MAKEHUMAN_LEFT_LEG, fabric_centre_height_mm=160.0)
    read = time.perf_counter() - t
    lines.append(f"read and smooth the MakeHuman leg (first in the process, meshio's import included): {read:.2f} s "
                 f"{verdict(read, TARGET_READ_S)}")
    print(lines[-1], flush=True)
    for name in ("makehuman_ankle_B", "makehuman_calf_C"):
        t = time.perf_counter()
        res = cf.solve(build_scene(read_scene(SCENES / f"{name}.toml")))
        wall = time.perf_counter() - t
        r = res.report
        lines.append(f"{name}: {wall:.1f} s = {wall / reference:.0f} splu-equivalents {verdict(wall / reference, TARGET_SCENE_SPLU)}; "
                     f"{r['n_dofs']} DOFs, {r['newton_iterations']} Newton iterations, {r['preconditioner_setups']} "
                     f"preconditioner set-ups, {r['krylov_iterations']} PCG iterations; band mean "
                     f"{res.mean_pressure_kpa:.4f} kPa, max {res.band_max_pressure_kpa:.3f} kPa")
        print(lines[-1], flush=True)
    atomic_write(OUT, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
