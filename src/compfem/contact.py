"""Augmented-Lagrangian frictionless node-to-surface contact between the fabric and a rigid leg.

Per node a with gap g_a (>= 0 required), multiplier lam_a >= 0 and penalty eps_a (N/mm), the
normal contact force is t_a = ramp(lam_a - eps_a g_a) (N), pushing the fabric outward, from

    Pi_c = sum_a (T(lam_a - eps_a g_a) - lam_a^2 / 2) / eps_a,   T' = ramp.

ramp is max(u, 0) rounded on |u| < delta (C1, exact outside that band): a node at the very edge of
contact then cannot flip Newton's active set back and forth. delta is a small fraction of the
typical nodal force. Between Newton solves the multipliers are updated (Uzawa) lam_a <- t_a until
the penetration is below tolerance.
"""

from dataclasses import dataclass

import numpy as np


def ramp(u, delta):
    """(t, dt/du, integral T) of the C1-rounded max(u, 0) with half-width delta."""
    band = np.abs(u) < delta
    pos = u >= delta
    t = np.where(pos, u, np.where(band, (u + delta) ** 2 / (4 * delta), 0.0))
    dt = np.where(pos, 1.0, np.where(band, (u + delta) / (2 * delta), 0.0))
    T = np.where(pos, 0.5 * u * u + delta * delta / 6, np.where(band, (u + delta) ** 3 / (12 * delta), 0.0))
    return t, dt, T


@dataclass
class RigidContact:
    """The contact of the fabric's nodes with a rigid leg, an item of the System (see `system`).

    Multipliers (N), penalties (N/mm) per node, rounding width (N) and gap offset (mm). nodes: the nodes
    that touch (a boolean mask; None: all). A sector's image nodes do not: their masters, whose DOFs they
    share, carry the contact, so a leg that tapers over the screw rise does not ask one DOF for two gaps."""

    leg: object
    multiplier_n: np.ndarray
    penalty_n_per_mm: np.ndarray
    offset_mm: float = 0.0
    smoothing_n: float = 0.0
    nodes: np.ndarray | None = None

    def _ramp(self, x):
        g = self.leg.gap(x, self.offset_mm)
        u = self.multiplier_n - self.penalty_n_per_mm * g
        if self.smoothing_n > 0:
            t, dt, T = ramp(u, self.smoothing_n)
        else:
            t = np.maximum(u, 0.0)
            t, dt, T = t, (u > 0).astype(float), 0.5 * t * t
        if self.nodes is not None:
            t, dt, T = t * self.nodes, dt * self.nodes, T * self.nodes
        return t, dt, T

    def _gap(self, x):
        g = self.leg.gap(x, self.offset_mm)
        return g if self.nodes is None else np.where(self.nodes, g, np.inf)

    def multiplier_force(self, x):
        """t_a = ramp(lam_a - eps_a g_a) for every node (N per unit gap gradient): the Uzawa update."""
        return self._ramp(x)[0]

    def normal_force(self, x):
        """Normal contact force t_a |grad g_a| (N) for every node (t_a where the gap is a distance)."""
        return self._ramp(x)[0] * np.linalg.norm(self.leg.gap_gradient(x), axis=1)

    def force_slope(self, x):
        """dt_a/du_a of each node's contact force with respect to u = multiplier - eps g (0 out of contact,
        1 in full contact, in between on the rounded band)."""
        return self._ramp(x)[1]

    def assemble(self, state, out):
        """The System item: the contact's energy, Cartesian forces (counted in the reference force) and nodal
        tangents at the state's fabric positions."""
        energy, forces, K = self.potential(state.x, tangent=out.tangent)
        out.add_energy(energy)
        out.add_cartesian_force(forces, external=True)
        if out.tangent:
            out.add_cartesian_node_blocks(K)

    def update(self, state):
        self.update_multipliers(state.x)

    def constraint_error_mm(self, state):
        return self.gap_error_mm(state.x)

    def potential(self, x, *, tangent=True):
        """(energy, nodal forces (n, 3) = dPi_c/dx, nodal tangents (n, 3, 3) or None)."""
        multiplier, eps = self.multiplier_n, self.penalty_n_per_mm
        t, dt, T = self._ramp(x)
        energy = float(np.sum((T - 0.5 * multiplier * multiplier) / eps) if self.nodes is None
                       else np.sum(((T - 0.5 * multiplier * multiplier) / eps)[self.nodes]))
        n = self.leg.gap_gradient(x)
        forces = -t[:, None] * n
        K = None
        if tangent:
            K = (dt * eps)[:, None, None] * (n[:, :, None] * n[:, None, :])
            K -= t[:, None, None] * self.leg.gap_hessian(x)
        return energy, forces, K

    def update_multipliers(self, x):
        """Uzawa update multiplier <- t(multiplier - eps g)."""
        self.multiplier_n = self.multiplier_force(x)

    def gap_error_mm(self, x):
        """Largest violation of the contact conditions (mm): penetration anywhere, or an open gap
        at a node that still carries the full (unrounded) contact force."""
        g = self._gap(x)
        active = self.multiplier_n - self.penalty_n_per_mm * g >= self.smoothing_n
        open_gap = float(g[active].max()) if np.any(active) else 0.0
        return max(0.0, -float(g.min()), open_gap)

    def penetration_mm(self, x):
        """Largest penetration of the contact surface (mm), 0 if none."""
        return float(max(0.0, -self._gap(x).min()))


def area_on_leg(area_mm2, leg, x):
    """Nodal tributary areas (mm^2) of fabric points x (n, 3) projected radially onto the leg: the area
    each nodal contact force is spread over for the pressure (the fabric's midsurface lies at radius rho,
    outside the leg's surface radius r by the gap and any contact offset)."""
    x = leg.to_local(x)
    rho = np.hypot(x[:, 0], x[:, 1])
    r = leg.section_radius(np.arctan2(x[:, 1], x[:, 0]), x[:, 2])
    return area_mm2 * r / np.maximum(rho, 1e-300)


def contact_penalties(model, options, strain_hint):
    """Per-node contact penalty (N/mm) of the options' penalty_factor x default_penalty."""
    return options.penalty_factor * default_penalty(model, strain_hint)


def contact_smoothing_n(options, multiplier_n):
    """Half-width (N) of the rounded contact ramp: the options' smoothing x penalty_factor x the median
    nodal multiplier."""
    return options.smoothing * options.penalty_factor * float(np.median(multiplier_n))


def default_penalty(model, strain_hint):
    """Per-node penalty (N/mm): penalty per area ~ membrane + yarn stiffness / element size^2, with the
    materials and element size where each node lies."""
    mesh = model.mesh
    k_eff = np.zeros(mesh.n_nodes)
    for _, shell, yarn, mask in model.fabric.material_groups(mesh.node_courses):
        k_yarn = 0.0
        if yarn is not None:
            eps = np.clip(np.array([max(strain_hint, 1e-3)]), 0, yarn.max_strain)
            F, dF = yarn.force_and_stiffness(eps)
            k_yarn = max(float(dF[0]), float(F[0] / eps[0]))
        course_density = 1.0 / mesh.zone.course_height_at_course(mesh.node_courses[mask])
        k_eff[mask] = shell.plane_stress_modulus + course_density * k_yarn
    size = np.minimum(mesh.node_width_mm, mesh.node_height_mm)
    area = model.reference_nodal_area
    if model.contact_nodes is not None:  # a sector's master touches for its images too: their area with its own
        area = np.bincount(mesh.master_node, area, minlength=mesh.n_nodes)[mesh.master_node]
    return k_eff * area / size**2
