"""Speed of the static solve: the paper ankle at 230 mm from rest, with the whole-tube model and
with the screw-periodic sector chosen by default, against one scipy splu of a 32k-DOF Q1 Laplacian
measured in the same run (targets: whole tube <= 4 factorisations' worth, the sector <= 0.1 of that).
All three are best-of-N wall times: this machine's speed varies by tens of percent from run to run.

Run:  python benchmarks/bench_static.py
"""

import time
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as spla
import skfem
from skfem.models.poisson import laplace

import compfem as cf
from compfem.atomic import atomic_write
from compfem.execution import avoid_huge_page_stalls
from compfem.paper import machine_label
from compfem.warmup import load_kernels

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_static.txt"


def splu_reference_s(repeats=3):
    """Best-of wall time (s) of splu on a 32k-DOF Q1 Laplacian (Dirichlet boundary removed)."""
    m = skfem.MeshQuad.init_tensor(np.linspace(0, 1, 180), np.linspace(0, 1, 180))
    basis = skfem.Basis(m, skfem.ElementQuad1())
    A = laplace.assemble(basis)
    inner = basis.complement_dofs(basis.get_dofs())
    A = A[inner][:, inner].tocsc()
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        spla.splu(A)
        best = min(best, time.perf_counter() - t)
    return best, A.shape[0]


def solve_timed(model, repeats=1):
    """(best wall time s, Result) of cf.solve for the ankle at 230 mm from rest, model build included."""
    best, res = float("inf"), None
    for _ in range(repeats):
        t = time.perf_counter()
        res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0), model=model)
        best = min(best, time.perf_counter() - t)
    return best, res


def main():
    avoid_huge_page_stalls()
    warm = load_kernels()
    ref, n_ref = splu_reference_s()
    lines = [f"machine: {machine_label()}", f"reference: splu of {n_ref}-DOF Q1 Laplacian  {ref:.3f} s (best of 3)",
             f"warm-up: a small tube solved first to load the compiled kernels ({warm:.2f} s)"]
    for model, repeats, target in (("full", 3, 4.0), ("auto", 5, 0.4)):
        total, res = solve_timed(model, repeats)
        r = res.report
        lines += [
            f"{r['model']['kind']:>6s}: ankle 230 mm from rest, {r['n_dofs']} DOFs  {total:.3f} s "
            f"(model build included{', best of %d' % repeats if repeats > 1 else ''}; {r['newton_iterations']} Newton "
            f"iterations, {r['al_updates']} multiplier updates, {r['preconditioner_setups']} preconditioner set-ups, "
            f"{r['krylov_iterations']} PCG iterations; started from: {r['seed']})",
            f"        ratio {total / ref:.2f} factorisations' worth (target <= {target:g}: "
            f"{'met' if total / ref <= target else 'MISSED'}); pressure {res.mean_pressure_kpa:.4f} kPa "
            f"(Laplace {res.laplace_pressure_kpa:.4f} kPa)",
        ]
    print("\n".join(lines))
    atomic_write(OUT, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
