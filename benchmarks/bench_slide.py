"""Speed of the explicit slide: the paper's ankle and calf meshes and a textile engineer's design with a
stiffening yarn (the case whose stable step used to be set while the yarn was still slack), each pulled
onto its leg and settled. For each: the estimate printed before stepping, the steps and wall time, the
mass scaling chosen for the target time step, the peak kinetic / strain energy during the pull and
the band mean against the static whole-tube solve. Target for the paper ankle: at most 120 s.
Writes validation/out/bench_slide.txt.

Run alone (nothing else on the machine):  python benchmarks/bench_slide.py
"""

import time
from pathlib import Path

import compfem as cf
from compfem.atomic import atomic_write
from compfem.execution import avoid_huge_page_stalls
from compfem.paper import machine_label
from compfem.warmup import load_kernels

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_slide.txt"
TARGET_S = 120.0
#: the design of a first user's day: P0 160 mm, Cd 1.3 /mm, 1.2 mm, Hencky E 0.03 MPa, nu 0.2, and a
#: yarn slack below 5 % strain that stiffens to 0.38 N per unit strain at 120 %
USER_YARN = cf.YarnCurve((0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2),
                         (0, 0, 0.004, 0.015, 0.03, 0.046, 0.064, 0.084, 0.105, 0.128, 0.153, 0.18, 0.212, 0.25),
                         source="the user's yarn (bench_slide.py)")
CASES = {
    "paper ankle": (cf.Fabric.paper("ankle"), 230.0),
    "paper calf": (cf.Fabric.paper("calf"), 370.0),
    "user design": (cf.Fabric(cf.Zone(160.0, 1.3, thickness_mm=1.2, name="user design"), shell=cf.Hencky(0.03, 0.2),
                              yarn=USER_YARN), 240.0),
}


def main():
    avoid_huge_page_stalls()
    load_kernels()
    lines = [f"machine: {machine_label()}"]
    for name, (fabric, perimeter) in CASES.items():
        estimate = []
        t = time.perf_counter()
        res = cf.slide(fabric, cf.Cylinder(perimeter), progress=False, log=estimate.append)
        total = time.perf_counter() - t
        r = res.report
        static = cf.solve(fabric, cf.Cylinder(perimeter), model="full")
        verdict = f"; target <= {TARGET_S:g} s: " + ("met" if total <= TARGET_S else "MISSED") if name == "paper ankle" else ""
        lines += [
            "",
            f"{name} at {perimeter:g} mm: {r['n_dofs']} DOFs ({r['counts']['elements']} elements, "
            f"{r['counts']['connectors']} connectors)",
            f"  before stepping: {estimate[0].removeprefix('slide: ')}",
            f"  steps {r['steps']} (estimated {r['estimated_steps']}), time step {r['time_step_s']:.3g} s (smallest "
            f"{r['min_time_step_s']:.3g} s), {r['physical_time_s']:.3f} s simulated, {r['contact_updates']} contact "
            f"update(s); mass scaling {r['mass_scaling']:.4g} ({r['mass_scaling_source']})",
            f"  peak kinetic / strain energy during the pull {r['peak_kinetic_over_strain_energy_during_pull']:.3f}; "
            f"at the end {r['kinetic_over_strain_energy']:.1e}",
            f"  wall time {total:.1f} s (estimated {r['estimated_wall_time_s']:.0f} s; "
            f"{1e3 * total / r['steps']:.1f} ms per step){verdict}",
            f"  band mean {res.mean_pressure_kpa:.4f} kPa, static (whole tube) {static.mean_pressure_kpa:.4f} kPa, "
            f"difference {100 * (res.mean_pressure_kpa / static.mean_pressure_kpa - 1):+.3f} %",
        ]
        print("\n".join(lines[-6:]), flush=True)
    atomic_write(OUT, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
