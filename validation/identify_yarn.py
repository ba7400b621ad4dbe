"""Identify the shipped inlay-yarn force-strain curve from the paper's Table 3 (calibration points only).

The paper does not publish its yarn curve. For a uniform tube on a rigid cylinder with the axial
direction held, static equilibrium is exactly the hoop balance p r = Cd F(eps) + N_shell(eps),
eps = C / P0 - 1, r = C / (2 pi), so each FE pressure of Table 3 fixes F at one strain once the shell
law is fixed (Hencky, E = 0.02 MPa, nu = 0.1, t = 1 mm): cf.identify_yarn on the minimal and maximal
perimeters of both zones. The average perimeters are held out as predictions.
Writes src/compfem/data/inlay_yarn.csv.

Run:  python validation/identify_yarn.py
"""

from pathlib import Path

import numpy as np

import compfem as cf
from compfem.knit import PAPER_PERIMETERS_MM, PAPER_ZONES
from compfem.paper import CALIBRATION_LEVELS, LEVELS, PAPER_FE_KPA

CALIBRATION = tuple(LEVELS.index(level) for level in CALIBRATION_LEVELS)
OUT = Path(__file__).resolve().parent.parent / "src" / "compfem" / "data" / "inlay_yarn.csv"


def identified_points():
    """[(strain, force_n, zone, perimeter_mm, pressure_kpa)] from the calibration cases, by strain."""
    points = []
    for name, zone in PAPER_ZONES.items():
        perimeters = [PAPER_PERIMETERS_MM[name][k] for k in CALIBRATION]
        pressures = [PAPER_FE_KPA[name][k] for k in CALIBRATION]
        curve = cf.identify_yarn(zone, perimeters, pressures)
        for eps, F, C, p in zip(curve.strain[1:], curve.force_n[1:], perimeters, pressures):
            points.append((float(eps), float(F), name, C, p))
    return sorted(points), curve.identified_for


def main():
    points, assumptions = identified_points()
    comments = [
        "Inlay yarn (310/22/22 dtex PA/elastane) force-strain curve, IDENTIFIED, not measured.",
        "Provenance: validation/identify_yarn.py (cf.identify_yarn). The source paper does not publish this curve.",
        "Each point solves the exact hoop balance of the uniform tube on a rigid cylinder,",
        "  p r = Cd F(eps) + N_shell(eps),  eps = C/P0 - 1,  r = C/(2 pi),",
        "for the paper's Table 3 FE pressure at the MINIMAL and MAXIMAL leg perimeters of the ankle",
        "(P0 148 mm, Cd 1.467 /mm) and calf (P0 196 mm, Cd 1.067 /mm) zones, with the Hencky shell",
        "E = 0.02 MPa, nu = 0.1, t = 1 mm, axial DOFs held. The average perimeters (ankle 230 mm, calf 370 mm) are NOT",
        "used: they are held-out predictions. F(0) = 0 is implied; interpolation is PCHIP.",
        *(f"  eps {eps:.6f}  from {name} {C:g} mm, p = {p:g} kPa" for eps, _, name, C, p in points),
    ]
    curve = cf.YarnCurve(np.array([e for e, *_ in points]), np.array([f for _, f, *_ in points]), source=str(OUT))
    curve.identified_for = assumptions
    curve.to_csv(OUT, comments)
    print(f"wrote {OUT}")
    for eps, F, name, C, p in points:
        print(f"  {name:5s} {C:5.0f} mm  eps = {eps:.4f}  F = {F * 1e3:.2f} mN")


if __name__ == "__main__":
    main()
