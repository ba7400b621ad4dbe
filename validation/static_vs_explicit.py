"""Explicit sliding (the paper's procedure) against the static equilibrium, for the six paper cases.

Each case: the static solve (Newton + augmented-Lagrangian contact) and the explicit slide over the
conical lead-in with the default options (cf.slide), both on the paper's refine-1 mesh. The table
gives both band means, their difference, and the explicit run's steps, time step and wall time;
a figure shows the band-mean histories against the static values. Calf 410 mm needs the yarn
curve extrapolated slightly (as in `compfem paper`).

Run:  python validation/static_vs_explicit.py   (writes validation/out/static_vs_explicit.md, .json, .png;
      about 10 minutes on the 2-core machine)
"""

import json
import sys
import time
from pathlib import Path

import compfem as cf
from compfem.atomic import atomic_write
from compfem.knit import PAPER_PERIMETERS_MM
from compfem.paper import machine_label
from compfem.plots import _pyplot
from compfem.solvers.explicit import slide

OUT = Path(__file__).resolve().parent / "out"
TOLERANCE = 0.02  # the bound on |explicit / static - 1|


def run_case(zone, perimeter_mm):
    fabric = cf.Fabric.paper(zone)
    model = cf.Model(fabric)
    extrapolate = "linear" if (zone, perimeter_mm) == ("calf", 410.0) else None
    t = time.perf_counter()
    static = cf.solve(fabric, cf.Cylinder(perimeter_mm), extrapolate=extrapolate, model=model)
    static_s = time.perf_counter() - t
    explicit = slide(fabric, cf.Cylinder(perimeter_mm), extrapolate=extrapolate, model=model, progress="auto")
    r = explicit.report
    row = {
        "zone": zone, "perimeter_mm": perimeter_mm, "static_kpa": static.mean_pressure_kpa,
        "explicit_kpa": explicit.mean_pressure_kpa,
        "difference": explicit.mean_pressure_kpa / static.mean_pressure_kpa - 1.0,
        "static_s": static_s, "steps": r["steps"], "time_step_s": r["time_step_s"],
        "min_time_step_s": r["min_time_step_s"], "physical_time_s": r["physical_time_s"],
        "contact_updates": r["contact_updates"], "penetration_mm": r["penetration_mm"],
        "kinetic_over_strain_energy": r["kinetic_over_strain_energy"], "max_pull_force_n": r["max_pull_force_n"],
        "explicit_s": r["wall_time_s"], "dofs": r["n_dofs"], "extrapolated": explicit.extrapolated,
    }
    return row, explicit.history


def table(rows):
    lines = [
        "# Explicit slide against the static equilibrium",
        "",
        f"machine: {machine_label()}",
        "",
        "Both on the paper's mesh (refine 1), band mean over the central 30 mm. Explicit defaults: pull "
        "200 mm/s over a 20 mm cone (tip 0.8 x the fabric radius) onto the 70 mm cylinder, areal density "
        "200 g/m^2 x mass scaling 100, damping 2 x critical of the breathing mode, penalty factor 1 with "
        "Uzawa updates after settling to a penetration <= 1e-4 R.",
        "",
        "| zone | perimeter mm | static kPa | explicit kPa | difference | steps | dt s | simulated s "
        "| contact updates | penetration mm | KE/SE | max pull force N | explicit wall s | static wall s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['zone']} | {r['perimeter_mm']:g}{' (extrap.)' if r['extrapolated'] else ''} | "
            f"{r['static_kpa']:.4f} | {r['explicit_kpa']:.4f} | {100 * r['difference']:+.3f} % | {r['steps']} | "
            f"{r['time_step_s']:.3g} | {r['physical_time_s']:.3f} | {r['contact_updates']} | "
            f"{r['penetration_mm']:.2e} | {r['kinetic_over_strain_energy']:.1e} | {r['max_pull_force_n']:.2f} | "
            f"{r['explicit_s']:.1f} | {r['static_s']:.1f} |")
    worst = max(abs(r["difference"]) for r in rows)
    lines += ["", f"Largest |difference|: {100 * worst:.3f} % (bound {100 * TOLERANCE:g} %): "
              + ("PASS" if worst <= TOLERANCE else "FAIL")]
    return "\n".join(lines) + "\n"


def figure(rows, histories, path):
    plt = _pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(11, 6), sharey="row")
    for ax, row, h in zip(axes.ravel(), rows, histories):
        ax.plot(h.time_s, h.band_pressure_kpa, lw=1, label="explicit")
        ax.axhline(row["static_kpa"], color="k", ls="--", lw=0.8, label="static")
        ax.axvline(h.pull_end_s, color="0.6", ls=":", lw=0.8)
        ax.set_title(f"{row['zone']} {row['perimeter_mm']:g} mm: {100 * row['difference']:+.2f} %", fontsize=9)
        ax.set_xlabel("time (s)")
    axes[0, 0].set_ylabel("band mean (kPa)")
    axes[1, 0].set_ylabel("band mean (kPa)")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    rows, histories = [], []
    for zone in ("ankle", "calf"):
        for P in PAPER_PERIMETERS_MM[zone]:
            row, history = run_case(zone, P)
            rows.append(row)
            histories.append(history)
            print(f"{zone} {P:g} mm: static {row['static_kpa']:.4f}, explicit {row['explicit_kpa']:.4f} kPa "
                  f"({100 * row['difference']:+.3f} %), {row['steps']} steps, {row['explicit_s']:.1f} s", flush=True)
            atomic_write(OUT / "static_vs_explicit.json", json.dumps({"machine": machine_label(), "rows": rows}, indent=1))
    atomic_write(OUT / "static_vs_explicit.md", table(rows))
    figure(rows, histories, OUT / "static_vs_explicit.png")
    print(table(rows))
    return 0 if max(abs(r["difference"]) for r in rows) <= TOLERANCE else 1


if __name__ == "__main__":
    sys.exit(main())
