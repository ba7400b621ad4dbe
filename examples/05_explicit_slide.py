"""The explicit slide: the paper's donning procedure
=================================================

The paper's procedure, explicitly: pull the ankle fabric over a conical lead-in onto a 230 mm leg,
let it settle, and compare with the static equilibrium (about a minute on a 2-core machine; `--small`
runs a small gallery tube instead, in seconds). Writes out/examples/slide.png (energies, band-mean
pressure, pull and pull force against time).

Run:  python examples/05_explicit_slide.py [--small]
"""

import sys
from pathlib import Path

import compfem as cf
from compfem import gallery

if __name__ == "__main__":
    small = "--small" in sys.argv[1:]
    if small:
        fabric, leg, options = gallery.small_tube(), cf.Cylinder(perimeter_mm=56), dict(leg_length_mm=30.0)
    else:
        fabric, leg, options = cf.Fabric.paper("ankle"), cf.Cylinder(perimeter_mm=230), {}
    static = cf.solve(fabric, leg)
    res = cf.slide(fabric, leg, **options)
    r = res.report
    print(f"static   {static.mean_pressure_kpa:.4f} kPa ({static.report['model']['kind']} model, "
          f"{static.report['n_dofs']} DOFs, {static.report['wall_time_s']:.2f} s)")
    print(f"explicit {res.mean_pressure_kpa:.4f} kPa ({r['steps']} steps of {r['time_step_s']:.2e} s, "
          f"largest pull force {r['max_pull_force_n']:.2f} N, {r['wall_time_s']:.0f} s)")
    out = Path("out/examples")
    out.mkdir(parents=True, exist_ok=True)
    res.history.plot(out / "slide.png", static_pressure_kpa=static.mean_pressure_kpa)
    print(f"wrote {out}/slide.png")
