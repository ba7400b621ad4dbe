"""A gallery of small fabrics, designs and legs shared by the tests, benchmarks and examples.

Each function returns a new value; keyword options are passed on to `Fabric` (shell, yarn, refine,
bending, yarn_ends). The small tubes solve in a fraction of a second; `designs()` are full-size
zones other than the paper's two, for running a feature beyond the paper's cases.
"""

from dataclasses import dataclass

import numpy as np

from .knit import Zone
from .legs import Cylinder, LegProfile
from .materials import Hencky, MembraneLaw, NeoHookean, SaintVenantKirchhoff, YarnCurve, default_yarn_curve
from .model import Fabric
from .stocking import Stocking, StockingZone


def small_tube(**fabric_options):
    """P0 40 mm, Cd 1 /mm, 8 mm long, two helices: 40 x 8 cells (about 1 000 DOFs)."""
    return Fabric(Zone(40.0, 1.0, length_mm=8.0, name="small"), **fabric_options)


def ring_tube(**fabric_options):
    """P0 60 mm, Cd 1 /mm, 12 mm long, ring courses (no helix): its uniform state is exact."""
    return Fabric(Zone(60.0, 1.0, length_mm=12.0, helices=0, name="ring"), **fabric_options)


def long_ring_tube(**fabric_options):
    """P0 60 mm, Cd 1 /mm, 40 mm long, ring courses: long enough for a 30 mm band away from the edges."""
    return Fabric(Zone(60.0, 1.0, length_mm=40.0, helices=0, name="long ring"), **fabric_options)


@dataclass(frozen=True)
class ThinNeoHookean(MembraneLaw):
    """A membrane law written in numpy only (no compiled point function), the pattern for a law of one's own:
    W = t0 [mu/2 (I1 - 2 - 2 ln J) + lambda/2 (ln J)^2], with the plane-stress lambda = E nu / (1 - nu^2) and
    mu = E / (2 (1 + nu)) (no thickness condensation), so that it is plane-stress elasticity at small strain."""

    name = "thin-neo-hookean"

    def derivatives(self, I1, J):
        t0, E, nu = self.t0_mm, self.E_mpa, self.nu
        lam, mu = t0 * E * nu / (1 - nu**2), t0 * E / (2 * (1 + nu))
        L = np.log(J)
        zero = np.zeros_like(J)
        return (mu / 2 * (I1 - 2 - 2 * L) + lam / 2 * L * L, mu / 2 + zero, (lam * L - mu) / J, zero, zero,
                (mu + lam * (1 - L)) / (J * J))

    def thickness_stretch(self, I1, J):
        return J ** (-self.nu / (1 - self.nu))


def stiff_yarn():
    """A yarn 3 x stiffer than the shipped (identified) inlay curve, same strain range."""
    base = default_yarn_curve()
    return YarnCurve(base.strain, 3.0 * base.force_n, source="3 x the shipped inlay curve")


def designs():
    """Full-size designs beyond the paper's zones, by name: (Fabric, leg perimeters mm to try)."""
    return {
        # a textile engineer's own zone: P0 160 mm, Cd 1.3 /mm, 1.2 mm, E 0.03 MPa, nu 0.2
        "user zone": (Fabric(Zone(160.0, 1.3, thickness_mm=1.2, name="user zone"), shell=Hencky(0.03, 0.2)),
                      (220.0, 240.0, 260.0)),
        "stiff yarn ankle": (Fabric(Zone(148.0, 1.467, name="stiff yarn ankle"), yarn=stiff_yarn()),
                             (220.0, 230.0, 240.0)),
        "neo-Hookean calf": (Fabric(Zone(196.0, 1.067, name="neo-Hookean calf"), shell=NeoHookean(0.02, 0.1)),
                             (330.0, 370.0)),
        "SVK thigh": (Fabric(Zone(330.0, 0.9, name="SVK thigh"), shell=SaintVenantKirchhoff(0.02, 0.1)),
                      (480.0, 520.0)),
    }


def paper_stocking(**stocking_options):
    """The paper's two zones knitted as one stocking: ankle (P0 148 mm, Cd 1.467 /mm) from 90 to 200 mm on the
    leg, calf (P0 196 mm, Cd 1.067 /mm) from 200 to 400 mm."""
    return Stocking([StockingZone("ankle", 90.0, 200.0, 148.0, 1.467),
                     StockingZone("calf", 200.0, 400.0, 196.0, 1.067)], **stocking_options)


def paper_size_leg(girth_b_mm=230.0, girth_c_mm=370.0):
    """An axisymmetric leg of the paper's size M: girth girth_b_mm at B (120 mm up the leg, the narrowest; 10 mm
    more at the ankle bones 60 mm lower) and girth_c_mm at C (330 mm, the widest; 10 mm less at 450 mm). The
    heights are assumed: the paper gives none."""
    return LegProfile((60.0, 120.0, 330.0, 450.0), (girth_b_mm + 10.0, girth_b_mm, girth_c_mm, girth_c_mm - 10.0))


def thigh_stocking(**stocking_options):
    """A four-zone stocking from the ankle to the thigh with the stiff yarn, 10-course transitions, widths
    designed (compfem.design) for RAL class II on thigh_leg: B 25, C 17.5, E 12, G 9.5 mmHg."""
    options = {"yarn": stiff_yarn(), "transition_courses": 10, **stocking_options}
    return Stocking([StockingZone("ankle", 100.0, 220.0, 165.3, 1.467),
                     StockingZone("calf", 220.0, 420.0, 261.0, 1.2),
                     StockingZone("knee", 420.0, 520.0, 282.4, 1.2),
                     StockingZone("thigh", 520.0, 720.0, 378.1, 1.0)], **options)


def thigh_leg(aspect_ratio=1.0):
    """A leg from the ankle to the thigh through the girths of the MakeHuman leg's README (mm at heights mm)."""
    return LegProfile((80.0, 160.0, 240.0, 380.0, 440.0, 500.0, 600.0, 700.0, 760.0),
                      (215.0, 203.1, 250.6, 354.1, 343.8, 346.6, 418.5, 499.3, 522.4), aspect_ratio)


THIGH_POINTS_MM = {"B": 160.0, "C": 380.0, "D": 440.0, "E": 500.0, "F": 600.0, "G": 700.0}


def leg_for_strain(fabric, hoop_strain):
    """The cylinder that stretches `fabric` by the given hoop strain (a fraction)."""
    return Cylinder(fabric.zone.initial_perimeter_mm * (1.0 + hoop_strain))


def write_leg_surface(path, radius_mm, heights_mm=(0.0, 100.0), *, around=96, levels=41, transform=None,
                      centre_mm=None):
    """Write a closed-round-its-axis surface rho = radius_mm(theta, z) (a callable of arrays, mm) as a
    triangulated file meshio writes (by the suffix: .stl, .ply, .vtk, .obj ...) and return the path.
    centre_mm: optional callable z -> (x, y) mm, each section's centre (a leg that bends);
    transform: optional (rotation (3, 3), shift (3,)) applied to the points, x -> R x + shift."""
    import meshio
    import numpy as np

    theta = np.linspace(0.0, 2 * np.pi, around, endpoint=False)
    z = np.linspace(*heights_mm, levels)
    T, Z = np.meshgrid(theta, z, indexing="ij")
    R = radius_mm(T, Z)
    points = np.column_stack([(R * np.cos(T)).ravel(), (R * np.sin(T)).ravel(), Z.ravel()])
    if centre_mm is not None:
        cx, cy = centre_mm(Z.ravel())
        points[:, 0] += cx
        points[:, 1] += cy
    if transform is not None:
        points = points @ np.asarray(transform[0]).T + np.asarray(transform[1])
    idx = np.arange(around * levels).reshape(around, levels)
    a, b = idx, np.roll(idx, -1, axis=0)
    quads = np.stack([a[:, :-1], b[:, :-1], b[:, 1:], a[:, 1:]], axis=-1).reshape(-1, 4)
    triangles = np.vstack([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    meshio.write(path, meshio.Mesh(points, [("triangle", triangles)]))
    return path
