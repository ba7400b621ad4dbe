"""The circumferential block's preconditioner on a large whole tube: pyamg's own V-cycle against compfem's
compiled cycle (multigrid.VCycle) on the same tangent, its set-up with the prolongation smoother's
spectral-radius estimate and with the row-sum weighting, and SuperLU for scale; then SuperLU's factors
of the radial block against the circumferential one's. The tangent is the last
one a whole-tube solve factorised (the calf zone on the 370 mm leg, as bench_scaling.py); every
preconditioner is timed in PCG on the whole tangent (radial block: its diagonal) to a relative residual of 1e-8.
Writes validation/out/bench_multigrid.txt (another size: bench_multigrid_<size>.txt).

Run:  python benchmarks/bench_multigrid.py [--size 4x140]   (about 3 minutes at 4x140, 1.0M DOFs; 2x200: 359k)
"""

import argparse
import time
from pathlib import Path

import numpy as np
import pyamg
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

import compfem as cf
from compfem import kernels
from compfem.atomic import atomic_write
from compfem.execution import avoid_huge_page_stalls
from compfem.paper import machine_label
from compfem.solvers import linear
from compfem.solvers.multigrid import PROLONGATION_SMOOTHER, VCycle

OUT = Path(__file__).resolve().parent.parent / "validation" / "out"
DEFAULT_SIZE = "4x140"


def last_tangent(refine, length_mm):
    """(K, groups) of the last block set-up of a whole-tube solve."""
    captured = {}
    factor = linear.BlockSolver._factor_blocks

    def capture(self, K):
        captured["K"], captured["groups"] = K.tocsr(), self.groups
        return factor(self, K)

    linear.BlockSolver._factor_blocks = capture
    try:
        fabric = cf.Fabric(cf.Zone(196.0, 1.067, length_mm=length_mm, name="calf"), refine=refine)
        cf.solve(fabric, cf.Cylinder(370.0), model=cf.Model(fabric), extrapolate="linear")
    finally:
        linear.BlockSolver._factor_blocks = factor
    return captured["K"], captured["groups"]


def pcg_with(K, groups, circumferential):
    """(PCG iterations, seconds) on K with the radial block's diagonal and `circumferential` (a function)."""
    radial, around = groups
    inverse_diagonal = 1.0 / K[radial][:, radial].diagonal()

    def precondition(v):
        out = np.empty_like(v)
        out[radial] = inverse_diagonal * v[radial]
        out[around] = circumferential(v[around])
        return out

    b = K @ np.random.default_rng(0).standard_normal(K.shape[0])
    count = [0]
    start = time.perf_counter()
    x, info = spla.cg(K, b, rtol=1e-8, maxiter=1000, M=spla.LinearOperator(K.shape, matvec=precondition),
                      callback=lambda _: count.__setitem__(0, count[0] + 1))
    seconds = time.perf_counter() - start
    assert info == 0, "PCG did not converge"
    return count[0], seconds


def per_apply_ms(apply, v, repeats=5):
    apply(v)
    start = time.perf_counter()
    for _ in range(repeats):
        apply(v)
    return (time.perf_counter() - start) / repeats * 1e3


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", default=DEFAULT_SIZE, help="REFINExLENGTH of the tube (default 4x140: 1.0M DOFs)")
    args = parser.parse_args(argv)
    avoid_huge_page_stalls()
    refine, length = (float(v) for v in args.size.split("x"))
    K, groups = last_tangent(int(refine), length)
    block = K[groups[1]][:, groups[1]].tocsr()
    v = np.random.default_rng(1).standard_normal(block.shape[0])
    lines = ["# The circumferential block's preconditioner", "", f"machine: {machine_label()}", "",
             f"calf tube refine {int(refine)} x {length:g} mm: {K.shape[0]} DOFs, circumferential block {block.shape[0]} "
             f"unknowns, {block.nnz} entries; PCG on the whole tangent to 1e-8 (radial block: its diagonal)", "",
             "| preconditioner | threads | set-up s | one application ms | PCG iterations | PCG s |", "|---|---|---|---|---|---|"]

    def row(name, threads, build):
        with cf.execution(threads=threads), threadpool_limits(limits=1, user_api="blas"):
            kernels.threads()  # pyamg's rows too: numba's pool narrowed to the row's threads
            start = time.perf_counter()
            apply = build()
            setup = time.perf_counter() - start
            its, seconds = pcg_with(K, groups, apply)
            lines.append(f"| {name} | {threads} | {setup:.2f} | {per_apply_ms(apply, v):.1f} | {its} | {seconds:.2f} |")
        print(lines[-1], flush=True)

    spectral = ("jacobi", {"omega": 4.0 / 3.0, "weighting": "diagonal"})
    for threads in (1, 2):
        row("pyamg V-cycle (its default smoothers)", threads, lambda: pyamg.smoothed_aggregation_solver(
            block, B=np.ones((block.shape[0], 1)), symmetry="symmetric", max_coarse=2000,
            coarse_solver="splu").aspreconditioner(cycle="V").matvec)
        row("compiled V-cycle, spectral-radius prolongation", threads, lambda: VCycle(block, smooth=spectral).apply)
        row(f"compiled V-cycle, {PROLONGATION_SMOOTHER[1]['weighting']} weighting (compfem's)", threads,
            lambda: VCycle(block).apply)
    row("SuperLU factors", 1, lambda: linear._splu(block).solve)
    lines.append("")
    for name, group in (("radial", groups[0]), ("circumferential", groups[1])):
        start = time.perf_counter()
        lu = linear._splu(K[group][:, group])
        lines.append(f"SuperLU on the {name} block ({len(group)} unknowns, diagonal dominance "
                     f"{linear._diagonal_dominance(K[group][:, group]):.2f}): {time.perf_counter() - start:.2f} s, "
                     f"{lu.L.nnz + lu.U.nnz} entries in its factors")
        print(lines[-1], flush=True)
    kernels.threads()
    name = "bench_multigrid.txt" if args.size == DEFAULT_SIZE else f"bench_multigrid_{args.size}.txt"
    atomic_write(OUT / name, "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
