"""Cost of a perimeter sweep against single solves: the paper's three perimeters of each zone,
swept (each point continued from the last) and solved independently from rest, with the model the
scene analysis picks (the sector) and with the whole tube.

Target (issue 3): a sweep over the three perimeters costs at most 1.6 single solves.
Run:  python benchmarks/bench_sweep.py     (writes validation/out/bench_sweep.txt; about 2 minutes)
"""

import time
from pathlib import Path

import compfem as cf
from compfem.atomic import atomic_write
from compfem.execution import avoid_huge_page_stalls
from compfem.knit import PAPER_PERIMETERS_MM
from compfem.paper import machine_label
from compfem.warmup import load_kernels


def main():
    avoid_huge_page_stalls()
    load_kernels()
    lines = [f"machine: {machine_label()}", "after a warm-up solve that loads the compiled kernels"]
    for zone, model in (("ankle", "auto"), ("calf", "auto"), ("ankle", "full"), ("calf", "full")):
        fabric = cf.Fabric.paper(zone)
        perimeters = PAPER_PERIMETERS_MM[zone]
        singles = []
        for C in perimeters:
            t = time.perf_counter()
            res = cf.solve(fabric, cf.Cylinder(C), extrapolate="linear", model=model)
            singles.append(time.perf_counter() - t)
        t = time.perf_counter()
        sw = cf.sweep(fabric, perimeters, extrapolate="linear", progress=False, model=model)
        total = time.perf_counter() - t
        mean_single = sum(singles) / len(singles)
        its = [r["newton_iterations"] for r in sw.rows]
        lines.append(f"{zone} ({res.report['model']['kind']} model): sweep {'/'.join(f'{c:g}' for c in perimeters)} mm in {total:.2f} s "
                     f"(Newton iterations {its}); single solves {', '.join(f'{s:.2f}' for s in singles)} s; "
                     f"sweep = {total / mean_single:.2f} mean single solves (target <= 1.6)")
    text = "\n".join(lines)
    print(text)
    atomic_write(Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_sweep.txt", text + "\n")


if __name__ == "__main__":
    main()
