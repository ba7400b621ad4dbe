"""Time and memory of a whole-tube static solve against its size: the calf zone on the 370 mm leg,
refined and lengthened from about 10k to 1M+ DOFs, each size in its own process (peak RSS per size).
Writes validation/out/scaling.md, scaling.json and scaling.png (log-log, with the fitted exponents).

Run alone:  python benchmarks/bench_scaling.py [--max-dofs N]   (default 1500000: the 1.0M-DOF tube of
            refine 4 x 140 mm and the 1.43M-DOF one of refine 4 x 200 mm included)
Experiment: python benchmarks/bench_scaling.py --size 4x140 --direct-limit 2e6   (SuperLU blocks instead
            of AMG above 400k unknowns; printed only)
"""

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from compfem.atomic import atomic_write
from compfem.paper import machine_label
from compfem.plots import _pyplot

OUT = Path(__file__).resolve().parent.parent / "validation" / "out"
# (refine, length mm): DOFs about 2 x nodes, nodes about 209 refine x (length / 0.937 refine)
SIZES = ((1, 20.0), (1, 50.0), (1, 200.0), (2, 200.0), (4, 140.0), (4, 200.0))

CHILD = r"""
import json, resource, sys, time
import compfem as cf
from compfem.execution import avoid_huge_page_stalls
from compfem.solvers import linear, phases
avoid_huge_page_stalls()
refine, length = int(sys.argv[1]), float(sys.argv[2])
if len(sys.argv) > 3:  # an experiment: another block size above which AMG replaces SuperLU
    for_model = linear.BlockSolver.for_model.__func__
    linear.BlockSolver.for_model = classmethod(
        lambda cls, model, **o: for_model(cls, model, direct_limit=int(float(sys.argv[3])), **o))
fabric = cf.Fabric(cf.Zone(196.0, 1.067, length_mm=length, name="calf"), refine=refine)
t, cpu = time.perf_counter(), time.process_time()
model = cf.Model(fabric)
build = time.perf_counter() - t
res = cf.solve(fabric, cf.Cylinder(370.0), model=model, extrapolate="linear")
r = res.report
print(json.dumps(dict(refine=refine, length_mm=length, dofs=r["n_dofs"], build_s=build, solve_s=r["wall_time_s"],
                      total_s=time.perf_counter() - t, newton=r["newton_iterations"], al_updates=r["al_updates"],
                      preconditioner_setups=r["preconditioner_setups"], krylov=r["krylov_iterations"],
                      seed=r["seed"], pressure_kpa=res.mean_pressure_kpa,
                      laplace_kpa=res.laplace_pressure_kpa,
                      threads=r["threads"], phases=phases.PROCESS.report_since(
                          phases.Phases().snapshot(), time.perf_counter() - t, time.process_time() - cpu),
                      peak_rss_gb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6)))
"""


def fit(x, y):
    """Exponent b of y = a x^b (least squares in log-log)."""
    return float(np.polyfit(np.log(x), np.log(y), 1)[0]) if len(x) >= 2 else float("nan")


PROFILED_DOFS = 300_000  # the sizes whose time is split into phases in the output


def run_size(refine, length, threads, experiment):
    env = {**os.environ, "COMPFEM_THREADS": str(threads)}
    out = subprocess.run([sys.executable, "-c", CHILD, str(refine), str(length)] + experiment,
                         capture_output=True, text=True, env=env)
    if out.returncode:
        print(f"refine {refine}, {length:g} mm, {threads} threads: failed: {out.stderr.strip().splitlines()[-1]}", flush=True)
        return None
    return json.loads(out.stdout.strip().splitlines()[-1])


def profile_lines(rows):
    """The phases of the large solves: wall s and the cores each kept busy (CPU / wall)."""
    names = list(rows[0]["phases"])
    lines = ["| DOFs | threads | total s | " + " | ".join(names) + " |", "|---|---|---|" + "---|" * len(names)]
    for r in rows:
        cells = [f"{p['wall_s']:.1f} s ({p['cpu_s'] / p['wall_s']:.2f})" if p["wall_s"] > 0.05 else f"{p['wall_s']:.2f} s"
                 for p in r["phases"].values()]
        lines.append(f"| {r['dofs']} | {r['threads']} | {r['total_s']:.1f} | " + " | ".join(cells) + " |")
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--max-dofs", type=float, default=1.5e6)
    parser.add_argument("--size", action="append", metavar="REFINExLENGTH",
                        help="only this size (e.g. 4x140; repeatable); the rows are printed, not written")
    parser.add_argument("--threads", default="2,1", help="kernel threads to run the profiled sizes at (default 2,1)")
    parser.add_argument("--direct-limit", type=float,
                        help="experiment: SuperLU blocks up to this many unknowns (printed, not written)")
    args = parser.parse_args(argv)
    sizes = [(int(r), float(L)) for r, L in (s.split("x") for s in args.size)] if args.size else SIZES
    experiment = [str(args.direct_limit)] if args.direct_limit else []
    thread_counts = [int(t) for t in args.threads.split(",")]
    rows = []
    for refine, length in sizes:
        estimate = 2 * 209 * refine * (length / 0.937 * refine)
        if estimate > args.max_dofs:
            continue
        for threads in thread_counts if estimate > PROFILED_DOFS else thread_counts[:1]:
            row = run_size(refine, length, threads, experiment)
            if row is None:
                continue
            rows.append(row)
            print({k: v for k, v in row.items() if k != "phases"}, flush=True)
            if not (args.size or experiment):
                atomic_write(OUT / "scaling.json", json.dumps({"machine": machine_label(), "rows": rows}, indent=1))
    if args.size or experiment:
        print("\n".join(profile_lines(rows)))
        return
    main_rows = [r for r in rows if r["threads"] == thread_counts[0]]
    dofs = np.array([r["dofs"] for r in main_rows], float)
    time_exp = fit(dofs, [r["total_s"] for r in main_rows])
    mem_exp = fit(dofs, [r["peak_rss_gb"] for r in main_rows])
    lines = ["# Whole-tube solve: time and memory against size", "", f"machine: {machine_label()}", "",
             "Calf zone (P0 196 mm, Cd 1.067 /mm) on the 370 mm leg, model='full' from rest (started from the "
             "sector's state), yarn curve extended linearly; "
             "each size in its own process, wall time including the model build; threads: compfem's kernel threads "
             "(COMPFEM_THREADS).", "",
             "| refine | length mm | DOFs | threads | build s | solve s | total s | Newton | AL updates | preconditioner set-ups "
             "| PCG its | seed | peak RSS GB | kPa |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['refine']} | {r['length_mm']:g} | {r['dofs']} | {r['threads']} | {r['build_s']:.1f} | "
                     f"{r['solve_s']:.1f} | {r['total_s']:.1f} | {r['newton']} | {r['al_updates']} | "
                     f"{r['preconditioner_setups']} | {r['krylov']} | {r['seed']} | {r['peak_rss_gb']:.2f} | "
                     f"{r['pressure_kpa']:.4f} |")
    lines += ["", f"Fitted exponents ({thread_counts[0]} threads, log-log least squares): time ~ DOFs^{time_exp:.2f}, "
              f"peak memory ~ DOFs^{mem_exp:.2f}.", "",
              f"Where the time goes above {PROFILED_DOFS} DOFs (every solve of the process, the seeding ones "
              "included; in brackets the cores a phase kept busy, CPU / wall):", ""]
    lines += profile_lines([r for r in rows if r["dofs"] > PROFILED_DOFS])
    atomic_write(OUT / "scaling.md", "\n".join(lines) + "\n")
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog(dofs, [r["total_s"] for r in main_rows], "o-", label=f"wall time (s), slope {time_exp:.2f}")
    ax.loglog(dofs, [r["peak_rss_gb"] for r in main_rows], "s-", label=f"peak memory (GB), slope {mem_exp:.2f}")
    ax.set_xlabel("DOFs")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    fig.savefig(OUT / "scaling.png", dpi=110)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
