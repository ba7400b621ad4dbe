"""Parts of your own, in one file: a new item of the System, registered for scene files, solved through
cf.solve and a scene file, and held to its closed form.

The item is an elastic foundation: a spring of stiffness k per area (kPa per mm of radial displacement)
between each fabric node and its knitted radius R0, as a soft layer knitted under the stocking would
pull it back. On a cylinder of radius R the fabric lies on the leg, so the spring adds k (R - R0) of
knitted area to each node's contact force: the pressure rises by k (R - R0) / lambda on the stretched
area (lambda = R / R0 the hoop stretch). The scene file names it in an [[item]] table.

Run:  python examples/09_parts_of_your_own.py
"""

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import compfem as cf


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


fabric = cf.Fabric.paper("ankle")
leg = cf.Cylinder(230.0)
k = 0.1  # kPa / mm
bare = cf.solve(fabric, leg)
sprung = cf.solve(fabric, leg, items=[ElasticFoundation(k)])
rest_radius = fabric.zone.initial_perimeter_mm / (2 * math.pi)
stretch = leg.radius_mm / rest_radius
closed_form = k * (leg.radius_mm - rest_radius) / stretch
effect = sprung.mean_pressure_kpa - bare.mean_pressure_kpa
print(f"foundation item: band mean {bare.mean_pressure_kpa:.4f} -> {sprung.mean_pressure_kpa:.4f} kPa, "
      f"effect {effect:.5f} kPa, closed form {closed_form:.5f} kPa ({sprung.report['model']['kind']} model)")

with tempfile.TemporaryDirectory() as folder:
    scene_file = Path(folder) / "sprung.toml"
    scene_file.write_text(f"""
[zone]
preset = "ankle"
[leg]
perimeter_mm = 230
[[item]]
kind = "elastic-foundation"
stiffness_kpa_per_mm = {k}
""")
    scene = cf.Scene.read(scene_file)
    from_file = cf.solve(scene)
print(f"foundation from a scene file: band mean {from_file.mean_pressure_kpa:.4f} kPa")
