"""The soft leg's speed, as ratios to the splu yardstick of bench_static.py measured in the same run
(issue 18's targets: the soft paper ankle with a tissue mesh fine enough for 1 % in the band mean <= 300
splu-equivalents, the reduction <= 20: on the paper's circular leg the exact one is axisymmetric), and the tissue mesh's speed-accuracy trade: the
plane-strain section at 32, 64, 128 and 192 elements round and the 3-D body at three meshes, each against
its finest. Writes validation/out/bench_soft_leg.txt.

Run alone:  python benchmarks/bench_soft_leg.py   (about 12 minutes here)
"""

import time
from pathlib import Path

from bench_static import splu_reference_s

import compfem as cf
from compfem.atomic import atomic_write
from compfem.execution import avoid_huge_page_stalls
from compfem.paper import machine_label
from compfem.warmup import load_kernels

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_soft_leg.txt"
TARGETS = {"3d": 300.0, "plane-strain": 20.0}


def soft_ankle(model, around=128, radial=6, axial_mm=5.0):
    return cf.SoftLeg(cf.Cylinder(230.0), cf.NeoHookeanTissue(20.0, 0.49), (cf.Bone(0.0, 0.0, 12.0),), model=model,
                      grid=cf.TissueGrid(around, (radial,), axial_mm))


def main():
    avoid_huge_page_stalls()
    load_kernels()
    reference, n = splu_reference_s()
    fabric = cf.Fabric.paper("ankle")
    lines = [f"machine: {machine_label()}", f"yardstick: splu of the {n}-DOF paper-ankle block, {reference:.3f} s", ""]
    t = time.perf_counter()
    axisymmetric = cf.solve(fabric, soft_ankle("axisymmetric"))
    seconds = time.perf_counter() - t
    verdict = "met" if seconds / reference <= TARGETS["plane-strain"] else "MISSED"
    lines += [f"the paper ankle at 230 mm on a soft circular leg (E 20 kPa, nu 0.49, bone 12 mm at the axis), the exact "
              f"axisymmetric reduction (the fabric's sector on the pressed skin, the tissue's plane-strain annulus): band "
              f"mean {axisymmetric.mean_pressure_kpa:.4f} kPa (rigid {axisymmetric.rigid_leg_pressure_kpa:.4f}), indentation "
              f"{axisymmetric.max_indentation_mm:.4f} mm, {axisymmetric.report['tissue']['iterations']} fixed-point iterations, "
              f"{seconds:.2f} s = {seconds / reference:.1f} splu-equivalents (target <= {TARGETS['plane-strain']:g}: {verdict})", ""]
    trade = {}
    for around in (32, 64, 128, 192):
        trade[around] = attempt(fabric, soft_ankle("plane-strain", around))
    finest_n = max(k for k, v in trade.items() if not isinstance(v[1], Exception))
    lines.append("the same scene with the whole tube coupled to a plane-strain section (what an ellipse needs; the fabric "
                 f"has {fabric.mesh.columns} columns round):")
    lines += trade_lines(trade, finest_n, reference, lambda around: f"{around:4d} round x 6 deep")
    lines.append("")
    grids = [(32, 3, 10.0), (64, 3, 10.0), (128, 6, 5.0)]
    solid = {g: attempt(fabric, soft_ankle("3d", *g)) for g in grids}
    finest = grids[-1] if not isinstance(solid[grids[-1]][1], Exception) else None
    lines.append("the same scene on the 3-D body (hexahedra, around x deep x axial size):")
    lines += trade_lines(solid, finest, reference, lambda g: f"{g[0]:4d} x {g[1]} x {g[2]:g} mm")
    if finest is not None:
        best = solid[finest][1].mean_pressure_kpa
        within = [g for g in grids if not isinstance(solid[g][1], Exception)
                  and abs(solid[g][1].mean_pressure_kpa / best - 1) <= 0.01]
        coarsest = min(within, key=lambda g: solid[g][0])
        seconds = solid[coarsest][0]
        verdict = "met" if seconds / reference <= TARGETS["3d"] else "MISSED"
        lines.append(f"  the fastest within 1 % of the finest: {coarsest[0]} x {coarsest[1]} x {coarsest[2]:g} mm, "
                     f"{seconds:.1f} s = {seconds / reference:.0f} splu-equivalents (target <= {TARGETS['3d']:g}: {verdict})")
    finish(lines)


def attempt(fabric, leg):
    t = time.perf_counter()
    try:
        res = cf.solve(fabric, leg)
    except cf.ConvergenceError as exc:
        return time.perf_counter() - t, exc
    return time.perf_counter() - t, res


def trade_lines(trade, finest, reference, label):
    best = trade[finest][1].mean_pressure_kpa if finest is not None else float("nan")
    lines = []
    for key, (seconds, res) in trade.items():
        if isinstance(res, Exception):
            lines.append(f"  {label(key)}: DID NOT CONVERGE in {seconds:.1f} s ({res})")
            continue
        tissue = res.report["tissue"]
        lines.append(f"  {label(key)}: band mean {res.mean_pressure_kpa:.4f} kPa ({100 * (res.mean_pressure_kpa / best - 1):+.3f} % "
                     f"of the finest; rigid {res.rigid_leg_pressure_kpa:.4f}), {res.report['n_dofs']} DOFs, "
                     f"{tissue['newton_iterations']} Newton iterations, {seconds:.1f} s = {seconds / reference:.0f} "
                     "splu-equivalents")
    return lines


def finish(lines):
    text = "\n".join(lines) + "\n"
    atomic_write(OUT, text)
    print(text, end="")


if __name__ == "__main__":
    main()
