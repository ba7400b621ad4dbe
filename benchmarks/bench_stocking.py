"""Whole graduated stockings, as ratios to the splu yardstick of bench_static.py measured in the same run:
the four-zone thigh stocking (gallery.thigh_stocking) on its axisymmetric profile as a one-column screw
sector; its four-zone inverse design on the sector; the paper's two-zone stocking on its size-M profile
as a sector and as the whole tube (the measured difference at B and C decides where the sector is used);
a two-zone stocking (ankle 140-220, calf 220-400 mm, coarse: 32 550 DOFs) on the MakeHuman leg followed
along its centreline, from rest; last, the paper stocking on an elliptic profile (aspect 1.3, no sector)
from rest, with its peak memory (the longest case: one run spent 50 minutes in it without finishing). Issue 15's targets: sector stocking <= 2 splu-equivalents, sector
design <= 10, whole stocking on the MakeHuman leg <= 150. A case that does not converge is reported as
such with its wall time. Writes validation/out/bench_stocking.txt.

Run alone:  python benchmarks/bench_stocking.py
"""

import resource
import time
from pathlib import Path

from bench_static import splu_reference_s

import compfem as cf
from compfem import gallery
from compfem.atomic import atomic_write
from compfem.design import design
from compfem.errors import ConvergenceError
from compfem.execution import avoid_huge_page_stalls
from compfem.paper import machine_label
from compfem.units import mmhg_to_kpa
from compfem.warmup import load_kernels

OUT = Path(__file__).resolve().parent.parent / "validation" / "out" / "bench_stocking.txt"
TARGET_SECTOR = 2.0
TARGET_DESIGN = 10.0
TARGET_SCANNED = 150.0


def verdict(value, target):
    return f"(target <= {target:g}: {'met' if value <= target else 'MISSED'})"


def timed(fn):
    t = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - t


class Record(list):
    """The output's lines, rewritten to OUT after every case (marked incomplete until the last): a run that
    is cut short keeps the figures it measured."""

    def append(self, line):
        super().append(line)
        atomic_write(OUT, "\n".join(self + ["(run incomplete: later cases not reached yet)"]) + "\n")


def main():
    avoid_huge_page_stalls()
    load_kernels()
    reference, n = splu_reference_s()
    lines = Record([f"machine: {machine_label()}", f"yardstick: splu of the {n}-DOF paper-ankle block, {reference:.3f} s", ""])

    thigh, thigh_leg = gallery.thigh_stocking(), gallery.thigh_leg()
    cf.solve(thigh, thigh_leg, points_mm=gallery.THIGH_POINTS_MM)  # warm the kernels' caches
    res, t = timed(lambda: cf.solve(thigh, thigh_leg, points_mm=gallery.THIGH_POINTS_MM))
    points = res.points()
    lines.append(f"thigh stocking, 4 zones, sector ({res.report['n_dofs']} DOFs; whole tube {3 * thigh.mesh.n_nodes} DOFs): "
                 f"{t:.2f} s = {t / reference:.1f} splu-equivalents {verdict(t / reference, TARGET_SECTOR)}")
    lines.append("  points: " + ", ".join(f"{k} {v['mean_pressure_mmhg']:.2f} mmHg" for k, v in points.items()))
    targets = {k: mmhg_to_kpa(v) for k, v in dict(B=27, C=19, E=13, G=10).items()}
    found, t = timed(lambda: design(thigh, thigh_leg, targets, points_mm=gallery.THIGH_POINTS_MM))
    lines.append(f"thigh stocking, four-zone inverse design (B 27, C 19, E 13, G 10 mmHg) on the sector: {found.solves} FE "
                 f"solves, {t:.2f} s = {t / reference:.1f} splu-equivalents {verdict(t / reference, TARGET_DESIGN)}; "
                 "errors " + ", ".join(f"{k} {100 * e:+.2f} %" for k, e in found.margins.items()))

    paper, leg = gallery.paper_stocking(), gallery.paper_size_leg()
    at = {"B": 120.0, "C": 330.0}
    sector, ts = timed(lambda: cf.solve(paper, leg, points_mm=at))
    whole, tw = timed(lambda: cf.solve(paper, leg, points_mm=at, model="full"))
    lines.append(f"paper stocking on its size-M profile: sector {sector.report['n_dofs']} DOFs {ts:.2f} s, whole tube "
                 f"{whole.report['n_dofs']} DOFs {tw:.1f} s = {tw / reference:.0f} splu-equivalents (seed "
                 f"{whole.report['seed']})")
    for name in at:
        a, b = sector.points()[name]["mean_pressure_kpa"], whole.points()[name]["mean_pressure_kpa"]
        lines.append(f"  {name}: sector {a:.4f} kPa, whole {b:.4f} kPa, difference {100 * (a / b - 1):+.3f} %")

    scanned = cf.ScannedLeg.from_file(cf.legs.MAKEHUMAN_LEFT_LEG, centreline=True)
    two = cf.Stocking([cf.StockingZone("ankle", 140.0, 220.0, 148.0, 0.5), cf.StockingZone("calf", 220.0, 400.0, 240.0, 0.4)])
    t = time.perf_counter()
    try:
        res = cf.solve(two, scanned, points_mm={"B": 160.0, "C": 375.0}, max_load_cuts=4)
        t = time.perf_counter() - t
        lines.append(f"two-zone stocking on the MakeHuman leg (centreline), whole tube from rest: {res.report['n_dofs']} DOFs, "
                     f"{t:.1f} s = {t / reference:.0f} splu-equivalents {verdict(t / reference, TARGET_SCANNED)}")
        lines.append("  points: " + ", ".join(f"{k} {v['mean_pressure_kpa']:.4f} kPa (hoop {v['hoop_reference_kpa']:.4f})"
                                             for k, v in res.points().items()))
    except ConvergenceError as exc:
        t = time.perf_counter() - t
        lines.append(f"two-zone stocking on the MakeHuman leg (centreline), whole tube from rest, {3 * two.mesh.n_nodes} DOFs: "
                     f"DID NOT CONVERGE after {t:.0f} s (4 load cuts allowed): {exc}")
    ellipse = cf.LegProfile(leg.heights_mm, leg.girths_mm, aspect_ratio=1.3)
    res, t = timed(lambda: cf.solve(paper, ellipse, points_mm=at))
    peak_gib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
    lines.append(f"paper stocking on the elliptic (1.3) profile, whole tube from rest: {res.report['n_dofs']} DOFs, "
                 f"{t:.1f} s = {t / reference:.0f} splu-equivalents, peak memory of this process {peak_gib:.2f} GiB")
    lines.append("  points: " + ", ".join(f"{k} {v['mean_pressure_kpa']:.4f} kPa (spread {v['std_pressure_kpa']:.3f})"
                                         for k, v in res.points().items()))
    text = "\n".join(lines) + "\n"
    atomic_write(OUT, text)
    print(text, end="")


if __name__ == "__main__":
    main()
