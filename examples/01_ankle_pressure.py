"""The paper's ankle at its three perimeters
=========================================

Interface pressure of the paper's ankle zone at the three size-M leg perimeters.

Run:  python examples/01_ankle_pressure.py
"""

import compfem as cf

fabric = cf.Fabric.paper("ankle")
for perimeter_mm in cf.PAPER_PERIMETERS_MM["ankle"]:
    res = cf.solve(fabric, cf.Cylinder(perimeter_mm=perimeter_mm))
    print(f"{perimeter_mm:5.0f} mm: {res.mean_pressure_kpa:.3f} kPa = {res.mean_pressure_mmhg:.1f} mmHg "
          f"(Laplace {res.laplace_pressure_kpa:.3f} kPa, {res.report['newton_iterations']} Newton iterations)")
