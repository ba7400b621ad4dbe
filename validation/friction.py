"""Friction in the donning path: does Coulomb friction between fabric and leg change the pressure at B and C?

The paper's two-zone stocking (examples/scenes/paper_stocking.toml: ankle and calf zones on the size-M
profile leg, B at 120 mm, C at 330 mm) is grown onto its leg by the static solver's load path (the leg
scaled about its axis from where it touches the relaxed stocking to its own size, in steps of at most a
tenth, the stick/slip anchors carried from step to step) with mu = 0, 0.2, 0.4, 0.6, the paper's axial
DOFs held. Coarse: COLUMNS needles round the leg instead of the knit's 217 (so that the four solves fit
the shared 2-core machine; the hoop balance does not depend on it). Per mu: the pressure at B and C, the
pressure profile p(z) and the axial tension along the stocking (the internal axial force carried across
each course row, from the fabric's own nodal forces: the tension that balances the leg's axial forces),
the stick / slip counts and the leg's total friction force. Then the one-zone explicit slide (the paper's
hand-pull procedure; cf.slide takes one zone) of the ankle zone, knitted SLIDE_LENGTH_MM long, onto a 230 mm
cylinder 20 mm longer, with mu = 0 and 0.4: the settled band mean and the peak pull force.

Run:  python validation/friction.py   (writes validation/out/friction.md, .json, .png; prints its wall time)
"""

import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import compfem as cf
from compfem.atomic import atomic_write
from compfem.knit import paper_zone
from compfem.paper import machine_label
from compfem.plots import _pyplot
from compfem.solvers.explicit import slide
from compfem.system import System

OUT = Path(__file__).resolve().parent / "out"
SCENE = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "paper_stocking.toml"
COLUMNS = 54
MUS = (0.0, 0.2, 0.4, 0.6)
SLIDE_MUS = (0.0, 0.4)
SLIDE_LENGTH_MM = 36.0  # the slide's ankle tube: the 30 mm band and 3 mm each side (the paper's is 50 mm)


def axial_tension(result):
    """(mean height mm, axial force N, axial tension N/mm of girth) across each course row boundary: minus the
    sum of the fabric's own axial nodal forces dE/dz over the nodes at or below the row (the elements wholly
    below a section add none; what is left is the pull of the fabric above it)."""
    model = cf.Model(result.fabric)
    q = model.coordinates(result.positions_mm)
    part = System.of_fabric(model).fabric_part(q)
    f_z = part.cartesian_forces_n[:, 2] + sum((g[:, 2] for g in part.generalised), np.zeros(len(q)))
    rows = model.mesh.node_rows
    order = np.unique(rows)
    per_row = np.bincount(np.searchsorted(order, rows), f_z, minlength=len(order))
    force = -np.cumsum(per_row)[:-1]
    z = result.positions_mm[:, 2]
    height = np.array([z[rows == r].mean() for r in order])
    between = 0.5 * (height[:-1] + height[1:])
    girth = np.array([result.leg.girth_mm(h) for h in between])
    return between, force, force / girth


def static_case(scene, mu):
    t = time.perf_counter()
    res = cf.solve(scene, friction=mu) if mu else cf.solve(scene)
    wall = time.perf_counter() - t
    points = res.points()
    profile = res.profile()
    height, force, tension = axial_tension(res)
    r = res.report
    row = {"mu": mu, "wall_time_s": wall, "n_dofs": r["n_dofs"], "model": r["model"]["kind"], "steps": r["steps"],
           "newton_iterations": r["newton_iterations"], "al_updates": r["al_updates"],
           **{f"p_{k}_kpa": v["mean_pressure_kpa"] for k, v in points.items()},
           **{f"hoop_{k}_kpa": v["hoop_reference_kpa"] for k, v in points.items()},
           "max_axial_tension_n_per_mm": float(np.max(np.abs(tension)))}
    if mu:
        f = r["friction"]
        row.update(stick=f["stick"], slip=f["slip"], hoop_friction_n=f["hoop_force_n"], axial_friction_n=f["axial_force_n"],
                   normal_force_n=f["normal_force_n"])
    curves = {"height_mm": profile["height_mm"].tolist(), "pressure_kpa": profile["mean_pressure_kpa"].tolist(),
              "tension_height_mm": height.tolist(), "axial_force_n": force.tolist(), "axial_tension_n_per_mm": tension.tolist()}
    return row, curves


def resolution_case(scene, **options):
    """The mu = 0.4 solve with another load-step size or slip distance: how far the path's resolution moves B, C."""
    res = cf.solve(scene, friction=0.4, **options)
    points = res.points()
    return {"options": options, "steps": res.report["steps"], "p_B_kpa": points["B"]["mean_pressure_kpa"],
            "p_C_kpa": points["C"]["mean_pressure_kpa"], "hoop_friction_n": res.report["friction"]["hoop_force_n"]}


def slide_case(mu):
    fabric = cf.Fabric(replace(paper_zone("ankle"), length_mm=SLIDE_LENGTH_MM))
    t = time.perf_counter()
    res = slide(fabric, cf.Cylinder(230.0), progress=False, friction=mu, leg_length_mm=SLIDE_LENGTH_MM + 20.0)
    wall = time.perf_counter() - t
    r = res.report
    return {"mu": mu, "band_mean_kpa": res.mean_pressure_kpa, "laplace_kpa": res.laplace_pressure_kpa,
            "max_pull_force_n": r["max_pull_force_n"], "steps": r["steps"], "wall_time_s": wall,
            **({"dissipated_nmm": r["friction"]["dissipated_nmm"], "pull_work_nmm": r["friction"]["pull_work_nmm"]}
               if mu else {})}


def main():
    t0 = time.perf_counter()
    data = cf.scene.read_scene(SCENE)
    data["stocking"]["columns"] = COLUMNS
    scene = cf.scene.build_scene(data)
    rows, curves = [], {}
    for mu in MUS:
        row, curve = static_case(scene, mu)
        rows.append(row)
        curves[mu] = curve
        print(f"static mu {mu:g}: B {row['p_B_kpa']:.5f} kPa, C {row['p_C_kpa']:.5f} kPa ({row['wall_time_s']:.1f} s)", flush=True)
    resolution = [resolution_case(scene, max_step=0.05, initial_step=0.05), resolution_case(scene, friction_slip_mm=0.001)]
    slides = []
    for mu in SLIDE_MUS:
        slides.append(slide_case(mu))
        print(f"slide mu {mu:g}: {slides[-1]['band_mean_kpa']:.5f} kPa ({slides[-1]['wall_time_s']:.1f} s)", flush=True)
    total = time.perf_counter() - t0
    machine = machine_label()
    base = rows[0]
    lines = [
        "# Friction in the donning path: pressure at B and C with mu = 0, 0.2, 0.4, 0.6",
        "",
        f"Machine: {machine}. Total wall time {total:.0f} s (`python validation/friction.py`).",
        "",
        f"The paper's two-zone stocking (examples/scenes/paper_stocking.toml) at {COLUMNS} columns round the leg "
        "(coarse: the knit has 217), the paper's axial DOFs held, grown onto its profile leg by the static load path "
        "(leg scaled about its axis, steps of at most 0.1 of the growth, the friction anchors returned after each "
        "step; regularised Coulomb, elastic slip distance "
        f"{cf.SolverOptions().friction_slip_mm:g} mm).",
        "",
        "| mu | p(B) kPa | change | p(C) kPa | change | stick / slip nodes | leg's hoop friction N | max axial tension N/mm | "
        "model, DOFs | load steps | Newton | AL updates | wall s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        counts = f"{r['stick']} / {r['slip']}" if r["mu"] else "-"
        hoop = f"{r['hoop_friction_n']:.2e}" if r["mu"] else "-"
        lines.append(f"| {r['mu']:g} | {r['p_B_kpa']:.5f} | {100 * (r['p_B_kpa'] / base['p_B_kpa'] - 1):+.4f} % | "
                     f"{r['p_C_kpa']:.5f} | {100 * (r['p_C_kpa'] / base['p_C_kpa'] - 1):+.4f} % | {counts} | {hoop} | "
                     f"{r['max_axial_tension_n_per_mm']:.4f} | {r['model']}, {r['n_dofs']} | {r['steps']} | "
                     f"{r['newton_iterations']} | {r['al_updates']} | {r['wall_time_s']:.1f} |")
    change = max(max(abs(r["p_B_kpa"] / base["p_B_kpa"] - 1), abs(r["p_C_kpa"] / base["p_C_kpa"] - 1)) for r in rows)
    tension_change = max(float(np.max(np.abs(np.array(curves[mu]["axial_tension_n_per_mm"])
                                             - np.array(curves[0.0]["axial_tension_n_per_mm"])))) for mu in MUS)
    lines += [
        "",
        f"**Answer: with the axial DOFs held, friction changes the pressure at B and C by at most "
        f"{100 * change:.3f} % (mu up to 0.6)**, and the axial tension along the stocking by at most "
        f"{tension_change:.2e} N/mm: the literature's negligible effect on pressure holds here. On this path the leg "
        "grows about its axis, so a node in contact moves radially with the leg and hardly slides over it; the "
        "tangential motion friction resists is only the small turn the inlay's torque drives (the leg's hoop "
        "friction force above), and with the axial DOFs held no node can slide along the leg.",
        "",
        "The path's resolution, mu = 0.4 (against its row above): "
        + "; ".join(f"{', '.join(f'{k} = {v:g}' for k, v in c['options'].items())}: {c['steps']} steps, p(B) "
                    f"{c['p_B_kpa']:.6f}, p(C) {c['p_C_kpa']:.6f} kPa, hoop friction {c['hoop_friction_n']:.3e} N"
                    for c in resolution) + ".",
        "",
        "Not measured: the free-axial case (`free_z = \"interior\"`), where the zones could slide along the leg and "
        "friction could hold an axial tension the frictionless stocking relaxes. Its whole-tube solve (60,805 DOFs at "
        f"{COLUMNS} columns) did not finish within 600 s without friction nor within 150 s with mu = 0.4 on this "
        "machine, outside this study's share of it.",
        "",
        f"## The one-zone explicit slide (the paper's hand pull): the ankle zone, {SLIDE_LENGTH_MM:g} mm long, onto a "
        f"230 mm cylinder {SLIDE_LENGTH_MM + 20:g} mm long",
        "",
        "| mu | settled band mean kPa | hoop balance kPa | peak pull force N | friction dissipated N mm | pull work N mm | steps | wall s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in slides:
        energies = (f"{s['dissipated_nmm']:.3f} | {s['pull_work_nmm']:.3f}" if s["mu"]
                    else "- | - (tracked with friction only)")
        lines.append(f"| {s['mu']:g} | {s['band_mean_kpa']:.5f} | {s['laplace_kpa']:.5f} | {s['max_pull_force_n']:.4f} | "
                     f"{energies} | {s['steps']} | {s['wall_time_s']:.1f} |")
    lines += [
        "",
        "The slide prescribes every node's axial motion (as the paper does), so friction's axial part adds to the "
        "pull force (mu x the normal force on the cylinder) and its hoop part only damps the turn; the viscous "
        "regularisation holds no force at rest, so the settled state is the frictionless one. Settled band mean "
        f"with mu = {slides[-1]['mu']:g}: {100 * (slides[-1]['band_mean_kpa'] / slides[0]['band_mean_kpa'] - 1):+.4f} % "
        "against mu = 0.",
        "",
        "![pressure and axial tension along the stocking](friction.png)",
        "",
    ]
    OUT.mkdir(exist_ok=True)
    atomic_write(OUT / "friction.md", "\n".join(lines))
    atomic_write(OUT / "friction.json", json.dumps({"machine": machine, "wall_time_s": total, "columns": COLUMNS,
                                                    "static": rows, "resolution": resolution, "curves": {str(k): v for k, v in curves.items()},
                                                    "slide": slides}))
    plt = _pyplot()
    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    for mu in MUS:
        c = curves[mu]
        a.plot(c["height_mm"], c["pressure_kpa"], label=f"mu = {mu:g}", lw=1.0)
        b.plot(c["tension_height_mm"], c["axial_tension_n_per_mm"], label=f"mu = {mu:g}", lw=1.0)
    a.set_ylabel("course-row pressure (kPa)")
    b.set_ylabel("axial tension (N/mm of girth)")
    b.set_xlabel("height on the leg (mm)")
    a.legend()
    a.set_title(f"two-zone stocking after the leg's growth, {COLUMNS} columns ({machine})", fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "friction.png", dpi=110)
    print(f"wrote {OUT / 'friction.md'} in {total:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
