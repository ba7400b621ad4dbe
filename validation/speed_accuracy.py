"""The speed-accuracy trade, measured: both paper zones at their average perimeter, varying the
fabric refinement, the Newton and contact tolerances and the number of continuation steps.

Error is the relative error of the band mean pressure against the continuum hoop balance (Laplace)
and against the finest model (refine 4, default tolerances). Tight tolerances are run at refine 1
only: there they change the band mean by less than 1e-6, while at refine 2 (calf) and 4 (ankle) a
tight solve had not finished after 9 and 19 minutes (Newton near its round-off floor). Writes a table and a Pareto plot
(time against error) to validation/out/, and the figures of the named quality presets.

Run:  python validation/speed_accuracy.py [--max-refine 4]     (about 20-30 minutes at refine 4)
"""

import argparse
import json
import time
from pathlib import Path

import compfem as cf
from compfem.atomic import atomic_write
from compfem.knit import PAPER_PERIMETERS_MM
from compfem.paper import machine_label
from compfem.solvers.options import PRESETS

OUT = Path(__file__).resolve().parent / "out"
TOLERANCES = {"loose": dict(rtol=1e-5, gap_rtol=1e-3), "default": dict(rtol=1e-8, gap_rtol=1e-6),
              "tight": dict(rtol=1e-10, gap_rtol=1e-8)}
STEPS = {"1 step": dict(initial_step=1.0), "2 steps": dict(initial_step=0.5, max_step=0.5),
         "4 steps": dict(initial_step=0.25, max_step=0.25)}


def run(zone, refine, tol, steps):
    fabric = cf.Fabric.paper(zone, refine=refine)
    C = PAPER_PERIMETERS_MM[zone][1]
    t = time.perf_counter()
    res = cf.solve(fabric, cf.Cylinder(C), **TOLERANCES[tol], **STEPS[steps])
    wall = time.perf_counter() - t
    return {"zone": zone, "refine": refine, "tolerance": tol, "steps": steps, "dofs": res.report["n_dofs"],
            "p_kpa": res.mean_pressure_kpa, "std_kpa": res.std_pressure_kpa, "laplace_kpa": res.laplace_pressure_kpa,
            "newton": res.report["newton_iterations"], "time_s": wall}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-refine", type=int, default=4)
    ap.add_argument("--from-json", action="store_true",
                    help="re-write the tables and plot from the rows of the last run (validation/out/speed_accuracy.json)")
    args = ap.parse_args()
    if args.from_json:
        saved = json.loads((OUT / "speed_accuracy.json").read_text())
        write(saved["rows"], sorted({r["refine"] for r in saved["rows"]}), saved["machine"], saved["date"])
        return
    refines = [r for r in (1, 2, 4) if r <= args.max_refine]
    plan = []
    for zone in ("ankle", "calf"):
        for tol in TOLERANCES:
            for steps in STEPS:
                plan.append((zone, 1, tol, steps))
        for refine in refines[1:]:
            for tol in ("loose", "default"):
                plan.append((zone, refine, tol, "1 step"))
    rows = []
    for k, item in enumerate(plan, 1):
        try:
            rows.append(run(*item))
        except cf.ConvergenceError as exc:
            print(f"[{k}/{len(plan)}] {item}: did not converge: {exc}", flush=True)
            continue
        r = rows[-1]
        print(f"[{k}/{len(plan)}] {item}: {r['p_kpa']:.6f} kPa, {r['newton']} its, {r['time_s']:.1f} s", flush=True)
    write(rows, refines, machine_label(), time.strftime("%Y-%m-%d"))


def write(rows, refines, machine, date):
    """Errors against the finest model; the table, the presets' figures, the JSON and the plot."""
    finest = {z: next(r for r in rows if r["zone"] == z and r["refine"] == refines[-1] and r["tolerance"] == "default")
              for z in ("ankle", "calf")}
    for r in rows:
        r["err_laplace"] = (r["p_kpa"] - r["laplace_kpa"]) / r["laplace_kpa"]
        r["err_finest"] = (r["p_kpa"] - finest[r["zone"]]["p_kpa"]) / finest[r["zone"]]["p_kpa"]
    lines = ["# Speed against accuracy", "",
             f"Machine: {machine}. Written by `python validation/speed_accuracy.py` on {date}.",
             f"Average perimeters (ankle {PAPER_PERIMETERS_MM['ankle'][1]:g} mm, calf {PAPER_PERIMETERS_MM['calf'][1]:g} mm), "
             f"solved from rest. Finest model: refine {refines[-1]}, default tolerances.", "",
             "Tolerances: " + "; ".join(f"{k} = rtol {v['rtol']:g}, gap_rtol {v['gap_rtol']:g}" for k, v in TOLERANCES.items()), "",
             "| zone | refine | tolerance | steps | DOFs | p (kPa) | err vs Laplace | err vs finest | Newton | time (s) |",
             "|---|---:|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['zone']} | {r['refine']} | {r['tolerance']} | {r['steps']} | {r['dofs']} | {r['p_kpa']:.6f} | "
                     f"{r['err_laplace']:+.2e} | {r['err_finest']:+.2e} | {r['newton']} | {r['time_s']:.1f} |")
    presets = {"fast": ("loose", "1 step"), "default": ("default", "1 step"), "accurate": ("tight", "1 step")}
    lines += ["", "## Presets (`quality=`, `--quality`), refine 1", "",
              "| preset | rtol | gap_rtol | load steps | zone | err vs finest | err vs Laplace | Newton | time (s) |",
              "|---|---:|---:|---|---|---:|---:|---:|---:|"]
    for name, (tol, steps) in presets.items():
        options = PRESETS[name]
        assert options.rtol == TOLERANCES[tol]["rtol"] and options.gap_rtol == TOLERANCES[tol]["gap_rtol"]
        assert options.initial_step == STEPS[steps]["initial_step"]
        for r in rows:
            if r["refine"] == 1 and r["tolerance"] == tol and r["steps"] == steps:
                lines.append(f"| {name} | {TOLERANCES[tol]['rtol']:g} | {TOLERANCES[tol]['gap_rtol']:g} | {steps} | "
                             f"{r['zone']} | {r['err_finest']:+.2e} | {r['err_laplace']:+.2e} | {r['newton']} | "
                             f"{r['time_s']:.1f} |")
    OUT.mkdir(exist_ok=True)
    atomic_write(OUT / "speed_accuracy.md", "\n".join(lines) + "\n")
    atomic_write(OUT / "speed_accuracy.json", json.dumps({"machine": machine, "date": date, "rows": rows}, indent=2))
    pareto_plot(rows, OUT / "speed_accuracy.png")
    print(f"wrote {OUT}/speed_accuracy.md, .json, .png")


def pareto_plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    markers = {1: "o", 2: "s", 4: "^"}
    for zone, colour in (("ankle", "C0"), ("calf", "C1")):
        for r in (r for r in rows if r["zone"] == zone and r["err_finest"] != 0.0):  # the finest is the reference
            err = abs(r["err_finest"])
            ax.scatter(r["time_s"], err, marker=markers[r["refine"]], color=colour, s=30)
            ax.annotate(f"{r['tolerance'][0]}{r['steps'][0]}", (r["time_s"], err), fontsize=6, xytext=(3, 2),
                        textcoords="offset points")
    for refine, m in markers.items():
        ax.scatter([], [], marker=m, color="0.4", label=f"refine {refine}")
    ax.scatter([], [], color="C0", label="ankle 230 mm")
    ax.scatter([], [], color="C1", label="calf 370 mm")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("|relative error| vs finest model (refine 4)")
    ax.set_title("speed against accuracy (labels: tolerance l/d/t, steps 1/2/4)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
