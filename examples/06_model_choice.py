"""Which model the scene analysis picks, and why
=============================================

What the scene analysis picks, and why: the screw-periodic sector for a uniform zone on a cylinder,
the whole tube when something breaks the symmetry or when asked for.

Run:  python examples/06_model_choice.py
"""

import compfem as cf

fabric = cf.Fabric.paper("calf")
leg = cf.Cylinder(perimeter_mm=370)
for label, kwargs in (("default", {}), ("free_z", {"free_z": True}), ("forced", {"model": "full"})):
    res = cf.solve(fabric, leg, **kwargs)
    m = res.report["model"]
    print(f"{label:8s} {m['kind']:6s} {res.report['n_dofs']:6d} DOFs  {res.mean_pressure_kpa:.4f} kPa  "
          f"{res.report['wall_time_s']:6.2f} s  ({m['reason']})")
