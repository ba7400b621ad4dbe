"""Pressure against leg perimeter for the paper's ankle zone, with the compression-class bands.

Each point continues from the previous equilibrium, so the sweep costs a fraction of independent
solves. Writes ankle_sweep.png and ankle_sweep.csv in the current folder.
"""

import compfem as cf

if __name__ == "__main__":
    sw = cf.sweep(cf.Fabric.paper("ankle"), [150, 175, 200, 220, 230, 240, 260, 280])
    for row in sw.rows:
        print(f"{row['perimeter_mm']:5.0f} mm  {row['mean_pressure_kpa']:.3f} kPa  "
              f"{row['mean_pressure_mmhg']:5.1f} mmHg  class {row['compression_class'] or '-'}")
    sw.plot("ankle_sweep.png")
    with open("ankle_sweep.csv", "w") as fh:
        fh.write(sw.to_csv())
