"""A probe on the paper ankle, as a ratio to the splu yardstick of bench_static.py measured in the same run:
the ankle at 240 mm as a 100 mm section with a rigid lens 50 mm across and 1 mm thick at its middle,
whole tube from rest (issue 16's target: <= 20 splu-equivalents). Writes validation/out/bench_probe.txt.

Run alone:  python benchmarks/bench_probe.py
"""

import time
from pathlib import Path

from bench_static import splu_reference_s

import compfem as cf
from compfem.atomic import atomic_write
from compfem.execution import avoid_huge_page_stalls
from compfem.paper import machine_label
from compfem.warmup import load_kernels

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_probe.txt"
TARGET = 20.0


def main():
    avoid_huge_page_stalls()
    load_kernels()
    reference, n = splu_reference_s()
    paper = cf.Fabric.paper("ankle")
    z = paper.zone
    fabric = cf.Fabric(cf.Zone(z.initial_perimeter_mm, z.course_density_per_mm, length_mm=100.0, name="ankle"),
                       shell=paper.shell, yarn=paper.yarn)
    leg = cf.Probe(diameter_mm=50.0, thickness_mm=1.0).on(cf.Cylinder(240.0), fabric)
    t = time.perf_counter()
    res = cf.solve(fabric, leg)
    t = time.perf_counter() - t
    ratio = t / reference
    text = "\n".join([
        f"machine: {machine_label()}", f"yardstick: splu of the {n}-DOF paper-ankle block, {reference:.3f} s", "",
        f"ankle 240 mm, 100 mm section, rigid probe 50 mm x 1 mm, whole tube from rest: {res.report['n_dofs']} DOFs, "
        f"{t:.1f} s = {ratio:.1f} splu-equivalents (target <= {TARGET:g}: {'met' if ratio <= TARGET else 'MISSED'}); "
        f"{res.report['newton_iterations']} Newton iterations, {res.report['preconditioner_setups']} preconditioner set-ups",
        f"  reading {res.probe_reading_kpa:.4f} kPa, band mean without the footprint {res.mean_pressure_kpa:.4f} kPa",
    ]) + "\n"
    atomic_write(OUT, text)
    print(text, end="")


if __name__ == "__main__":
    main()
