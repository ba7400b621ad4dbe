"""Parts of your own: a leg kind and an item
=========================================

Parts of your own, in one file: a new leg kind and a new item of the System, registered for scene
files, solved through cf.solve and a scene file, and each held to its closed form.

The leg is a superellipse prism ``|x/a|^n + |y/b|^n = 1`` (n = 4: a rounded square, flatter than an ellipse
at the sides). On it a ring-knit zone under frictionless contact has one hoop tension N all round, so
the pressure is p = N kappa with the section's curvature kappa: high at the corners, low on the flats.

The item is an elastic foundation: a spring of stiffness k per area (kPa per mm of radial displacement)
between each fabric node and its knitted radius R0, as a soft layer knitted under the stocking would pull
it back. On a cylinder of radius R the fabric lies on the leg, so the spring adds k (R - R0) of knitted
area to each node's contact force: the pressure rises by k (R - R0) / lambda on the stretched area
(lambda = R / R0 the hoop stretch). A scene file names it in an [[item]] table.

Run:  python examples/09_parts_of_your_own.py
"""

import math
import tempfile
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

import compfem as cf
from compfem.errors import check_positive, check_range
from compfem.hoop import uniform_state


@cf.register_leg_kind
@dataclass(frozen=True)
class Superellipse(cf.Leg):
    """The rigid prism |x/a|^n + |y/b|^n = 1 of the given perimeter (mm), aspect a / b >= 1 and exponent
    n >= 2 (2: an ellipse), semi-axis a along x, axis along z: a leg kind in one user file."""

    shape = "superellipse"
    scene_keys = {"perimeter_mm": "number", "aspect_ratio": "number", "exponent": "number"}

    perimeter_mm: float
    aspect_ratio: float = 1.0
    exponent: float = 4.0

    def __post_init__(self):
        check_positive("superellipse perimeter_mm", self.perimeter_mm, upper=1e4, unit="mm")
        check_range("superellipse aspect_ratio", self.aspect_ratio, 1.0, 10.0)
        check_range("superellipse exponent", self.exponent, 2.0, 20.0)

    @classmethod
    def from_table(cls, table, base_dir="."):
        if "perimeter_mm" not in table:
            return None
        return cls(table["perimeter_mm"], table.get("aspect_ratio", 1.0), table.get("exponent", 4.0))

    @cached_property
    def semi_axes_mm(self):
        """(a, b) mm: the section with b = 1 measured as a fine polygon, scaled to the perimeter."""
        theta = np.linspace(0.0, 2 * np.pi, 1 << 16, endpoint=False)
        r = self._polar(self.aspect_ratio, 1.0, theta)[0]
        p = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
        b = self.perimeter_mm / np.sum(np.linalg.norm(p - np.roll(p, 1, axis=0), axis=1))
        return self.aspect_ratio * b, b

    def _polar(self, a, b, theta):
        """(r, r', r'') mm of the section about its centre at angles theta (rad), r = f^(-1/n)."""
        n, c, s = self.exponent, np.cos(theta), np.sin(theta)
        u, v = np.abs(c) / a, np.abs(s) / b
        du, dv = -np.sign(c) * s / a, np.sign(s) * c / b  # and u'' = -u, v'' = -v
        f = u**n + v**n
        df = n * (u ** (n - 1) * du + v ** (n - 1) * dv)
        d2f = n * (n - 1) * (u ** (n - 2) * du**2 + v ** (n - 2) * dv**2) - n * f
        r = f ** (-1.0 / n)
        dr = -r * df / (n * f)
        d2r = r * ((dr / r) ** 2 - (d2f / f - (df / f) ** 2) / n)
        return r, dr, d2r

    def section(self, theta, z):
        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        r, dr, d2r = self._polar(*self.semi_axes_mm, theta)
        zero = np.zeros_like(r)
        return cf.Section(r, dr, d2r, zero, zero, zero)

    def girth_mm(self, z=0.0):
        return self.perimeter_mm

    def with_radius(self, radius_mm):
        return Superellipse(2 * math.pi * radius_mm, self.aspect_ratio, self.exponent)

    def symmetry(self):
        return frozenset({"translation"})

    def family(self):
        return ("superellipse", self.aspect_ratio, self.exponent)

    def inputs(self):
        return {"shape": "superellipse", "perimeter_mm": self.perimeter_mm, "aspect_ratio": self.aspect_ratio,
                "exponent": self.exponent}


class FoundationSprings(cf.Item):
    """The springs on a Model: energy 1/2 k A0 (rho - R0)^2 per node, in the fabric's radial unknowns."""

    state_only = True  # depends on the fabric's state alone

    def __init__(self, model, stiffness_mpa_per_mm):
        self.spring_n_per_mm = stiffness_mpa_per_mm * model.reference_nodal_area  # k A0 per node
        self.rest_radius_mm = model.Q[:, 0].copy()

    def assemble(self, state, out):
        stretch_mm = state.q[:, 0] - self.rest_radius_mm
        force_n = self.spring_n_per_mm * stretch_mm
        out.add_energy(0.5 * float(force_n @ stretch_mm))
        generalised = np.zeros_like(state.q)
        generalised[:, 0] = force_n
        out.add_generalised_force(generalised)
        if out.tangent:
            blocks = np.zeros((len(force_n), 3, 3))
            blocks[:, 0, 0] = self.spring_n_per_mm
            out.add_blocks("node", blocks)


@cf.register_item_kind
@dataclass(frozen=True)
class ElasticFoundation(cf.ItemKind):
    """An elastic foundation under the fabric, stiffness_kpa_per_mm (kPa per mm of radial displacement)."""

    kind = "elastic-foundation"
    stiffness_kpa_per_mm: float = 1.0

    def __post_init__(self):
        if not (isinstance(self.stiffness_kpa_per_mm, (int, float)) and 0 <= self.stiffness_kpa_per_mm <= 1e3):
            raise cf.InputError(f"elastic-foundation stiffness_kpa_per_mm must be in [0, 1000], got "
                                f"{self.stiffness_kpa_per_mm!r}")

    def build(self, model):
        return FoundationSprings(model, 1e-3 * self.stiffness_kpa_per_mm)

    def screw_symmetry_breakers(self):
        return []  # the same spring at every node: the screw-periodic sector stays exact


def ring_fabric():
    """A ring-knit zone (no helix: every course a closed ring) with a linear yarn, axial DOFs held."""
    return cf.Fabric(cf.Zone(90.0, 1.0, length_mm=40.0, helices=0), yarn=cf.YarnCurve.linear(0.05, max_strain=2.0))


def superellipse_check(folder):
    """Solve the ring zone on a superellipse through cf.solve and a scene file; print p against N kappa."""
    leg = Superellipse(120.0, 1.2, 4.0)
    fabric = ring_fabric()
    res = cf.solve(fabric, leg)
    x, band = res.positions_mm, res.band_mask
    hoop_n_per_mm = uniform_state(fabric, leg.perimeter_mm).hoop_tension_n_per_mm
    expected_kpa = 1e3 * hoop_n_per_mm * leg.curvature_per_mm(np.arctan2(x[band, 1], x[band, 0]))
    # relative to the local N kappa, or to its mean where the curvature falls towards 0 on the flats
    deviation = np.abs(res.contact_pressure_kpa[band] - expected_kpa) / np.maximum(expected_kpa, expected_kpa.mean())
    print(f"superellipse leg: band mean {res.mean_pressure_kpa:.4f} kPa, N kappa {expected_kpa.min():.3f} to "
          f"{expected_kpa.max():.3f} kPa, largest deviation of p from N kappa {100 * deviation.max():.2f} % "
          f"({res.report['model']['kind']} model)")
    np.savetxt(folder / "lin.csv", np.column_stack([fabric.yarn.strain, fabric.yarn.force_n]), delimiter=",",
               header="strain,force_n", comments="", fmt="%.17g")
    (folder / "superellipse.toml").write_text(
        "[zone]\ninitial_perimeter_mm = 90\ncourse_density_per_mm = 1.0\nlength_mm = 40\nhelices = 0\n"
        "[yarn]\ncurve = \"lin.csv\"\n"
        "[leg]\nshape = \"superellipse\"\nperimeter_mm = 120\naspect_ratio = 1.2\nexponent = 4\n")
    from_file = cf.solve(cf.Scene.read(folder / "superellipse.toml"))
    print(f"superellipse from a scene file: band mean {from_file.mean_pressure_kpa:.4f} kPa")


def foundation_check(folder, k_kpa_per_mm=0.1):
    """The paper ankle on a 230 mm cylinder without and with the foundation; print its effect and closed form."""
    fabric, leg = cf.Fabric.paper("ankle"), cf.Cylinder(230.0)
    bare = cf.solve(fabric, leg)
    sprung = cf.solve(fabric, leg, items=[ElasticFoundation(k_kpa_per_mm)])
    rest_radius = fabric.zone.initial_perimeter_mm / (2 * math.pi)
    closed_form = k_kpa_per_mm * (leg.radius_mm - rest_radius) / (leg.radius_mm / rest_radius)
    effect = sprung.mean_pressure_kpa - bare.mean_pressure_kpa
    print(f"foundation item: band mean {bare.mean_pressure_kpa:.4f} -> {sprung.mean_pressure_kpa:.4f} kPa, "
          f"effect {effect:.5f} kPa, closed form {closed_form:.5f} kPa ({sprung.report['model']['kind']} model)")
    (folder / "sprung.toml").write_text('[zone]\npreset = "ankle"\n[leg]\nperimeter_mm = 230\n'
                                        f'[[item]]\nkind = "elastic-foundation"\nstiffness_kpa_per_mm = {k_kpa_per_mm}\n')
    from_file = cf.solve(cf.Scene.read(folder / "sprung.toml"))
    print(f"foundation from a scene file: band mean {from_file.mean_pressure_kpa:.4f} kPa")


def main():
    with tempfile.TemporaryDirectory() as folder:
        superellipse_check(Path(folder))
        foundation_check(Path(folder))


if __name__ == "__main__":
    main()
