"""The paper's two zones on the MakeHuman leg
==========================================

The paper's two zones on a real leg: the shipped MakeHuman leg at its points B (ankle) and C (calf),
from the scenes in examples/scenes. Prints the pressure round each section against N kappa (the local
form of Laplace's law) and writes each section's plot and maps under out/examples/makehuman_<zone>/.

Run:  python examples/07_makehuman_leg.py          (about a minute for both zones)
"""

import sys
from pathlib import Path

import numpy as np

import compfem as cf
from compfem.export import section_pressure
from compfem.scene import build_scene, read_scene

SCENES = Path(__file__).resolve().parent / "scenes"
OUT = Path("out") / "examples"

for name in sys.argv[1:] or ["makehuman_ankle_B", "makehuman_calf_C"]:
    scene = build_scene(read_scene(SCENES / f"{name}.toml"))
    res = cf.solve(scene)
    s = res.summary()
    leg = res.report["leg"]
    print(f"{name}: {scene.fabric.zone.name} zone at {scene.leg.fabric_centre_height_mm:g} mm, girth "
          f"{scene.leg.perimeter_mm:.1f} mm (smoothed surface within {leg['deviation_over_fabric_mm']:.2f} mm of the input there)")
    print(f"  band mean {s['mean_pressure_kpa']:.3f} kPa = {s['mean_pressure_mmhg']:.1f} mmHg "
          f"(a cylinder of that girth: {s['laplace_pressure_kpa']:.3f} kPa); round the leg min "
          f"{s['band_min_pressure_kpa']:.2f}, 5th {s['band_p5_pressure_kpa']:.2f}, 95th {s['band_p95_pressure_kpa']:.2f}, "
          f"max {s['band_max_pressure_kpa']:.2f} kPa at {s['band_max_location']['angle_deg']:.0f} deg")
    angle, _, p, n_kappa = section_pressure(res)
    print("  angle deg   FE kPa   N kappa kPa")
    for a in range(0, 360, 30):
        k = int(np.argmin(np.abs((angle - a + 180) % 360 - 180)))
        print(f"  {angle[k]:9.0f} {p[k]:8.3f} {n_kappa[k]:12.3f}")
    written = res.export(OUT / name.split("_")[1], overwrite=True)
    print(f"  wrote {len(written)} files to {OUT / name.split('_')[1]}")
