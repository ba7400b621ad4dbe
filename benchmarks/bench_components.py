"""Where the whole-tube solve's time goes, piece by piece (the figures behind the README's "Speed"):
the membrane residual and tangent (compiled kernel, into a reused and a fresh array), the radial block's
SuperLU factors against its diagonal as preconditioner, the model build, BLAS threads, numpy's huge-page
advice, and the sector's row-by-row turn that the seed removes. Writes validation/out/bench_components.txt.

Run alone:  python benchmarks/bench_components.py
"""

import contextlib
import time
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as spla

import compfem as cf
from compfem import dofs, kernels
from compfem.atomic import atomic_write
from compfem.contact import RigidContact
from compfem.execution import THP_DEFRAG, avoid_huge_page_stalls
from compfem.paper import machine_label
from compfem.solvers import static
from compfem.solvers.linear import SUPERLU_SYMMETRIC
from compfem.contact import default_penalty
from compfem.solvers.result import nodal_area_on_leg
from compfem.solvers.static import EquilibriumPath
from compfem.system import System
from compfem.units import force_n
from compfem.warmup import load_kernels

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_components.txt"


def best_ms(f, repeats=20):
    """Best-of wall time (ms) of f()."""
    f()
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return 1e3 * best


def pcg_iterations(K, b, inverses, groups):
    """PCG iterations to 1e-6 on K x = b, preconditioned block by block."""
    def apply(v):
        out = np.empty_like(v)
        for g, inverse in zip(groups, inverses):
            out[g] = inverse(v[g])
        return out

    count = [0]
    spla.cg(K, b, rtol=1e-6, maxiter=500, M=spla.LinearOperator(K.shape, matvec=apply),
            callback=lambda _: count.__setitem__(0, count[0] + 1))
    return count[0]


def seed_residual(path, leg, untwist):
    """|R| / |f_contact| of the whole tube at the sector's state, with or without the turn removed."""
    m = path.model
    q, pressure = path.sector_state(leg)
    if not untwist:  # put the sector's row-by-row turn back
        sector = path._sector_path.advance(leg)
        raw = dofs.to_cylindrical(sector.positions_mm)
        q[:, 1] = m.Q[:, 1] + np.angle(np.exp(1j * (raw[:, 1] - m.Q[:, 1])))
    q[m.fixed.reshape(-1, 3)] = m.Q[m.fixed.reshape(-1, 3)]
    x = dofs.to_cartesian(q)
    lam = force_n(pressure, nodal_area_on_leg(m, leg, x))
    contact = RigidContact(leg, lam, 10 * default_penalty(m, 0.5), 0.0, 1e-2 * float(np.median(lam)))
    R, _, scale, _ = System.of_fabric(m, [contact]).evaluate(q, tangent=False)
    return float(np.linalg.norm(R) / scale)


def huge_page_lines(n=20_000_000, repeats=8):
    """Copies of a 160 MB array (the 1.0M-DOF tangent's data) with numpy's huge-page advice on and off:
    on a kernel that compacts memory synchronously for huge pages the advice makes them slow and erratic
    (execution.avoid_huge_page_stalls)."""
    advise = np._core.multiarray
    before = advise._get_madvise_hugepage()
    source = np.ones(n)
    lines = [f"huge-page defrag mode: {THP_DEFRAG.read_text().strip() if THP_DEFRAG.exists() else 'n/a'}"]
    try:
        for on in (True, False):
            advise._set_madvise_hugepage(on)
            times = []
            for _ in range(repeats):
                t = time.perf_counter()
                copy = source.copy()
                times.append(time.perf_counter() - t)
                del copy
            lines.append(f"copy of a {8 * n / 1e6:.0f} MB array, numpy's huge-page advice {'on' if on else 'off'}: "
                         f"{1e3 * min(times):.0f} to {1e3 * max(times):.0f} ms (mean {1e3 * np.mean(times):.0f}, {repeats} copies)")
    finally:
        advise._set_madvise_hugepage(before)
    return lines


def main():
    ankle, leg = cf.Fabric.paper("ankle"), cf.Cylinder(230.0)
    avoid_huge_page_stalls()
    load_kernels()
    lines = [f"machine: {machine_label()}", "paper ankle at 230 mm, whole tube (32 550 DOFs); best-of times", ""]

    path = EquilibriumPath(ankle, model="full", leg=leg)
    path.advance(leg)
    m, (_, q, lam) = path.model, path.state
    x = dofs.to_cartesian(q)
    data, forces = m.zero_data(), np.zeros((m.mesh.n_nodes, 3))
    C = m.cauchy_green(x)
    lines += [
        f"membrane residual alone, numpy (a law written in numpy only): {best_ms(lambda: m.membrane_forces(x)):.1f} ms",
        f"membrane residual alone, compiled (line-search trials): "
        f"{best_ms(lambda: m.assemble_membrane(x, q, None, forces)):.1f} ms",
        f"membrane tangent, compiled (law, pull-back and CSR scatter in one loop): "
        f"{best_ms(lambda: m.assemble_membrane(x, q, data, forces)):.1f} ms into a reused array, "
        f"{best_ms(lambda: m.assemble_membrane(x, q, m.zero_data(), forces)):.1f} ms into a fresh one",
        f"  the membrane law alone through its numpy API: {best_ms(lambda: m.law.evaluate(C, tangent=True)):.1f} ms",
        f"  on {kernels.threads()} threads; one full residual + tangent evaluation: "
        f"{best_ms(lambda: System.of_fabric(m, [RigidContact(leg, lam, 10 * default_penalty(m, 0.5))]).evaluate(q)):.1f} ms",
        f"model build (pattern included): {best_ms(lambda: cf.Model(ankle), repeats=5):.0f} ms",
    ]

    contact = RigidContact(leg, lam, 10 * default_penalty(m, 0.5), 0.0, 1e-2 * float(np.median(lam)))
    R, K, _, _ = System.of_fabric(m, [contact]).evaluate(q)
    groups = [np.flatnonzero(m.free % 3 == c) for c in range(2)]
    blocks = [K[g][:, g].tocsc() for g in groups]
    t = time.perf_counter()
    radial = spla.splu(blocks[0], **SUPERLU_SYMMETRIC)
    t_radial = time.perf_counter() - t
    circumferential = spla.splu(blocks[1], **SUPERLU_SYMMETRIC)
    inverse_diagonal = 1.0 / blocks[0].diagonal()
    lines += [
        f"radial block: SuperLU {1e3 * t_radial:.0f} ms, fill {radial.L.nnz + radial.U.nnz} non-zeros; "
        f"PCG iterations with its factors {pcg_iterations(K, R, [radial.solve, circumferential.solve], groups)}, "
        f"with its diagonal {pcg_iterations(K, R, [lambda v: inverse_diagonal * v, circumferential.solve], groups)}",
    ]

    def whole_solve_s(repeats=3):
        best = np.inf
        for _ in range(repeats):
            t = time.perf_counter()
            cf.solve(ankle, leg, model="full")
            best = min(best, time.perf_counter() - t)
        return best

    held = whole_solve_s()
    one_thread = static.one_blas_thread
    static.one_blas_thread = contextlib.nullcontext
    try:
        free = whole_solve_s()
    finally:
        static.one_blas_thread = one_thread
    lines += [f"whole solve from rest: {held:.2f} s with BLAS held to one thread, {free:.2f} s with BLAS free", ""]

    lines += huge_page_lines() + [""]
    for zone, perimeter in (("ankle", 230.0), ("calf", 370.0)):
        fabric, leg = cf.Fabric.paper(zone), cf.Cylinder(perimeter)
        path = EquilibriumPath(fabric, model="full", leg=leg)
        sector = EquilibriumPath(fabric, model="sector").advance(leg)
        raw = dofs.to_cylindrical(sector.positions_mm)
        turn = np.angle(np.exp(1j * (raw[:, 1] - path.model.Q[:, 1])))
        rows = path.model.mesh.node_rows
        slope = np.polyfit(rows, turn, 1)[0]
        lines.append(f"{zone} {perimeter:g} mm: the sector turns {slope:.3g} rad per element row "
                     f"({slope * path.model.mesh.element_rows:.3g} rad over the tube's {path.model.mesh.element_rows} rows); "
                     f"the whole tube's seed residual |R|/|f| {seed_residual(path, leg, False):.2f} with that turn, "
                     f"{seed_residual(path, leg, True):.2f} without")
    print("\n".join(lines))
    atomic_write(OUT, "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
