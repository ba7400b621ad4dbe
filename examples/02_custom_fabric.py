"""A fabric of your own against the hoop balance
=============================================

A custom zone with a linear yarn and a neo-Hookean loop structure, against the exact hoop balance.

Run:  python examples/02_custom_fabric.py
"""

import compfem as cf

zone = cf.Zone(initial_perimeter_mm=120.0, course_density_per_mm=1.2, length_mm=40.0)
fabric = cf.Fabric(zone, shell=cf.NeoHookean(E_mpa=0.05, nu=0.2), yarn=cf.YarnCurve.linear(0.1, max_strain=1.5))
res = cf.solve(fabric, cf.Cylinder(perimeter_mm=170.0))
print(f"FE band mean {res.mean_pressure_kpa:.4f} kPa, exact hoop balance {res.laplace_pressure_kpa:.4f} kPa")
print(res.report["constraints"])
