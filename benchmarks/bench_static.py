"""Speed of the static solve: full paper ankle model at 230 mm from rest, against one scipy splu
of a 32k-DOF Q1 Laplacian measured in the same run (the issue's yardstick: <= 8 factorisations).

Run:  python benchmarks/bench_static.py
"""

import time

import numpy as np
import scipy.sparse.linalg as spla
import skfem
from skfem.models.poisson import laplace

import compfem as cf
from compfem.paper import machine_label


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


def main():
    ref, n_ref = splu_reference_s()
    t = time.perf_counter()
    res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0))
    total = time.perf_counter() - t
    r = res.report
    print(f"machine: {machine_label()}")
    print(f"reference: splu of {n_ref}-DOF Q1 Laplacian  {ref:.3f} s")
    print(f"compfem:   ankle 230 mm from rest, {r['n_dofs']} DOFs  {total:.2f} s "
          f"(model build included; {r['newton_iterations']} Newton iterations, {r['factorisations']} block-preconditioner set-ups, "
          f"{r['krylov_iterations']} PCG iterations, {r['al_updates']} multiplier updates, {r['full_factorisations']} full factorisations)")
    print(f"ratio:     {total / ref:.1f} factorisations' worth (target <= 8)")
    print(f"pressure:  {res.mean_pressure_kpa:.4f} kPa (Laplace {res.laplace_pressure_kpa:.4f} kPa)")


if __name__ == "__main__":
    main()
