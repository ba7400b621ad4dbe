"""Speed of the explicit slide: the full paper ankle mesh pulled onto the 230 mm leg and settled
(the issue's target: at most 120 s on the 2-core machine). Prints steps, time step and wall time,
and writes validation/out/bench_slide.txt.

Run alone (nothing else on the machine):  python benchmarks/bench_slide.py
"""

import time
from pathlib import Path

import compfem as cf
from compfem.atomic import atomic_write
from compfem.paper import machine_label

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_slide.txt"


def main():
    fabric = cf.Fabric.paper("ankle")
    t = time.perf_counter()
    res = cf.slide(fabric, cf.Cylinder(230.0))
    total = time.perf_counter() - t
    r = res.report
    static = cf.solve(fabric, cf.Cylinder(230.0), model="full")
    lines = [
        f"machine: {machine_label()}",
        f"explicit slide, paper ankle at 230 mm: {r['n_dofs']} DOFs ({r['counts']['nodes']} nodes, "
        f"{r['counts']['elements']} elements, {r['counts']['connectors']} connectors)",
        f"steps {r['steps']}, time step {r['time_step_s']:.3g} s (smallest {r['min_time_step_s']:.3g} s), "
        f"{r['physical_time_s']:.3f} s simulated (pull ends at {r['pull_end_s']:.3f} s), "
        f"{r['contact_updates']} contact update(s)",
        f"wall time {total:.1f} s ({1e3 * total / r['steps']:.1f} ms per step); target <= 120 s: "
        + ("met" if total <= 120 else "MISSED"),
        f"band mean {res.mean_pressure_kpa:.4f} kPa, static (full model) {static.mean_pressure_kpa:.4f} kPa, "
        f"difference {100 * (res.mean_pressure_kpa / static.mean_pressure_kpa - 1):+.3f} %",
    ]
    print("\n".join(lines))
    atomic_write(OUT, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
