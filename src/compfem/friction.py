"""Regularised Coulomb friction between the fabric and a rigid leg (off by default: mu = 0).

The tangential force on a contact node opposes its slip over the leg and is bounded by mu times its
normal force. Coulomb's law is regularised two ways, one per solver:

- static (`RigidFriction`, an item of the System): an elastic slip distance s0 (`slip_mm`). Per node the
  slip g (mm) is measured from an anchor on the leg in the fabric's own surface coordinates
  g = (r_a (theta - theta_a), z - z_a) (r_a the node's radius when anchored; on a taper the axial part
  is the height, not the meridian arc: 1 - cos(taper) off, 1e-3 at 2.6 deg). The force is the gradient of

      psi(g) = b |g|^2 / (2 s0)          |g| <= s0   (stick: an elastic spring of stiffness b / s0)
      psi(g) = b (|g| - s0 / 2)          |g| >  s0   (slip: |force| = b)

  with the bound b = mu lam on the contact's normal multiplier lam. Inside one Newton solve lam is fixed
  (Tresca's law: a potential, so a symmetric tangent and the energy line search hold); the
  augmented-Lagrangian updates set lam to the normal force, and with it b to mu t_N (Coulomb's law), until
  the bound's error, as a slip distance, is below the gap tolerance. Between load steps the anchors of
  slipping nodes follow them (the backward-Euler return mapping of the elastic-slip law: the anchor is
  moved along g until |g| = s0), the anchors of nodes out of contact sit on the node: the stick/slip
  history the leg's growth leaves.
- explicit (`viscous_friction`): a slip velocity v0: force = -mu t_N v_T / sqrt(|v_T|^2 + v0^2), v_T the
  tangential velocity relative to the leg (within 1 - v0^2 / (2 |v_T|^2) of Coulomb once |v_T| >> v0).

`coulomb_force` is the full Coulomb law of the static regularisation (b = mu t_N(x)) with its
non-symmetric tangent, which the tests check by finite differences.
"""

import math
from dataclasses import dataclass

import numpy as np

from .errors import InputError, _as_number

#: above this a friction coefficient is not a fabric's on skin (textile on skin is about 0.2-0.7)
MAX_PLAUSIBLE_FRICTION = 1.5
#: the static regularisation's elastic slip distance (mm): a tenth of a yarn's diameter
DEFAULT_SLIP_MM = 0.01
#: the explicit slide's regularising slip velocity (mm/s), 1/200 of its default pull speed
DEFAULT_SLIP_SPEED_MM_PER_S = 1.0


def check_friction(mu):
    """float(mu) for a friction coefficient mu >= 0 (finite), else an InputError naming the range."""
    value = _as_number("friction", mu)
    if not (math.isfinite(value) and value >= 0.0):
        raise InputError(f"friction (the Coulomb coefficient mu between fabric and leg) must be finite and >= 0, got {mu!r}")
    return value


def friction_warnings(mu):
    """The warning for an implausible friction coefficient (above MAX_PLAUSIBLE_FRICTION), as a list."""
    if mu > MAX_PLAUSIBLE_FRICTION:
        return [f"friction = {mu:g} is above {MAX_PLAUSIBLE_FRICTION:g}; a knitted fabric on skin has a Coulomb "
                f"coefficient of about 0.2-0.7: was a percentage or an angle given?"]
    return []


def slip_law(slip_mm, bound_n, slip_scale_mm):
    """The elastic-slip law psi(g) of the static regularisation, per node.

    Parameters
    ----------
    slip_mm : (n, 2) slip from the anchor (mm)
    bound_n : (n,) slip bound b = mu lam (N)
    slip_scale_mm : elastic slip distance s0 (mm)

    Returns
    -------
    energy_nmm (n,), force_n (n, 2) = dpsi/dg, stiffness_n_per_mm (n, 2, 2) = d2psi/dg2, sticking (n,) bool
    """
    g = np.asarray(slip_mm, dtype=float)
    b = np.asarray(bound_n, dtype=float)
    size = np.sqrt(np.einsum("ni,ni->n", g, g))
    stick = size <= slip_scale_mm
    safe = np.where(stick, 1.0, size)
    e = g / safe[:, None]
    energy = np.where(stick, 0.5 * b * size**2 / slip_scale_mm, b * (size - 0.5 * slip_scale_mm))
    force = np.where(stick[:, None], (b / slip_scale_mm)[:, None] * g, b[:, None] * e)
    eye = np.eye(2)[None]
    K_slip = (b / safe)[:, None, None] * (eye - e[:, :, None] * e[:, None, :])
    K = np.where(stick[:, None, None], (b / slip_scale_mm)[:, None, None] * eye, K_slip)
    return energy, force, K, stick


def coulomb_force(slip_mm, normal_force_n, mu, slip_scale_mm):
    """The regularised Coulomb force with the bound on the current normal force, b = mu t_N.

    Returns (force (n, 2) N, d force / d slip (n, 2, 2) N/mm, d force / d t_N (n, 2)): with t_N a function
    of the normal gap, the tangent of the frictional residual couples slip to gap through the last,
    non-symmetrically."""
    _, force, K, stick = slip_law(slip_mm, mu * np.asarray(normal_force_n, dtype=float), slip_scale_mm)
    g = np.asarray(slip_mm, dtype=float)
    size = np.sqrt(np.einsum("ni,ni->n", g, g))
    direction = np.where(stick[:, None], g / slip_scale_mm, g / np.where(stick, 1.0, size)[:, None])
    return force, K, mu * direction


def viscous_friction(velocity_mm_per_s, normal, normal_force_n, mu, slip_speed_mm_per_s):
    """The explicit slide's regularised Coulomb force, as a viscosity per node.

    Parameters
    ----------
    velocity_mm_per_s : (n, 3) velocity of each node relative to the rigid leg (mm/s)
    normal : (n, 3) unit outward normal of the leg at each node
    normal_force_n : (n,) normal contact force (N)
    mu : friction coefficient
    slip_speed_mm_per_s : regularising slip velocity v0 (mm/s)

    Returns
    -------
    viscosity_n_s_per_mm (n,) c = mu t_N / sqrt(|v_T|^2 + v0^2): the force is -c v_T, v_T = P v, P = I - n n^T
    """
    v = np.asarray(velocity_mm_per_s, dtype=float)
    v_t = v - np.einsum("ni,ni->n", v, normal)[:, None] * normal
    speed2 = np.einsum("ni,ni->n", v_t, v_t)
    return mu * np.maximum(normal_force_n, 0.0) / np.sqrt(speed2 + slip_speed_mm_per_s**2)


@dataclass
class RigidFriction:
    """Regularised Coulomb friction of the fabric's contact nodes on a rigid leg, an item of the System.

    contact: the RigidContact item whose normal multipliers bound the friction (it is listed before this
    item, so that its update runs first); anchor_theta_rad, anchor_z_mm, anchor_radius_mm: each node's anchor
    (n,) on the leg; nodes: the nodes that touch (a boolean mask, None: all). The bound is b = mu x the
    contact's multipliers, set when the item is made and at each update."""

    contact: object
    mu: float
    slip_mm: float
    anchor_theta_rad: np.ndarray
    anchor_z_mm: np.ndarray
    anchor_radius_mm: np.ndarray
    nodes: np.ndarray | None = None

    unknowns = ("fabric",)
    state_only = False

    def __post_init__(self):
        self.bound_n = self._bound(self.contact.multiplier_n)

    @classmethod
    def anchored_at(cls, contact, mu, slip_mm, q, nodes=None):
        """Friction with every node anchored where it is, at cylindrical positions q (n, 3)."""
        q = np.asarray(q, dtype=float)
        return cls(contact, mu, slip_mm, q[:, 1].copy(), q[:, 2].copy(), q[:, 0].copy(), nodes)

    def _bound(self, multiplier_n):
        b = self.mu * np.maximum(np.broadcast_to(multiplier_n, self.anchor_z_mm.shape), 0.0)
        return b if self.nodes is None else b * self.nodes

    def slip_mm_at(self, q):
        """Slip (n, 2) mm of each node from its anchor: (r_a (theta - theta_a), z - z_a)."""
        return np.column_stack([self.anchor_radius_mm * (q[:, 1] - self.anchor_theta_rad), q[:, 2] - self.anchor_z_mm])

    def assemble(self, state, out):
        """The System item: energy, forces in the cylindrical unknowns (counted in the reference) and node blocks."""
        energy, force, K, _ = slip_law(self.slip_mm_at(state.q), self.bound_n, self.slip_mm)
        r = self.anchor_radius_mm
        generalised = np.zeros((len(r), 3))
        generalised[:, 1] = r * force[:, 0]
        generalised[:, 2] = force[:, 1]
        out.add_energy(float(np.sum(energy)))
        out.add_generalised_force(generalised, external=True)
        if out.tangent:
            blocks = np.zeros((len(r), 3, 3))
            blocks[:, 1, 1] = r * r * K[:, 0, 0]
            blocks[:, 1, 2] = blocks[:, 2, 1] = r * K[:, 0, 1]
            blocks[:, 2, 2] = K[:, 1, 1]
            out.add_blocks("node", blocks)

    def update(self, state):
        """Coulomb's bound on the contact's updated multipliers: b = mu lam."""
        self.bound_n = self._bound(self.contact.multiplier_n)

    def bound_error_n(self, state):
        """Largest |mu t_N - b| (N) over the nodes: how far the bound used is from Coulomb's."""
        t = self.contact.multiplier_force(state.x)
        return float(np.max(np.abs(self._bound(t) - self.bound_n), initial=0.0))

    def constraint_error_mm(self, state):
        """The bound's error as a slip distance (mm): s0 |mu t_N - b| / max(mu t_N), 0 without friction."""
        t = self.contact.multiplier_force(state.x)
        scale = float(np.max(self._bound(t), initial=0.0))
        return 0.0 if scale <= 0.0 else self.slip_mm * self.bound_error_n(state) / scale

    def returned(self, q):
        """The anchors after the converged state q (n, 3) (return mapping): a slipping node's anchor moved
        along its slip until |g| = s0, a node without friction force (out of contact) anchored on itself,
        each at its current radius. A new RigidFriction of the same contact."""
        g = self.slip_mm_at(q)
        size = np.sqrt(np.einsum("ni,ni->n", g, g))
        elastic = g * np.minimum(1.0, self.slip_mm / np.maximum(size, 1e-300))[:, None]
        elastic[self.bound_n <= 0.0] = 0.0
        radius = np.maximum(q[:, 0], 1e-300)
        return RigidFriction(self.contact, self.mu, self.slip_mm, q[:, 1] - elastic[:, 0] / radius,
                             q[:, 2] - elastic[:, 1], radius.copy(), self.nodes)

    def state_counts(self, q):
        """{"stick": nodes in contact within s0 of their anchor, "slip": nodes beyond it}."""
        g = self.slip_mm_at(q)
        size = np.sqrt(np.einsum("ni,ni->n", g, g))
        touching = self.bound_n > 0.0
        return {"stick": int(np.sum(touching & (size <= self.slip_mm))), "slip": int(np.sum(touching & (size > self.slip_mm)))}

    def forces_n(self, q):
        """Tangential force (n, 2) N on each node from the leg: (hoop, axial), opposing its slip."""
        _, force, _, _ = slip_law(self.slip_mm_at(q), self.bound_n, self.slip_mm)
        return -force
