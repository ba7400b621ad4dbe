"""Sparse direct solvers on the preconditioner's own blocks (issue 19): the blocks the block-PCG factorises
(captured at the last preconditioner set-up of three solves: the paper ankle on a 1.3 ellipse, whose
radial and circumferential unknowns form one coupled block; the 359k-DOF calf tube's circumferential
block; the 1.0M-DOF calf tube's), factorised and solved by SuperLU (scipy, what compfem uses) and by
each candidate that is installed: cholespy (CHOLMOD), pypardiso (MKL PARDISO, at 1 and 2 threads),
python-mumps. Per solver and block: factorisation s, one solve ms, the process's CPU / wall during the
factorisation, the resident memory it added, and the residual. Writes validation/out/bench_solvers.txt.

Run alone:  python benchmarks/bench_solvers.py [--skip-1m]
            (pip install cholespy pypardiso python-mumps first to compare them; missing ones are listed)
"""

import argparse
import ctypes
import gc
import os
import time
from pathlib import Path

import numpy as np
import psutil
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import compfem as cf
from compfem.atomic import atomic_write
from compfem.execution import avoid_huge_page_stalls
from compfem.paper import machine_label
from compfem.solvers import linear
from compfem.warmup import load_kernels

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_solvers.txt"


def captured_blocks(fabric, leg, **options):
    """The diagonal blocks of the last preconditioner set-up of a solve, and their kinds."""
    seen = []
    original = linear.BlockSolver._factor_blocks

    def capture(self, K):
        K = K.tocsr()
        seen.append([K[g][:, g].tocsr() for g in self.groups])
        return original(self, K)

    linear.BlockSolver._factor_blocks = capture
    try:
        cf.solve(fabric, leg, model="full", extrapolate="linear", **options)
    finally:
        linear.BlockSolver._factor_blocks = original
    return [b for b in seen[-1] if linear._diagonal_dominance(b) < linear.JACOBI_DOMINANCE]  # the factorised ones


def superlu(B):
    f = spla.splu(B.tocsc(), **linear.SUPERLU_SYMMETRIC)
    return f.solve


def cholespy_solver(B):
    from cholespy import CholeskySolverD, MatrixType

    C = B.tocoo()
    f = CholeskySolverD(B.shape[0], C.row.astype(np.int32), C.col.astype(np.int32), C.data, MatrixType.COO)

    def solve(b):
        x = np.zeros_like(b)
        f.solve(np.ascontiguousarray(b), x)
        return x

    return solve


def pardiso_solver(threads):
    def factor(B):
        import pypardiso

        ctypes.CDLL(pypardiso.pardiso_wrapper.PyPardisoSolver().libmkl._name).MKL_Set_Num_Threads(ctypes.c_int(threads))
        s = pypardiso.PyPardisoSolver(mtype=-2)  # real symmetric indefinite (the tangent is not always definite)
        upper = sp.triu(B, format="csr")
        upper.sort_indices()
        s.factorize(upper)

        def solve(b):
            s.set_phase(33)
            return s._call_pardiso(upper, np.ascontiguousarray(b, dtype=float).reshape(-1, 1)).ravel()

        return solve

    return factor


def mumps_solver(B):
    import mumps

    ctx = mumps.Context()
    ctx.set_matrix(B.tocsr(), symmetric=True)
    ctx.factor()
    return ctx.solve


CANDIDATES = {"SuperLU (scipy)": (superlu, None), "cholespy (CHOLMOD)": (cholespy_solver, "cholespy"),
              "PARDISO 1 thread": (pardiso_solver(1), "pypardiso"), "PARDISO 2 threads": (pardiso_solver(2), "pypardiso"),
              "MUMPS": (mumps_solver, "mumps")}


def measure(name, factor, B):
    gc.collect()
    proc = psutil.Process()
    rss = proc.memory_info().rss
    b = np.random.default_rng(0).standard_normal(B.shape[0])
    wall, cpu = time.perf_counter(), time.process_time()
    solve = factor(B)
    factor_s, factor_cpu = time.perf_counter() - wall, time.process_time() - cpu
    added_mb = (proc.memory_info().rss - rss) / 2**20
    solve(b)
    t = time.perf_counter()
    for _ in range(5):
        x = solve(b)
    solve_ms = 1e3 * (time.perf_counter() - t) / 5
    residual = np.linalg.norm(B @ x - b) / np.linalg.norm(b)
    return (f"  {name:20s} factor {factor_s:7.2f} s (cores {factor_cpu / factor_s:.2f}), solve {solve_ms:7.1f} ms, "
            f"+{added_mb:6.0f} MB, residual {residual:.1e}")


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--skip-1m", action="store_true", help="leave the 1.0M-DOF tube out")
    args = parser.parse_args(argv)
    avoid_huge_page_stalls()
    load_kernels()
    cases = [("paper ankle on a 1.3 ellipse (coupled radial-circumferential block)",
              cf.Fabric.paper("ankle"), cf.EllipticCylinder(230.0, 1.3)),
             ("calf tube, 359k DOFs (circumferential block)",
              cf.Fabric(cf.Zone(196.0, 1.067, length_mm=200.0, name="calf"), refine=2), cf.Cylinder(370.0))]
    if not args.skip_1m:
        cases.append(("calf tube, 1.0M DOFs (circumferential block)",
                      cf.Fabric(cf.Zone(196.0, 1.067, length_mm=140.0, name="calf"), refine=4), cf.Cylinder(370.0)))
    missing = []
    for _, (_, module) in CANDIDATES.items():
        if module and module not in missing:
            try:
                __import__(module)
            except (ImportError, OSError):
                missing.append(module)
    lines = [f"machine: {machine_label()}", f"not installed (not compared): {', '.join(missing) or 'none'}", ""]
    for title, fabric, leg in cases:
        blocks = captured_blocks(fabric, leg)
        for B in blocks:
            lines.append(f"{title}: {B.shape[0]} unknowns, {B.nnz} entries")
            print(lines[-1], flush=True)
            for name, (factor, module) in CANDIDATES.items():
                if module in missing:
                    continue
                if name.startswith("SuperLU") and B.shape[0] > linear.DIRECT_LIMIT:
                    lines.append(f"  (compfem takes AMG, not SuperLU, above {linear.DIRECT_LIMIT} unknowns)")
                try:
                    lines.append(measure(name, factor, B))
                except Exception as exc:  # noqa: BLE001 - a candidate that fails is reported, not fatal
                    lines.append(f"  {name:20s} failed: {type(exc).__name__}: {exc}")
                print(lines[-1], flush=True)
    atomic_write(OUT, "\n".join(lines) + "\n")


if __name__ == "__main__":
    os.environ.setdefault("MKL_THREADING_LAYER", "GNU")
    main()
