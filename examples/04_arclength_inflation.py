"""Inflation past a limit point (pseudo-arclength)
===============================================

A shell-only tube inflated past its limit point (lambda = sqrt(e) for a Hencky membrane) by
pseudo-arclength continuation; load control stops at the limit point."""

import compfem as cf

if __name__ == "__main__":
    fabric = cf.Fabric(cf.Zone(60.0, 1.0, length_mm=12.0, helices=0), yarn=None)
    path = cf.inflate(fabric, max_stretch=4.0)
    for p, lam, exact in zip(path.load_kpa, path.hoop_stretch, path.exact_load_kpa):
        print(f"stretch {lam:6.3f}  pressure {p:.5f} kPa  (exact {exact:.5f})")
    for event in path.events:
        print(f"{event['kind']} near stretch {event['hoop_stretch']:.3f}, p {event['load']:.4f} kPa, "
              f"{event['negative_eigenvalues']} negative eigenvalues")
    print("ended:", path.stopped)
