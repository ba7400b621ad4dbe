"""A soft leg: tissue over bone
============================

The paper's ankle zone on a soft leg: how much the tissue's give takes off the pressure, and how far
the skin is pressed in, for soft and stiff tissue on a circular leg (the axisymmetric r-z section of the
tissue, running two fabric lengths past the band each side, free to flow out from under it), then on an
elliptic one (the whole tube on a plane-strain section of tissue, asked for: quick, but it holds the tissue
from flowing along the leg; the default there is the 3-D body, validation/soft_leg.py compares them).

Run:  python examples/08_soft_leg.py
"""

import compfem as cf

fabric = cf.Fabric.paper("ankle")
bone = (cf.Bone(0.0, 0.0, radius_mm=12.0),)
for E_kpa in (5.0, 20.0, 100.0):
    leg = cf.SoftLeg(cf.Cylinder(230.0), cf.NeoHookeanTissue(E_kpa, nu=0.49), bone)
    res = cf.solve(fabric, leg)
    print(f"circle 230 mm, E {E_kpa:5.0f} kPa: {res.mean_pressure_kpa:.4f} kPa (rigid {res.rigid_leg_pressure_kpa:.4f}), "
          f"skin pressed in {res.max_indentation_mm:.3f} mm, {res.report['tissue']['kind']} model, "
          f"{res.report['wall_time_s']:.1f} s")

small = cf.Fabric(cf.Zone(200.0, 0.6, length_mm=16.0))  # a short coarse zone (the ellipse needs the whole tube), long enough for a band clear of the cut edges
leg = cf.SoftLeg(cf.EllipticCylinder(230.0, 1.3), cf.NeoHookeanTissue(20.0, 0.49), bone, model="plane-strain",
                 grid=cf.TissueGrid(64, (4,)))
res = cf.solve(small, leg)
print(f"ellipse 1.3, E 20 kPa: {res.mean_pressure_kpa:.4f} kPa (rigid {res.rigid_leg_pressure_kpa:.4f}), "
      f"band max {res.band_max_pressure_kpa:.3f} kPa (rigid {res.rigid.band_max_pressure_kpa:.3f}), skin pressed in up to "
      f"{res.max_indentation_mm:.3f} mm, {res.report['tissue']['kind']} model")
