"""A perimeter sweep with the class bands
======================================

Pressure against leg perimeter for the paper's ankle zone, with the compression-class bands.

Each point continues from the previous equilibrium, so the sweep costs a fraction of independent
solves. Writes out/examples/ankle_sweep.png and ankle_sweep.csv (below the current folder).

Run:  python examples/03_perimeter_sweep.py
"""

from pathlib import Path

import compfem as cf

if __name__ == "__main__":
    out = Path("out/examples")
    out.mkdir(parents=True, exist_ok=True)
    sw = cf.sweep(cf.Fabric.paper("ankle"), [150, 175, 200, 220, 230, 240, 260, 280])
    for row in sw.rows:
        print(f"{row['perimeter_mm']:5.0f} mm  {row['mean_pressure_kpa']:.3f} kPa  "
              f"{row['mean_pressure_mmhg']:5.1f} mmHg  class {row['compression_class'] or '-'}")
    sw.plot(out / "ankle_sweep.png", paper=True)   # the paper's FE points (Table 3) beside the curve
    (out / "ankle_sweep.csv").write_text(sw.to_csv())
    print(f"wrote {out}/ankle_sweep.png, ankle_sweep.csv")
