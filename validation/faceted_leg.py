"""The paper's Fig. 7 (its mesh study): the ankle fabric on a 230 mm leg made of flat facets, the ratio
of facet size to fabric cell size from 1.5:1 to 10:1, against the exact smooth cylinder. Per ratio: the
band mean, and the standard deviation over the whole contact (the paper's error bars) of the nodal and
of the local (one unit cell) pressure. Writes validation/out/faceted_leg.{md,json,png}.

Run:  python validation/faceted_leg.py     (a few minutes: each faceted leg is a whole-tube solve)
"""

import time

import numpy as np

import compfem as cf
from compfem.atomic import atomic_figure
from compfem.execution import avoid_huge_page_stalls
from compfem.results import weighted_mean_std
from compfem.warmup import load_kernels
from study import OUT, write_study

RATIOS = (1.5, 2.5, 4.0, 6.0, 8.0, 10.0)  # facet / fabric cell size, the paper's range
PERIMETER_MM = 230.0


def contact_stats(res):
    """(nodal std, local std) kPa over every node in contact (the paper: over the contact area)."""
    touching = res.contact_pressure_kpa > 0
    nodal = weighted_mean_std(res.contact_pressure_kpa[touching], res.nodal_area_mm2[touching])[1]
    return nodal, res.contact_std_pressure_kpa


def main():
    avoid_huge_page_stalls()
    load_kernels()
    fabric = cf.Fabric.paper("ankle")
    cell = fabric.zone.cell_width_mm
    rows = []
    for ratio in (None, *RATIOS):
        leg = cf.Cylinder(PERIMETER_MM) if ratio is None else cf.FacetedLeg(PERIMETER_MM, ratio * cell)
        t = time.perf_counter()
        res = cf.solve(fabric, leg, model="full")
        nodal_std, local_std = contact_stats(res)
        rows.append({"ratio": ratio, "sides": getattr(leg, "sides", None), "facet_mm": getattr(leg, "side_mm", None),
                     "mean_kpa": res.mean_pressure_kpa, "laplace_kpa": res.laplace_pressure_kpa,
                     "contact_std_nodal_kpa": nodal_std, "contact_std_local_kpa": local_std,
                     "band_max_local_kpa": res.band_max_pressure_kpa, "band_contact_fraction": res.band_contact_fraction,
                     "wall_time_s": time.perf_counter() - t, "newton_iterations": res.report["newton_iterations"]})
        print(rows[-1], flush=True)
    smooth = rows[0]
    lines = [f"Ankle fabric (cell {cell:.3f} mm), leg {PERIMETER_MM:g} mm round, whole tube, frictionless. Facet = the "
             "polygon's side; ratio = facet / fabric cell. std over every node in contact (the paper's error bars), of "
             "the nodal pressure and of the local pressure on one unit cell.", "",
             "| leg | sides | facet mm | band mean kPa | vs smooth | std nodal kPa | std local kPa | band max local kPa "
             "| band contact fraction | s | Newton |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        name = "smooth cylinder" if r["ratio"] is None else f"{r['ratio']:g}:1"
        lines.append(f"| {name} | {r['sides'] or '-'} | {r['facet_mm'] or 0:.3f} | {r['mean_kpa']:.4f} | "
                     f"{r['mean_kpa'] / smooth['mean_kpa'] - 1:+.2%} | {r['contact_std_nodal_kpa']:.3f} | "
                     f"{r['contact_std_local_kpa']:.3f} | {r['band_max_local_kpa']:.3f} | {r['band_contact_fraction']:.2f} | "
                     f"{r['wall_time_s']:.1f} | {r['newton_iterations']} |")
    write_study("faceted_leg", lines, rows)
    atomic_figure(OUT / "faceted_leg.png", lambda path: plot(path, rows))


def plot(path, rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    smooth, faceted = rows[0], rows[1:]
    ratio = np.array([r["ratio"] for r in faceted])
    fig, ax = plt.subplots(figsize=(7, 4.2), layout="constrained")
    ax.errorbar(ratio, [r["mean_kpa"] for r in faceted], yerr=[r["contact_std_local_kpa"] for r in faceted],
                fmt="o-", capsize=3, label="faceted leg: band mean, std of the local pressure over the contact")
    ax.errorbar(ratio + 0.1, [r["mean_kpa"] for r in faceted], yerr=[r["contact_std_nodal_kpa"] for r in faceted],
                fmt="none", capsize=3, color="C1", label="std of the nodal pressure over the contact")
    ax.axhline(smooth["mean_kpa"], color="k", lw=0.9, label=f"smooth cylinder {smooth['mean_kpa']:.3f} kPa")
    ax.set_xlabel("facet size / fabric cell size")
    ax.set_ylabel("contact pressure (kPa)")
    ax.set_title(f"ankle fabric on a {PERIMETER_MM:g} mm faceted leg (the paper's Fig. 7)", fontsize=10)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
