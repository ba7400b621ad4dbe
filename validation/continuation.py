"""Where natural-parameter continuation struggles and arc-length does not: measured.

Three fabrics (a small ring-course tube, P0 60 mm, Cd 1 /mm, 40 mm long, paper shell):
  shell only (Hencky, no inlay), a yarn with a force plateau, a yarn with a softening segment.
For each: (1) inflation by internal pressure (load control) with pseudo-arclength and with
natural-parameter continuation in the pressure, (2) a sweep of leg perimeter (the stocking
problem: displacement control by the rigid leg), natural continuation as in `cf.sweep`.
Writes validation/out/continuation.md and continuation.png.

Run:  python validation/continuation.py     (about 2 minutes)
"""

import time
from pathlib import Path

import numpy as np

import compfem as cf
from compfem.atomic import atomic_write
from compfem.inflation import inflate
from compfem.hoop import polygon_pressure_kpa
from compfem.paper import machine_label
from compfem.sweep import arclength_sweep, sweep

OUT = Path(__file__).resolve().parent / "out"
ZONE = cf.Zone(60.0, 1.0, length_mm=40.0, helices=0)
PLATEAU = cf.YarnCurve([0, 0.1, 0.2, 0.5, 0.6, 1.5], [0, 0.04, 0.05, 0.05, 0.06, 0.2], source="plateau 0.2-0.5")
SOFTENING = cf.YarnCurve([0, 0.1, 0.2, 0.35, 0.5, 0.7, 1.5], [0, 0.04, 0.06, 0.045, 0.04, 0.06, 0.2],
                         source="softening 0.2-0.5")
CASES = {
    "shell only (Hencky)": (cf.Fabric(ZONE, yarn=None), 4.0, np.arange(70.0, 251.0, 10.0)),
    "yarn with a plateau": (cf.Fabric(ZONE, yarn=PLATEAU), 1.8, np.arange(62.0, 109.0, 3.0)),
    "yarn with a softening segment": (cf.Fabric(ZONE, yarn=SOFTENING), 1.8, np.arange(62.0, 109.0, 3.0)),
}


def describe_events(events):
    return "; ".join(f"{e['kind']} at p {e['load']:.4g} kPa (stretch {e['hoop_stretch']:.3f}, "
                     f"{e['negative_eigenvalues']} neg. eig.)" for e in events[:4]) or "none"


def main():
    lines = ["# Continuation: which cases need arc-length", "",
             f"Machine: {machine_label()}. Written by `python validation/continuation.py` on {time.strftime('%Y-%m-%d')}.", "",
             f"Tube: P0 {ZONE.initial_perimeter_mm:g} mm, Cd {ZONE.course_density_per_mm:g} /mm, {ZONE.length_mm:g} mm long, "
             "ring courses, axial DOFs held. Stretch = band hoop stretch; negative eigenvalues from the inertia of the "
             "tangent (symmetric LU).", ""]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5))
    for col, (name, (fabric, max_stretch, perimeters)) in enumerate(CASES.items()):
        arc = inflate(fabric, max_stretch=max_stretch, progress=False)
        nat_note = ""
        try:
            nat = inflate(fabric, method="natural", max_load_kpa=1.3 * float(arc.load_kpa.max()), load_steps=40,
                          progress=False)
            nat_note = (f"reached {nat.load_kpa[-1]:.4g} kPa; largest stretch jump between points "
                        f"{nat.largest_stretch_jump:.3f} (a snap across the path, no warning)")
        except cf.ConvergenceError as exc:
            nat = None
            nat_note = f"stopped: {exc}"
        t = time.perf_counter()
        sw = sweep(fabric, perimeters, progress=False)
        sweep_time = time.perf_counter() - t
        conv = [r for r in sw.rows if r["converged"] and r["contact"]]
        worst = max((abs(r["mean_pressure_kpa"] / polygon_pressure_kpa(fabric, r["perimeter_mm"]) - 1) for r in conv),
                    default=0.0)
        unstable = [r["perimeter_mm"] for r in conv if r["uniform_state_stable"] is False]
        leg_arc = arclength_sweep(fabric, float(perimeters[0]) + 2.0, float(perimeters[-1]), progress=False)
        lines += [f"## {name}", "",
                  f"- **Inflation, arc-length**: {len(arc.load_kpa) - 1} steps, {arc.newton_iterations} Newton iterations, "
                  f"{arc.factorisations} factorisations, {arc.wall_time_s:.1f} s; ended: {arc.stopped}. "
                  f"Events: {describe_events(arc.events)}. Largest error against the exact uniform path "
                  f"{arc.max_error_kpa:.2e} kPa (of p_max {arc.load_kpa.max():.4g} kPa).",
                  f"- **Inflation, load control** (40 increments to 1.3 p_max, halved on failure): {nat_note}"
                  + ("" if nat is None else f"; {nat.newton_iterations} Newton iterations, {nat.wall_time_s:.1f} s") + ".",
                  f"- **Leg-perimeter sweep** ({perimeters[0]:g}-{perimeters[-1]:g} mm, {len(perimeters)} points, natural "
                  f"continuation): {sum(r['converged'] for r in sw.rows)}/{len(sw.rows)} converged, "
                  f"{sum(r['newton_iterations'] or 0 for r in sw.rows)} Newton iterations, {sweep_time:.1f} s; largest "
                  f"deviation from the discretised tube's exact uniform state {worst:.1e}; uniform state flagged unstable (hoop tangent < 0) at "
                  + (f"{min(unstable):g}-{max(unstable):g} mm." if unstable else "no point."),
                  f"- **Leg perimeter as the arc-length parameter** (`cf.arclength_sweep`, from {perimeters[0] + 2:g} mm): "
                  f"{len(leg_arc.perimeter_mm) - 1} steps, {leg_arc.newton_iterations} Newton iterations, "
                  f"{leg_arc.wall_time_s:.1f} s, last point {leg_arc.perimeter_mm[-1]:.1f} mm; ended: {leg_arc.stopped}.", ""]
        ax = axes[0, col]
        ax.plot(arc.hoop_stretch, arc.exact_load_kpa, "k-", lw=1, label="exact uniform state")
        ax.plot(arc.hoop_stretch, arc.load_kpa, "o", ms=3, label="arc-length")
        if nat is not None:
            ax.plot(nat.hoop_stretch, nat.load_kpa, "x", ms=4, label="load control")
        for e in arc.events:
            ax.axvline(e["hoop_stretch"], color="r" if e["kind"] == "bifurcation" else "g", lw=0.6, ls=":")
        ax.set_title(f"{name}: inflation", fontsize=9)
        ax.set_xlabel("hoop stretch")
        ax.set_ylabel("pressure (kPa)")
        ax.legend(fontsize=7)
        ax = axes[1, col]
        P = [r["perimeter_mm"] for r in conv]
        ax.plot(P, [r["laplace_pressure_kpa"] for r in conv], "k-", lw=1, label="hoop balance")
        ax.plot(P, [r["mean_pressure_kpa"] for r in conv], "o", ms=3, label="sweep (FE)")
        if unstable:
            ax.axvspan(min(unstable), max(unstable), color="r", alpha=0.1, label="hoop tangent < 0")
        ax.set_title(f"{name}: on a leg", fontsize=9)
        ax.set_xlabel("leg perimeter (mm)")
        ax.set_ylabel("pressure (kPa)")
        ax.legend(fontsize=7)
    lines += ["## Reading", "",
              "- On a rigid leg the perimeter prescribes the hoop stretch: the pressure-perimeter path has no limit point, so",
              "  natural continuation in the perimeter (`cf.sweep`) passes plateaus, softening and the falling Hencky hoop",
              "  force. Where the hoop tangent dN/dlambda < 0 the uniform state is unstable (it can localise round the",
              "  frictionless leg); the sweep keeps to the uniform branch and flags the rows `uniform_state_stable: false`.",
              "- Under a prescribed pressure (load control) the same fabrics have limit points; load control stops there",
              "  (or jumps across a plateau without warning) and the arc-length path goes round them, reports them and",
              "  stops at the first bifurcation rather than wander onto a localised branch.",
              "- On a plateau the uniform path is not unique (the courses can take different stretches at one pressure):",
              "  the inertia toggles between 0 and 1 negative eigenvalue at a string of limit points and the arc-length",
              "  path drifts off the uniform state (its error column above); on a leg the same yarn is harmless.", ""]
    fig.tight_layout()
    OUT.mkdir(exist_ok=True)
    fig.savefig(OUT / "continuation.png", dpi=110)
    plt.close(fig)
    atomic_write(OUT / "continuation.md", "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
