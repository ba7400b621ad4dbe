"""What the tissue's give does to the pressure (issues 18 and 31): the paper's zones on soft legs, the tissue
running past the band (two fabric lengths each side, traction-free ends) unless a row says otherwise.

1. One case, every model: the paper's ankle zone on a 230 mm circle (skin radius 36.61 mm) over one bone
   12 mm in radius at the axis, E 20 kPa (the researcher's case of issue 31): the axisymmetric r-z section
   (the default there), the same section confined to the fabric's height with its ends held axially (the
   model before issue 31), plane strain (F_zz = 1) and the 3-D body (TISSUE_3D, coarse: 32 x 3 x 10 mm).
   Beside it the tissue alone under her uniform 2.2 kPa over 50 mm, against her linear axisymmetric FE.
2. Moduli over the published range (E 5, 20, 100 kPa x nu 0.45, 0.49, 0.499) on that circle, axisymmetric.
3. The 1.3 ellipse of 230 mm (not axisymmetric) at E 20 kPa, nu 0.49: the 3-D body against plane strain.
4. The shipped MakeHuman leg at the ankle (z 240 mm, the paper's ankle zone) and the calf (z 380 mm, its
   calf zone) with the idealised tibia and fibula (soft_leg.makehuman_bones), 3-D tissue, E 20 kPa, nu 0.49.
Shi, Ye & Liu (Front. Bioeng. Biotechnol. 2024, 12:1418047) found the tissue's stiffness correlated with the
leg's circumferential displacement but not with the interface pressure: the text says whether we do.

Writes validation/out/soft_leg.{md,json,png} and soft_leg_section.png (pyvista: the MakeHuman ankle's
tissue stress on its middle cross-section). Run: python validation/soft_leg.py (--quick: parts 1 and 2
without the 3-D rows; --section: the MakeHuman ankle's section figure only; --makehuman: the MakeHuman ankle
and calf only, their rows put into soft_leg.md/.json in place of the old ones, and the section figure).
"""

import json
import math
import time

import numpy as np
from study import OUT, write_study

import compfem as cf
from compfem.atomic import atomic_figure
from compfem.paper import machine_label
from compfem.legs import SHIPPED_LEGS
from compfem.legs import makehuman_bones
from compfem.results import BAND_LENGTH_MM
from compfem.tissue import AxisymmetricTissueBody, AxisymmetricTissueMesh, axial_heights_mm

MODULI = [(E, nu) for E in (5.0, 20.0, 100.0) for nu in (0.45, 0.49, 0.499)]
NUS = (0.45, 0.49, 0.499)
TISSUE_3D = cf.TissueGrid(32, (3,), 10.0)
MAKEHUMAN = [("ankle", 240.0), ("calf", 380.0)]
CIRCLE_MM, BONE_MM = 230.0, 12.0
#: the researcher's axisymmetric FE (issue 31): linear elastic, 50 mm band at 2.2 kPa, tissue 150 mm each side,
#: free ends, E 20 kPa, bone 12 mm, skin 36.61 mm: the skin's indentation at the band's centre (mm)
RESEARCHER_MM = {0.45: 1.10, 0.49: 0.83, 0.499: 0.77}
RESEARCHER_CONFINED_MM = {0.45: 0.52, 0.49: 0.107, 0.499: 0.011}


def circle_leg(E, nu, model="auto", grid=None, beyond=None):
    return cf.SoftLeg(cf.Cylinder(CIRCLE_MM), cf.NeoHookeanTissue(E, nu), (cf.Bone(0.0, 0.0, BONE_MM),),
                      model=model, grid=grid, tissue_beyond_mm=beyond)


def ellipse_leg(E, nu, model="auto", grid=None):
    return cf.SoftLeg(cf.EllipticCylinder(230.0, 1.3), cf.NeoHookeanTissue(E, nu), (cf.Bone(0.0, 0.0, BONE_MM),),
                      model=model, grid=grid)


def band_indentation_mm(res):
    """(largest, mean) inward radial displacement (mm) of the skin under the central band."""
    mesh = res.tissue.mesh
    ind = res.skin_indentation_mm
    if mesh.plane_strain:
        return float(ind.max()), float(ind.mean())
    band = res.fabric.mesh.band_nodes(BAND_LENGTH_MM)
    z = res.positions_mm[band, 2]
    zs = mesh.nodes_mm[mesh.skin_nodes, 2]
    under = (zs >= z.min() - 1e-9) & (zs <= z.max() + 1e-9)
    return float(ind[under].max()), float(ind[under].mean())


def row(name, model, res, seconds):
    depth = res.stress_at_depth_kpa()
    rigid = res.rigid
    t = res.report["tissue"]
    peak, mean = band_indentation_mm(res)
    return {"case": name, "model": model, "mean_kpa": res.mean_pressure_kpa, "rigid_mean_kpa": rigid.mean_pressure_kpa,
            "ratio": res.mean_pressure_kpa / rigid.mean_pressure_kpa,
            "min_kpa": res.band_min_pressure_kpa, "max_kpa": res.band_max_pressure_kpa,
            "std_kpa": res.std_pressure_kpa, "rigid_min_kpa": rigid.band_min_pressure_kpa,
            "rigid_max_kpa": rigid.band_max_pressure_kpa, "rigid_std_kpa": rigid.std_pressure_kpa,
            "indentation_mm": res.max_indentation_mm, "band_max_indentation_mm": peak, "band_mean_indentation_mm": mean,
            "hydrostatic_by_depth_kpa": [(d, h) for d, h, _ in depth], "von_mises_by_depth_kpa": [(d, v) for d, _, v in depth],
            "tissue": {k: t[k] for k in ("kind", "tissue_elements", "dofs", "steps", "newton_iterations", "tissue_span_mm",
                                         "beyond_band_mm", "ends", "reach", "band_mm") if k in t},
            "n_dofs": res.report["n_dofs"], "seconds": seconds}


def attempt(rows, name, model, fabric, leg, extra=None, **kw):
    """Solve and append a row (or a did-not-converge row); the result or None."""
    t = time.perf_counter()
    try:
        res = cf.solve(fabric, leg, **kw)
    except (cf.ConvergenceError, cf.InputError) as exc:
        rows.append({"case": name, "model": model, "did_not_converge": str(exc), **(extra or {})})
        res = None
    else:
        rows.append({**row(name, model, res, time.perf_counter() - t), **(extra or {})})
    print(rows[-1]["case"], rows[-1]["model"], f"{rows[-1].get('seconds', float('nan')):.0f} s", flush=True)
    return res


def tissue_alone(nu, p_kpa, beyond_mm=150.0, radial=12):
    """The researcher's load on compfem's r-z tissue alone: 2.2 kPa on the reference skin over 50 mm, the tissue
    beyond_mm past each end (0: confined); the skin's indentation at the band's centre (mm)."""
    skin = CIRCLE_MM / (2 * math.pi)
    depth = skin - BONE_MM
    mesh = AxisymmetricTissueMesh(BONE_MM, skin, [], (radial,), axial_heights_mm(-25.0, 25.0, depth / radial,
                                                                                  beyond_mm, beyond_mm))
    body = AxisymmetricTissueBody(mesh, [cf.NeoHookeanTissue(20.0, nu)], held_ends=beyond_mm == 0)
    u = body.under_band_load(2 * math.pi * skin * 1e-3 * p_kpa, -25.0, 25.0, rtol=1e-8)
    s = mesh.skin_nodes
    return float(-u[s[np.argmin(np.abs(mesh.nodes_mm[s, 2]))], 0])


def main():
    import sys

    quick = "--quick" in sys.argv[1:]
    fabric = cf.Fabric.paper("ankle")
    if "--section" in sys.argv[1:]:  # the MakeHuman ankle's section figure only
        ankle = solve_makehuman(*MAKEHUMAN[0], [])[1]
        if ankle is None:
            raise SystemExit("the MakeHuman ankle did not converge: no section figure")
        return render_section(ankle)
    if "--makehuman" in sys.argv[1:]:  # the MakeHuman rows only, into the file's other (kept) rows
        return rerun_makehuman()
    rows, kept, scans = [], {}, {}
    alone = [{"nu": nu, "researcher_mm": RESEARCHER_MM[nu], "linear_limit_mm": 1e3 * tissue_alone(nu, 2.2e-3),
              "at_2_2_kpa_mm": tissue_alone(nu, 2.2), "confined_mm": 1e3 * tissue_alone(nu, 2.2e-3, beyond_mm=0.0),
              "researcher_confined_mm": RESEARCHER_CONFINED_MM[nu]} for nu in NUS]
    name = f"{TISSUE_3D.around} x {TISSUE_3D.radial[0]} x {TISSUE_3D.axial_size_mm:g} mm"
    circle = f"circle {CIRCLE_MM:g}, E 20 kPa"
    jobs = []  # (what it is, a function solving it) in the order run; the file is rewritten after each
    for nu in NUS:
        jobs.append((("axisymmetric", nu), lambda nu=nu: attempt(rows, f"{circle}, nu {nu:g}", "axisymmetric", fabric,
                                                                  circle_leg(20.0, nu), {"E_kpa": 20.0, "nu": nu, "part": 1})))
        jobs.append((("confined", nu), lambda nu=nu: attempt(rows, f"{circle}, nu {nu:g}", "axisymmetric, confined", fabric,
                                                              circle_leg(20.0, nu, beyond=0.0),
                                                              {"E_kpa": 20.0, "nu": nu, "part": 1})))
    jobs.append((("plane-strain", 0.49), lambda: attempt(rows, f"{circle}, nu 0.49", "plane strain", fabric,
                                                         circle_leg(20.0, 0.49, "plane-strain"),
                                                         {"E_kpa": 20.0, "nu": 0.49, "part": 1})))
    for E, nu in MODULI:
        if E != 20.0:
            jobs.append((None, lambda E=E, nu=nu: attempt(rows, f"circle {CIRCLE_MM:g}, E {E:g} kPa, nu {nu:g}", "axisymmetric",
                                                          fabric, circle_leg(E, nu), {"E_kpa": E, "nu": nu, "part": 2})))
    if not quick:
        jobs.append((("3d", 0.49), lambda: attempt(rows, f"{circle}, nu 0.49", f"3-D {name}", fabric,
                                                   circle_leg(20.0, 0.49, "3d", TISSUE_3D),
                                                   {"E_kpa": 20.0, "nu": 0.49, "part": 1}, max_newton=40)))
        for zone, z in MAKEHUMAN:
            jobs.append((("scan", zone), lambda zone=zone, z=z: solve_makehuman(zone, z, rows)[1]))
        jobs.append((None, lambda: attempt(rows, "ellipse 1.3, E 20 kPa, nu 0.49", f"plane strain {TISSUE_3D.around} x "
                                           f"{TISSUE_3D.radial[0]}", fabric, ellipse_leg(20.0, 0.49, "plane-strain", TISSUE_3D),
                                           {"E_kpa": 20.0, "nu": 0.49, "part": 3})))
        jobs.append((None, lambda: attempt(rows, "ellipse 1.3, E 20 kPa, nu 0.49", f"3-D {name}", fabric,
                                           ellipse_leg(20.0, 0.49, "3d", TISSUE_3D), {"E_kpa": 20.0, "nu": 0.49, "part": 3},
                                           max_newton=40)))
    for k, (key, job) in enumerate(jobs):
        res = job()
        if key is not None and key[0] == "scan":
            scans[key[1]] = res
        elif key is not None:
            kept[key] = res
        if k >= 12:  # after the cheap rows, the file after each solve (the 3-D ones are long)
            report(rows, alone, kept, scans, quick, pending=len(jobs) - k - 1)
    if k < 12:
        report(rows, alone, kept, scans, quick)


def solve_makehuman(zone, z, rows):
    """(zone, the soft MakeHuman leg's result at height z mm with the paper's zone, or None); its row appended."""
    scan = cf.ScannedLeg.from_file(SHIPPED_LEGS / "makehuman_left_leg.ply", fabric_centre_height_mm=z)
    bones = makehuman_bones(scan, z)
    leg = cf.SoftLeg(scan, cf.NeoHookeanTissue(20.0, 0.49), bones, model="3d", grid=TISSUE_3D)
    return zone, attempt(rows, f"MakeHuman {zone} z {z:g} mm (paper {zone} zone), tibia + fibula, E 20 kPa, nu 0.49",
                         f"3-D {TISSUE_3D.around} x {TISSUE_3D.radial[0]} x {TISSUE_3D.axial_size_mm:g} mm",
                         cf.Fabric.paper(zone), leg, {"E_kpa": 20.0, "nu": 0.49, "bones": [vars(b) for b in bones], "part": 4},
                         extrapolate="linear", max_newton=40)


def rerun_makehuman():
    """Solve the MakeHuman ankle and calf again and put their rows into soft_leg.md/.json in place of the old
    ones, each new row labelled with this machine (the other rows, and the figures, as they were)."""
    old = json.loads((OUT / "soft_leg.json").read_text())
    rows, alone = old["rows"]["rows"], old["rows"]["tissue_alone"]
    for r in rows:
        r.setdefault("machine", old["machine"])
    fresh, scans = [], {}
    for zone, z in MAKEHUMAN:
        scans[zone] = solve_makehuman(zone, z, fresh)[1]
        print({k: v for k, v in fresh[-1].items() if k not in ("hydrostatic_by_depth_kpa", "von_mises_by_depth_kpa")},
              flush=True)
    for r in fresh:
        r["machine"] = machine_label()
    first = next((k for k, r in enumerate(rows) if r.get("part") == 4), len(rows))
    rows = [r for r in rows[:first] if r.get("part") != 4] + fresh + [r for r in rows[first:] if r.get("part") != 4]
    here = machine_label()
    report(rows, alone, {}, scans, False, pending=_missing(rows), figures=False, machine=old["machine"],
           note=f"The MakeHuman rows rerun alone (validation/soft_leg.py --makehuman) on {here}"
                + ("." if here == old["machine"] else f"; the other rows as measured on {old['machine']}."))
    if scans["ankle"] is not None:
        render_section(scans["ankle"])


def _missing(rows):
    """How many of the full study's long solves (the circle's 3-D row, the MakeHuman ankle and calf, the
    ellipse's two rows) have no row."""
    long_rows = [r for r in rows if r.get("part") in (3, 4) or (r.get("part") == 1 and r["model"].startswith("3-D"))]
    return max(0, 5 - len(long_rows))


def render_section(ankle):
    from compfem.export import render_tissue_section

    atomic_figure(OUT / "soft_leg_section.png", lambda tmp: render_tissue_section(ankle, tmp))


def _correlations(rows):
    """Per Poisson ratio of the circle's axisymmetric sweep: (nu, corr(log E, band mean indentation),
    corr(log E, soft/rigid), the rows)."""
    out = []
    sweep = [r for r in rows if r.get("part") in (1, 2) and r["model"] == "axisymmetric" and "did_not_converge" not in r]
    for nu in sorted({r["nu"] for r in sweep}):
        same = sorted((r for r in sweep if r["nu"] == nu), key=lambda r: r["E_kpa"])
        if len(same) >= 3:
            logE = np.log([r["E_kpa"] for r in same])
            out.append((nu, float(np.corrcoef(logE, [r["band_mean_indentation_mm"] for r in same])[0, 1]),
                        float(np.corrcoef(logE, [r["ratio"] for r in same])[0, 1]), same))
    return out


def _span(r):
    t = r["tissue"]
    if "tissue_span_mm" not in t:
        return "band only, F_zz = 1"
    below, above = t["beyond_band_mm"]
    return "band only, ends held" if below == above == 0 else f"{below:.0f} / {above:.0f} mm past, free"


def report(rows, alone, kept, scans, quick, pending=0, figures=True, machine=None, note=""):
    lines = ["# Soft leg: the paper's zones on tissue over bone", "",
             "Paper fabrics (ankle P0 148 mm on the circle, the ellipse and the MakeHuman ankle, calf on the MakeHuman calf),",
             "shipped yarn curve; one bone 12 mm in radius at the axis on the circle and the ellipse. The tissue runs two",
             "fabric lengths past each end of the fabric, its ends traction-free (the MakeHuman legs': less, where the tissue",
             "over a bone thins below half its thinnest under the fabric), unless the row says 'confined' (the tissue spans",
             "the fabric only, its ends held axially: the model before issue 31) or plane strain (F_zz = 1, asked for).",
             "Band: the central 30 mm; min/max of the one-cell local pressure. Indentation: inward radial displacement",
             "of the skin under the band (max; mean in brackets).",
             "Stress at depth: hydrostatic (negative: compression) and von Mises, averaged over the elements under the band",
             "at the ring nearest 2 mm below the skin and at the deepest ring.", ""]
    lines += ["## The tissue alone under the researcher's load (issue 31)", "",
              "2.2 kPa over 50 mm on the reference skin (radius 36.61 mm), tissue 150 mm past each end, free, E 20 kPa; the",
              "skin's indentation at the band's centre, mm. Her FE is linear elastic: compfem's r-z section (12 elements",
              "through the depth) at a small load, scaled to 2.2 kPa, is the linear limit; at 2.2 kPa its neo-Hookean law",
              "is stiffer. Confined: the same section held at its ends (plane strain; Lame).", "",
              "| nu | her FE | compfem, linear limit | compfem at 2.2 kPa | confined (linear) | her confined |",
              "|---|---|---|---|---|---|"]
    for a in alone:
        lines.append(f"| {a['nu']:g} | {a['researcher_mm']:.2f} | {a['linear_limit_mm']:.4f} "
                     f"({100 * (a['linear_limit_mm'] / a['researcher_mm'] - 1):+.1f} %) | {a['at_2_2_kpa_mm']:.4f} "
                     f"({100 * (a['at_2_2_kpa_mm'] / a['linear_limit_mm'] - 1):+.1f} % of linear) | {a['confined_mm']:.4f} | "
                     f"{a['researcher_confined_mm']:g} |")
    head = ["| case | model | tissue | mean kPa | rigid kPa | soft/rigid | min..max kPa | indentation mm | "
            "hydrostatic kPa at 2 mm / deepest | von Mises kPa at 2 mm / deepest | DOFs | s |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    titles = {1: "One case, every model: the paper's ankle zone on the 230 mm circle, E 20 kPa",
              2: "Moduli on the circle (axisymmetric)", 3: "The 1.3 ellipse (not axisymmetric), E 20 kPa, nu 0.49",
              4: "The MakeHuman leg, tibia + fibula, E 20 kPa, nu 0.49"}
    for part, title in titles.items():
        these = [r for r in rows if r.get("part") == part]
        if not these:
            continue
        lines += ["", f"## {title}", "", *head]
        for r in these:
            if "did_not_converge" in r:
                lines.append(f"| {r['case']} | {r['model']} | DID NOT CONVERGE: {r['did_not_converge']} |")
                continue
            h, v = r["hydrostatic_by_depth_kpa"], r["von_mises_by_depth_kpa"]
            near = int(np.argmin([abs(d - 2.0) for d, _ in h]))
            lines.append(f"| {r['case']} | {r['model']} | {_span(r)} | {r['mean_kpa']:.4f} | {r['rigid_mean_kpa']:.4f} | "
                         f"{r['ratio']:.4f} | {r['min_kpa']:.3f}..{r['max_kpa']:.3f} | "
                         f"{r['band_max_indentation_mm']:.3f} ({r['band_mean_indentation_mm']:.3f}) | "
                         f"{h[near][1]:.3f} / {h[-1][1]:.3f} | {v[near][1]:.3f} / {v[-1][1]:.3f} | {r['n_dofs']} | "
                         f"{r['seconds']:.0f} |")
    one = {r["model"]: r for r in rows if r.get("part") == 1 and r.get("nu") == 0.49 and "did_not_converge" not in r}
    axi = one.get("axisymmetric")
    if axi:
        lines.append("")
        for model, r in one.items():
            if model != "axisymmetric":
                lines.append(f"nu 0.49, {model} against the axisymmetric section: band mean {r['mean_kpa']:.4f} against "
                             f"{axi['mean_kpa']:.4f} kPa ({100 * (r['mean_kpa'] / axi['mean_kpa'] - 1):+.2f} %), largest "
                             f"indentation under the band {r['band_max_indentation_mm']:.3f} against "
                             f"{axi['band_max_indentation_mm']:.3f} mm ({100 * (r['band_max_indentation_mm'] / axi['band_max_indentation_mm'] - 1):+.0f} %).")
    ell = {r["model"].split(" ")[0]: r for r in rows if r.get("part") == 3 and "did_not_converge" not in r}
    if "3-D" in ell and "plane" in ell:
        s, p = ell["3-D"], ell["plane"]
        lines.append(f"Ellipse: plane strain against the 3-D body: band mean {p['mean_kpa']:.4f} against {s['mean_kpa']:.4f} "
                     f"kPa ({100 * (p['mean_kpa'] / s['mean_kpa'] - 1):+.2f} %), largest indentation under the band "
                     f"{p['band_max_indentation_mm']:.3f} against {s['band_max_indentation_mm']:.3f} mm.")
    if quick:
        lines.insert(1, "Quick run (--quick): without the 3-D rows and the MakeHuman legs.")
    elif pending:
        lines.insert(1, f"Partial: {pending} of the study's solves are not in this file (the file is rewritten after each "
                        "3-D solve; order: the circle's 3-D row, the MakeHuman ankle and calf, the ellipse's two rows).")
    lines.append("")
    for nu, c_ind, c_p, same in _correlations(rows):
        ratio = np.array([r["ratio"] for r in same])
        ind = np.array([r["band_mean_indentation_mm"] for r in same])
        moduli = ", ".join(f"{r['E_kpa']:g}" for r in same)
        lines.append(f"nu {nu:g}, E {moduli} kPa (circle, axisymmetric): correlation of log E with the band's mean "
                     f"skin indentation {c_ind:+.3f}, with the soft/rigid band mean {c_p:+.3f}; the band mean moves by "
                     f"{100 * (ratio.max() - ratio.min()):.2f} % of the rigid leg's while the indentation spans "
                     f"{ind.min():.3f}..{ind.max():.3f} mm ({ind.max() / max(ind.min(), 1e-12):.0f} x).")
    lines.append("Shi et al. 2024: the tissue's stiffness correlated with the circumferential displacement, not with the "
                 "interface pressure.")
    if note:
        lines.insert(1, note)
    write_study("soft_leg", lines, {"tissue_alone": alone, "rows": rows}, machine=machine)
    if not figures:
        return
    plot(kept, scans.get("ankle"))
    if scans.get("ankle") is not None:
        render_section(scans["ankle"])


def plot(kept, scan):
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    fig, axes = plt.subplots(1, 2 if scan is not None else 1, figsize=(12 if scan is not None else 7, 4.5), squeeze=False)
    ax = axes[0, 0]
    for (model, nu), res in kept.items():
        if res is None:
            continue
        mesh = res.tissue.mesh
        if mesh.plane_strain:
            ax.axhline(res.skin_indentation_mm.mean(), ls=":", color="k", lw=1, label=f"plane strain, nu {nu:g}")
            continue
        z = mesh.nodes_mm[mesh.skin_nodes, 2]
        ind = res.skin_indentation_mm
        rows = np.unique(np.round(z, 6))
        mean = np.array([ind[np.abs(z - r) < 1e-6].mean() for r in rows])
        centre = 0.5 * (rows.min() + rows.max()) if model != "3d" else np.median(res.positions_mm[:, 2])
        style = {"axisymmetric": "-", "confined": "--", "3d": "o-"}[model]
        ax.plot(rows - centre, mean, style, ms=3, label=f"{'3-D (mean round)' if model == '3d' else model}, nu {nu:g}")
    ax.set_xlabel("height from the fabric's centre, mm")
    ax.set_ylabel("skin indentation, mm")
    ax.set_title("paper ankle zone on the 230 mm circle, E 20 kPa", fontsize=9)
    ax.legend(fontsize=7)
    if scan is not None:
        ax = axes[0, 1]
        mesh = scan.tissue.mesh
        x = scan.tissue_positions_mm
        k = int(np.argmin(np.abs(mesh.nodes_mm[mesh.skin_rings[:, 0], 2] - np.median(scan.positions_mm[:, 2]))))
        n_el = mesh.shape[1] * (mesh.shape[2] - 1)
        elements = mesh.elements[k * n_el:(k + 1) * n_el][:, [0, 2, 4, 1]]
        pc = PolyCollection(x[elements][:, :, :2], array=scan.tissue_stresses_kpa[2][k * n_el:(k + 1) * n_el],
                            cmap="viridis", edgecolors="none")
        ax.add_collection(pc)
        ring = np.append(mesh.skin_rings[k], mesh.skin_rings[k][0])
        ax.plot(*mesh.nodes_mm[ring, :2].T, "k--", lw=0.8, label="skin, undeformed")
        ax.plot(*x[ring, :2].T, "r-", lw=0.8, label="skin, deformed")
        ax.set_aspect("equal")
        ax.autoscale()
        ax.set_title("MakeHuman ankle, tibia + fibula, E 20 kPa, 3-D (the layer at the fabric's centre)", fontsize=8)
        plt.colorbar(pc, ax=ax, label="von Mises kPa", shrink=0.7)
        ax.legend(fontsize=6, loc="lower right")
    fig.tight_layout()
    atomic_figure(OUT / "soft_leg.png", lambda tmp: fig.savefig(tmp, dpi=110))
    plt.close(fig)


if __name__ == "__main__":
    main()
