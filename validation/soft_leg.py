"""What the tissue's give does to the pressure (issue 18): the paper's zones on soft legs.

1. Moduli over the published range (E 5, 20, 100 kPa x nu 0.45, 0.49, 0.499) on the 1.3 ellipse of 230 mm
   (plane-strain tissue, 128 x 6, one bone 12 mm in radius at the axis): band mean, min, max and spread
   against the leg held rigid, skin indentation, hydrostatic and von Mises stress under the band by depth.
2. The plane-strain section against the 3-D body on the same scene (E 20 kPa, nu 0.49; the 3-D tissue
   mesh TISSUE_3D, within 0.1 % of finer ones: benchmarks/bench_soft_leg.py).
3. The shipped MakeHuman leg at the ankle (z 240 mm, the paper's ankle zone) and the calf (z 380 mm, its
   calf zone) with the idealised tibia and fibula (soft_leg.makehuman_bones), 3-D tissue, E 20 kPa, nu 0.49.
Shi, Ye & Liu (Front. Bioeng. Biotechnol. 2024, 12:1418047) found the tissue's stiffness correlated with the
leg's circumferential displacement but not with the interface pressure: the table says whether we do.

Writes validation/out/soft_leg.{md,json,png} and soft_leg_section.png (pyvista: the MakeHuman ankle's
tissue stress on its middle cross-section). Run: python validation/soft_leg.py (about 20 minutes here;
--quick: part 1 only; --section: the MakeHuman ankle's section figure only).
"""

import time

import numpy as np
from study import OUT, write_study

import compfem as cf
from compfem.atomic import atomic_figure
from compfem.legs import SHIPPED_LEGS
from compfem.legs import makehuman_bones

MODULI = [(E, nu) for E in (5.0, 20.0, 100.0) for nu in (0.45, 0.49, 0.499)]
TISSUE_3D = cf.TissueGrid(32, (3,), 10.0)
MAKEHUMAN = [("ankle", 240.0), ("calf", 380.0)]


def ellipse_leg(E, nu, model="plane-strain", grid=None):
    return cf.SoftLeg(cf.EllipticCylinder(230.0, 1.3), cf.NeoHookeanTissue(E, nu), (cf.Bone(0.0, 0.0, 12.0),),
                      model=model, grid=grid)


def row(name, res, seconds):
    depth = res.stress_at_depth_kpa()
    rigid = res.rigid
    return {"case": name, "mean_kpa": res.mean_pressure_kpa, "rigid_mean_kpa": rigid.mean_pressure_kpa,
            "ratio": res.mean_pressure_kpa / rigid.mean_pressure_kpa,
            "min_kpa": res.band_min_pressure_kpa, "max_kpa": res.band_max_pressure_kpa,
            "std_kpa": res.std_pressure_kpa, "rigid_min_kpa": rigid.band_min_pressure_kpa,
            "rigid_max_kpa": rigid.band_max_pressure_kpa, "rigid_std_kpa": rigid.std_pressure_kpa,
            "indentation_mm": res.max_indentation_mm,
            "mean_indentation_mm": float(res.skin_indentation_mm.mean()),
            "hydrostatic_by_depth_kpa": [(d, h) for d, h, _ in depth], "von_mises_by_depth_kpa": [(d, v) for d, _, v in depth],
            "tissue": {k: res.report["tissue"][k] for k in ("kind", "tissue_elements", "dofs", "steps", "newton_iterations")},
            "n_dofs": res.report["n_dofs"], "seconds": seconds}


def timed(fabric, leg, **kw):
    t = time.perf_counter()
    res = cf.solve(fabric, leg, **kw)
    return res, time.perf_counter() - t


def attempt(rows, name, fabric, leg, extra=None, **kw):
    """Solve and append a row (or a did-not-converge row); the result or None."""
    try:
        res, s = timed(fabric, leg, **kw)
    except (cf.ConvergenceError, cf.InputError) as exc:
        rows.append({"case": name, "did_not_converge": str(exc), **(extra or {})})
        res = None
    else:
        rows.append({**row(name, res, s), **(extra or {})})
    print(rows[-1]["case"], f"{rows[-1].get('seconds', float('nan')):.0f} s", flush=True)
    return res


def main():
    import sys

    quick = "--quick" in sys.argv[1:]
    fabric = cf.Fabric.paper("ankle")
    if "--section" in sys.argv[1:]:  # the MakeHuman ankle's section figure only
        ankle = solve_makehuman(*MAKEHUMAN[0], [])[1]
        if ankle is None:
            raise SystemExit("the MakeHuman ankle did not converge: no section figure")
        return render_section(ankle)
    rows, kept = [], {}
    for E, nu in MODULI:
        res = attempt(rows, f"ellipse 1.3, E {E:g} kPa, nu {nu:g}", fabric, ellipse_leg(E, nu), {"E_kpa": E, "nu": nu})
        if res is not None:
            kept[(E, nu)] = res
    if quick:
        return report(rows, kept, {}, quick=True)
    name = f"{TISSUE_3D.around} x {TISSUE_3D.radial[0]}"
    attempt(rows, f"ellipse 1.3, E 20 kPa, nu 0.49, plane strain on the 3-D run's {name} section", fabric,
            ellipse_leg(20.0, 0.49, grid=TISSUE_3D), {"E_kpa": 20.0, "nu": 0.49})
    attempt(rows, f"ellipse 1.3, E 20 kPa, nu 0.49, 3-D tissue {name} x {TISSUE_3D.axial_size_mm:g} mm", fabric,
            ellipse_leg(20.0, 0.49, "3d", TISSUE_3D), {"E_kpa": 20.0, "nu": 0.49}, max_newton=40)
    report(rows, kept, {})  # the ellipse's parts written now: the MakeHuman solves are long
    scans = dict(solve_makehuman(zone, z, rows) for zone, z in MAKEHUMAN)
    report(rows, kept, scans)


def solve_makehuman(zone, z, rows):
    """(zone, the soft MakeHuman leg's result at height z mm with the paper's zone, or None); its row appended."""
    scan = cf.ScannedLeg.from_file(SHIPPED_LEGS / "makehuman_left_leg.ply", fabric_centre_height_mm=z)
    bones = makehuman_bones(scan, z)
    leg = cf.SoftLeg(scan, cf.NeoHookeanTissue(20.0, 0.49), bones, model="3d", grid=TISSUE_3D)
    return zone, attempt(rows, f"MakeHuman {zone} z {z:g} mm (paper {zone} zone), tibia + fibula, E 20 kPa, nu 0.49, 3-D",
                         cf.Fabric.paper(zone), leg, {"E_kpa": 20.0, "nu": 0.49, "bones": [vars(b) for b in bones]},
                         extrapolate="linear", max_newton=40)


def render_section(ankle):
    from compfem.export import render_tissue_section

    atomic_figure(OUT / "soft_leg_section.png", lambda tmp: render_tissue_section(ankle, tmp))


def _correlations(rows):
    """Per Poisson ratio of the ellipse sweep: (nu, corr(log E, mean indentation), corr(log E, soft/rigid))."""
    out = []
    sweep = [r for r in rows if "E_kpa" in r and "did_not_converge" not in r and r["case"].count(",") == 2]
    for nu in sorted({r["nu"] for r in sweep}):
        same = [r for r in sweep if r["nu"] == nu]
        if len(same) >= 3:
            logE = np.log([r["E_kpa"] for r in same])
            out.append((nu, float(np.corrcoef(logE, [r["mean_indentation_mm"] for r in same])[0, 1]),
                        float(np.corrcoef(logE, [r["ratio"] for r in same])[0, 1]), same))
    return out


def report(rows, kept, scans, quick=False):
    lines = ["# Soft leg: the paper's zones on tissue over bone", "",
             "Paper fabrics (ankle P0 148 mm on the ellipse and the MakeHuman ankle, calf on the MakeHuman calf), shipped",
             "yarn curve. The skin is a C1 surface through the tissue's skin nodes; the rigid comparison is the same leg",
             "held rigid. Band: the central 30 mm; min/max of the one-cell local pressure. Indentation: inward radial",
             "displacement of the skin (max; mean in brackets). Stress at depth: hydrostatic (negative: compression) and",
             "von Mises, averaged over the elements under the band at 2 mm below the skin and at the deepest ring.", "",
             "| case | mean kPa | rigid kPa | soft/rigid | min..max kPa | rigid min..max | std kPa (rigid) | indentation mm | "
             "hydrostatic kPa at 2 mm / deepest | von Mises kPa at 2 mm / deepest | DOFs | s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "did_not_converge" in r:
            lines.append(f"| {r['case']} | DID NOT CONVERGE: {r['did_not_converge']} |")
            continue
        h, v = r["hydrostatic_by_depth_kpa"], r["von_mises_by_depth_kpa"]
        lines.append(f"| {r['case']} | {r['mean_kpa']:.4f} | {r['rigid_mean_kpa']:.4f} | {r['ratio']:.4f} | "
                     f"{r['min_kpa']:.3f}..{r['max_kpa']:.3f} | {r['rigid_min_kpa']:.3f}..{r['rigid_max_kpa']:.3f} | "
                     f"{r['std_kpa']:.3f} ({r['rigid_std_kpa']:.3f}) | {r['indentation_mm']:.3f} ({r['mean_indentation_mm']:.3f}) | "
                     f"{h[0][1]:.3f} / {h[-1][1]:.3f} | {v[0][1]:.3f} / {v[-1][1]:.3f} | {r['n_dofs']} | {r['seconds']:.0f} |")
    if quick:
        lines.insert(1, "Quick run (--quick): the ellipse sweep only; the full study adds the 3-D body and the MakeHuman legs.")
    else:
        plane, solid = rows[len(MODULI)], rows[len(MODULI) + 1]
        if "did_not_converge" in solid or "did_not_converge" in plane:
            lines += ["", "Plane strain against the 3-D body: one of them did not converge (above)."]
        else:
            lines += ["", f"Plane strain against the 3-D body on the same section (E 20 kPa, nu 0.49): band mean "
                          f"{plane['mean_kpa']:.4f} against {solid['mean_kpa']:.4f} kPa "
                          f"({100 * (plane['mean_kpa'] / solid['mean_kpa'] - 1):+.2f} %), max indentation "
                          f"{plane['indentation_mm']:.3f} against {solid['indentation_mm']:.3f} mm."]
    if not quick and not scans:
        lines += ["", "The MakeHuman ankle and calf: not in this file (it is written before their solves, which are long)."]
    lines.append("")
    for nu, c_ind, c_p, same in _correlations(rows):
        ratio = np.array([r["ratio"] for r in same])
        ind = np.array([r["mean_indentation_mm"] for r in same])
        moduli = ", ".join(f"{r['E_kpa']:g}" for r in same)
        lines.append(f"nu {nu:g}, E {moduli} kPa: correlation of log E with the mean "
                     f"skin indentation {c_ind:+.3f}, with the soft/rigid band mean {c_p:+.3f}; the band mean moves by "
                     f"{100 * (ratio.max() - ratio.min()):.2f} % of the rigid leg's while the mean indentation spans "
                     f"{ind.min():.3f}..{ind.max():.3f} mm ({ind.max() / max(ind.min(), 1e-12):.0f} x).")
    lines.append("Shi et al. 2024: the tissue's stiffness correlated with the circumferential displacement, not with the "
                 "interface pressure.")
    write_study("soft_leg", lines, rows)
    soft, stiff = kept[min(kept)], kept[max(kept)]
    plot(soft, stiff, scans.get("ankle"))
    if scans.get("ankle") is not None:
        render_section(scans["ankle"])


def plot(soft, stiff, scan):
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    def section(ax, res, title):
        mesh = res.tissue.mesh
        x = res.tissue_positions_mm
        k = 0
        if not mesh.plane_strain:  # the middle layer of hexahedra, its lower face
            k = (mesh.shape[0] - 1) // 2
            n_el = (mesh.shape[1]) * (mesh.shape[2] - 1)
            elements = mesh.elements[k * n_el:(k + 1) * n_el][:, [0, 2, 4, 1]]
            values = res.tissue_stresses_kpa[2][k * n_el:(k + 1) * n_el]
        else:
            elements, values = mesh.elements, res.tissue_stresses_kpa[2]
        pc = PolyCollection(x[elements][:, :, :2], array=values, cmap="viridis", edgecolors="none")
        ax.add_collection(pc)
        skin = mesh.node_id(k, np.arange(mesh.shape[1]), mesh.shape[2] - 1)
        ring = np.append(skin, skin[0])
        ax.plot(*mesh.nodes_mm[ring, :2].T, "k--", lw=0.8, label="skin, undeformed")
        ax.plot(*x[ring, :2].T, "r-", lw=0.8, label="skin, deformed")
        ax.set_aspect("equal")
        ax.autoscale()
        ax.set_title(title, fontsize=8)
        plt.colorbar(pc, ax=ax, label="von Mises kPa", shrink=0.7)
        ax.legend(fontsize=6, loc="lower right")

    def title(res):
        return f"ellipse 1.3, E {res.leg.tissue.E_kpa:g} kPa, nu {res.leg.tissue.nu:g}"

    panels = [(soft, title(soft)), (stiff, title(stiff))]
    if scan is not None:
        panels.append((scan, "MakeHuman ankle, tibia + fibula, E 20 kPa, 3-D (middle layer)"))
    fig, axes = plt.subplots(1, len(panels) + 1, figsize=(5 * (len(panels) + 1), 4.5))
    for ax, (res, title) in zip(axes, panels):
        section(ax, res, title)
    ax = axes[-1]
    for res, label in ((soft, f"E {soft.leg.tissue.E_kpa:g} kPa"), (stiff, f"E {stiff.leg.tissue.E_kpa:g} kPa")):
        band = res.band_mask
        theta = np.degrees(np.arctan2(res.positions_mm[band, 1], res.positions_mm[band, 0]))
        order = np.argsort(theta)
        ax.plot(theta[order], res.local_pressure_kpa()[band][order], ".", ms=1, label=f"soft, {label}")
    rigid = soft.rigid
    band = rigid.band_mask
    theta = np.degrees(np.arctan2(rigid.positions_mm[band, 1], rigid.positions_mm[band, 0]))
    ax.plot(theta, rigid.local_pressure_kpa()[band], ".", ms=1, color="k", label="rigid skin")
    ax.set_xlabel("angle round the leg, deg")
    ax.set_ylabel("local pressure, kPa")
    ax.legend(fontsize=7, markerscale=6)
    fig.tight_layout()
    atomic_figure(OUT / "soft_leg.png", lambda tmp: fig.savefig(tmp, dpi=110))
    plt.close(fig)


if __name__ == "__main__":
    main()
