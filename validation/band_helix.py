"""Why a band mean on an ellipse moved with refinement (issue 31, item 10): the paper ankle, 36 mm long, on a
230 mm ellipse of aspect 1.5 at refine 1 and 2, the band mean over central bands of 10 to 30 mm bounded by
planes of the knitted height Z (before) and made of whole turns of the helical rows (mesh.band_nodes now),
against the exact mean 2 pi N / C. A plane cuts the helix part way round, and round an ellipse the pressure
varies with the curvature, so the mean depends on where the band ends. Writes validation/out/band_helix.md
and .json.

Run:  python validation/band_helix.py
"""

import numpy as np

import compfem as cf
from compfem.execution import avoid_huge_page_stalls
from compfem.warmup import load_kernels
from study import write_study

LENGTHS_MM = (30.0, 29.0, 28.0, 24.0, 20.0, 10.0)


def band_mean(res, band):
    """The trapezoid-weighted band mean (kPa) over a band of nodes."""
    w = res.weights_in_band(band) * res.nodal_area_mm2
    return float(np.sum(w * res.contact_pressure_kpa) / np.sum(w))


def main():
    avoid_huge_page_stalls()
    load_kernels()
    rows = []
    for refine in (1, 2):
        fabric = cf.Fabric(cf.Zone(148.0, 1.467, length_mm=36.0, name="ankle"), refine=refine)
        res = cf.solve(fabric, cf.EllipticCylinder(230.0, 1.5))
        mesh, exact = fabric.mesh, res.laplace_pressure_kpa
        Z = mesh.material_coordinates[1]
        for length in LENGTHS_MM:
            planes = np.abs(Z - 0.5 * (Z.min() + Z.max())) <= 0.5 * length + 1e-9
            rows.append({"refine": refine, "band_mm": length, "exact_kpa": exact,
                         "planes_kpa": band_mean(res, planes), "helix_turns_kpa": band_mean(res, mesh.band_nodes(length))})
    lines = ["Paper ankle, 36 mm long, on a 230 mm ellipse of aspect 1.5 (whole tube); exact band mean 2 pi N / C.", "",
             "| refine | band mm | bounded by planes kPa | vs exact | whole helix turns kPa | vs exact |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['refine']} | {r['band_mm']:g} | {r['planes_kpa']:.5f} | {r['planes_kpa'] / r['exact_kpa'] - 1:+.3%} | "
                     f"{r['helix_turns_kpa']:.5f} | {r['helix_turns_kpa'] / r['exact_kpa'] - 1:+.3%} |")
    write_study("band_helix", lines, rows)


if __name__ == "__main__":
    main()
