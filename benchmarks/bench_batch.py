"""Batches on Dask (issue 17), on this machine: the same 40 whole-tube solves (the paper ankle at 230 mm,
course densities 1.2 to 1.6 per mm, model = "full") run serially in this process and on a LocalCluster of
2 worker processes with one thread each (target: speed-up >= 1.7); the per-task cost of 200 scenes below
P0 (no solve; target <= 20 ms of a worker's time per task); each worker's resident memory after the
batch; the 40 solves again on workers with Dask's default environment (its nanny's
MALLOC_TRIM_THRESHOLD_, which compfem's local cluster leaves out). The splu yardstick of bench_static.py is measured in the same run. Writes
validation/out/bench_batch.txt.

Run alone:  python benchmarks/bench_batch.py      (about 2 minutes)
"""

import time
from pathlib import Path

import dask
import numpy as np
from bench_static import splu_reference_s

import compfem as cf
from compfem.atomic import atomic_write
from compfem.batch import connect, worker_memory_mb
from compfem.execution import avoid_huge_page_stalls
from compfem.paper import machine_label
from compfem.warmup import load_kernels

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_batch.txt"
WORKERS = 2
SPEEDUP_TARGET = 1.7
OVERHEAD_TARGET_MS = 20.0


def plan(densities, perimeter_mm, model="full"):
    return cf.Plan(base={"zone": {"preset": "ankle"}, "leg": {"perimeter_mm": perimeter_mm}, "solver": {"model": model}},
                   vary={"zone.course_density_per_mm": [float(d) for d in densities]})


def main():
    avoid_huge_page_stalls()
    load_kernels()
    reference, n = splu_reference_s()
    solves = plan(np.linspace(1.2, 1.6, 40), 230.0)
    trivial = plan(np.linspace(1.2, 1.6, 200), 100.0, model="auto")  # the leg inside the relaxed tube: no solve
    t = time.perf_counter()
    serial = cf.batch(solves, "serial", progress=False)
    serial_s = time.perf_counter() - t
    t = time.perf_counter()
    client, close = connect(None, WORKERS)  # compfem's local cluster
    try:
        start_s = time.perf_counter() - t
        t = time.perf_counter()
        parallel = cf.batch(solves, client, progress=False)
        parallel_s = time.perf_counter() - t
        memory = worker_memory_mb(client)
        t = time.perf_counter()
        small = cf.batch(trivial, client, progress=False)
        trivial_s = time.perf_counter() - t
    finally:
        close()
    client, close = connect(None, WORKERS, environ=dask.config.get("distributed.nanny.pre-spawn-environ"))
    try:  # the same on Dask's own default environment
        t = time.perf_counter()
        cf.batch(solves, client, progress=False)
        default_s = time.perf_counter() - t
    finally:
        close()
    assert set(serial["status"]) == set(parallel["status"]) == set(small["status"]) == {"ok"}
    same = np.max(np.abs(parallel["mean_pressure_kpa"].to_numpy() / serial["mean_pressure_kpa"].to_numpy() - 1))
    speedup = serial_s / parallel_s
    per_task_ms = 1e3 * trivial_s * WORKERS / len(small)
    in_task_ms = 1e3 * small["wall_time_s"].mean()
    lines = [
        f"machine: {machine_label()}", f"yardstick: splu of the {n}-DOF paper-ankle block, {reference:.3f} s", "",
        f"40 whole-tube solves (paper ankle at 230 mm, course density 1.2 to 1.6 per mm: {int(parallel['n_dofs'].min())} "
        f"to {int(parallel['n_dofs'].max())} DOFs):",
        f"  serial in this process (kernels on every core): {serial_s:.1f} s = {serial_s / reference:.0f} splu-equivalents",
        f"  LocalCluster, {WORKERS} workers x 1 thread: {parallel_s:.1f} s = {parallel_s / reference:.0f} splu-equivalents "
        f"(+ {start_s:.1f} s to start the cluster)",
        f"  speed-up {speedup:.2f} (target >= {SPEEDUP_TARGET}: {'met' if speedup >= SPEEDUP_TARGET else 'MISSED'}); "
        f"with the cluster's start {serial_s / (parallel_s + start_s):.2f}; largest difference from the serial "
        f"pressures {same:.1e}",
        "  resident memory per worker after it: " + ", ".join(f"{mb:.0f} MB" for mb in memory.values()),
        f"  the same on workers with Dask's default environment (MALLOC_TRIM_THRESHOLD_=65536): {default_s:.1f} s "
        f"({default_s / parallel_s:.2f} x compfem's local cluster)",
        "",
        f"{len(small)} scenes below P0 (no solve) on the same cluster: {trivial_s:.2f} s, {per_task_ms:.1f} ms of a worker's "
        f"time per task = {per_task_ms / 1e3 / reference:.3f} splu-equivalents (target <= {OVERHEAD_TARGET_MS:g} ms: "
        f"{'met' if per_task_ms <= OVERHEAD_TARGET_MS else 'MISSED'}); {in_task_ms:.1f} ms of it inside the task",
    ]
    text = "\n".join(lines) + "\n"
    atomic_write(OUT, text)
    print(text, end="")


if __name__ == "__main__":
    main()
