"""Fabric description and the discrete model: residual, tangent and energy of the hybrid tube.

The loop structure is a total-Lagrangian membrane on the scikit-fem strip basis (bilinear quads,
2x2 Gauss); the inlay yarns are two-node trusses with the yarn's force-strain law. Everything is
vectorised over elements and assembled into a sparsity pattern built once per model.
"""

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import skfem

from .dofs import to_cylindrical
from .errors import InputError
from .knit import Zone, paper_zone
from .materials.membrane import Hencky, MembraneLaw
from .materials.yarn import YarnCurve, default_yarn_curve
from .mesh import TubeMesh, check_refine

PAPER_SHELL = Hencky(E_mpa=0.02, nu=0.1)


@dataclass(frozen=True, eq=False)
class Fabric:
    """A knitted zone with its materials: loop-structure membrane law and inlay-yarn curve.

    shell   membrane law (its thickness is taken from the zone)
    yarn    inlay-yarn YarnCurve, or None for a fabric without inlay
    refine  elements per unit-cell edge (1 = one shell element per unit cell, as in the paper)
    bending include the shell's bending stiffness D = E t^3 / (12 (1 - nu^2)) (the paper's S4 shells
            bend too). It acts on the radial waviness only, as the linearised bending of a shell
            about the leg axis: second differences of the radius along S and Z. A uniform tube has
            none, so the hoop balance is untouched; it keeps a lifted edge node from wrinkling freely.
    yarn_ends  "anchored" (default): the inlay helices end at the cut edges of the modelled section,
            where in the stocking the yarn runs on; each end node is held circumferentially, as if
            by the yarn's continuation, so its tension does not unravel the edge. "free": the ends
            are loose, the yarn tension twists the tube and tears the edge cells (slow to solve).
    """

    zone: Zone
    shell: MembraneLaw = PAPER_SHELL
    yarn: YarnCurve | None = field(default_factory=default_yarn_curve)
    refine: int = 1
    bending: bool = True
    yarn_ends: str = "anchored"

    def __post_init__(self):
        if not isinstance(self.shell, MembraneLaw):
            raise InputError(f"shell must be a membrane law (Hencky, SaintVenantKirchhoff, NeoHookean), got {self.shell!r}")
        if self.yarn is not None and not isinstance(self.yarn, YarnCurve):
            raise InputError(f"yarn must be a YarnCurve or None, got {self.yarn!r}")
        check_refine(self.refine)
        if self.yarn_ends not in ("anchored", "free"):
            raise InputError(f"yarn_ends must be 'anchored' or 'free', got {self.yarn_ends!r}")
        if self.shell.thickness_mm != self.zone.thickness_mm:
            object.__setattr__(self, "shell", self.shell.with_thickness(self.zone.thickness_mm))

    @classmethod
    def paper(cls, zone_name, **overrides):
        """The paper's fabric for zone `ankle` or `calf`: Hencky E = 0.02 MPa, nu = 0.1, shipped yarn curve."""
        return cls(paper_zone(zone_name), **overrides)

    @cached_property
    def mesh(self):
        return TubeMesh(self.zone, self.refine)


class Model:
    """Discrete hybrid tube: membrane elements + inlay connectors, with its DOF map.

    The unknowns are nodal cylindrical coordinates (rho mm, theta rad, z mm), see `dofs`. The axial
    DOFs are held (as in the paper) unless `free_z`; then only node 0's axial DOF is pinned against
    rigid axial translation. Node 0's angle is always pinned: frictionless contact on a cylinder
    leaves the rigid rotation about the leg axis free.
    """

    def __init__(self, fabric: Fabric, *, free_z=False, pin_translation=False):
        """pin_translation: also hold the circumferential DOF of the nodes a quarter and a half turn
        from node 0 on its course, which removes the rigid translations across the axis (needed when
        no leg centres the tube, e.g. under internal pressure)."""
        self.fabric = fabric
        self.pin_translation = bool(pin_translation)
        self.mesh = fabric.mesh
        self.free_z = bool(free_z)
        self.law = fabric.shell
        self.yarn = fabric.yarn
        m = self.mesh
        basis = skfem.CellBasis(m.strip, skfem.ElementQuad1(), intorder=2)
        # dN_a/dX_I at the quadrature points, (n_el, n_qp, 4, 2), and weights (n_el, n_qp)
        self._grad = np.stack([basis.basis[a][0].grad for a in range(4)]).transpose(2, 3, 0, 1).copy()
        self._shape = np.stack([np.asarray(basis.basis[a][0]) for a in range(4)]).transpose(1, 2, 0).copy()
        self._weight = basis.dx.copy()
        self.cells = m.cells.T.copy()  # (n_el, 4)
        self.connectors = m.connectors
        self.rest_length = m.connector_rest_length_mm
        self.X = m.reference_positions
        self.Q = to_cylindrical(self.X)
        self._element_dofs = (3 * self.cells[:, :, None] + np.arange(3)).ravel()
        self._connector_dofs = (3 * self.connectors[:, :, None] + np.arange(3)).ravel()
        self.bending = bool(fabric.bending)
        self._build_bending()
        self._build_dofs()
        self._build_pattern()

    # -- bending ------------------------------------------------------------------------------------
    def _build_bending(self):
        """Second-difference stencils of the radial position, weighted by sqrt(D A) / l^2."""
        law = self.law
        D = law.E_mpa * law.thickness_mm**3 / (12.0 * (1.0 - law.nu**2))  # N*mm
        area = self.mesh.element_width_mm * self.mesh.element_height_mm
        triples, weights = [], []
        for tri, spacing in self.mesh.bending_stencils:
            triples.append(tri)
            weights.append(np.tile(np.array([1.0, -2.0, 1.0]) * np.sqrt(D * area) / spacing**2, (len(tri), 1)))
        self._bending_triples = np.vstack(triples)
        self._bending_weights = np.vstack(weights)
        self.bending_stiffness_nmm = D

    def bending_energy(self, q):
        """(energy N*mm, generalised force on the radial DOFs (n_nodes,)) of the bending term."""
        if not self.bending:
            return 0.0, np.zeros(self.mesh.n_nodes)
        k = np.sum(self._bending_weights * q[self._bending_triples, 0], axis=1)
        force = np.bincount(self._bending_triples.ravel(), (self._bending_weights * k[:, None]).ravel(),
                            minlength=self.mesh.n_nodes)
        return 0.5 * float(k @ k), force

    # -- DOFs ---------------------------------------------------------------------------------------
    def _build_dofs(self):
        n = self.mesh.n_nodes
        fixed = np.zeros((n, 3), bool)
        if self.free_z:
            fixed[0, 2] = True
        else:
            fixed[:, 2] = True
        fixed[0, 1] = True
        if self.pin_translation:
            angle_from_0 = (self.Q[:, 1] - self.Q[0, 1]) % (2 * np.pi)
            off_course = np.abs(self.Q[:, 2] - self.Q[0, 2])
            for target in (0.5 * np.pi, np.pi):
                fixed[np.argmin(np.abs(angle_from_0 - target) + off_course), 1] = True
        if self.fabric.yarn is not None and self.fabric.yarn_ends == "anchored":
            fixed[self.mesh.yarn_end_nodes, 1] = True
        self.fixed = fixed.ravel()
        self.free = np.flatnonzero(~self.fixed)
        self.free_index = np.full(3 * n, -1)
        self.free_index[self.free] = np.arange(len(self.free))

    @property
    def n_dofs(self):
        """Free (unknown) DOFs."""
        return len(self.free)

    def counts(self):
        return {**self.mesh.counts(), "dofs": self.n_dofs, "dofs_total": 3 * self.mesh.n_nodes}

    def _build_pattern(self):
        """CSR pattern of the free-DOF tangent, and each local entry's slot in its data array."""
        el_dofs = (3 * self.cells[:, :, None] + np.arange(3)).reshape(-1, 12)
        con_dofs = (3 * self.connectors[:, :, None] + np.arange(3)).reshape(-1, 6)
        node_dofs = (3 * np.arange(self.mesh.n_nodes)[:, None] + np.arange(3))
        bend_dofs = 3 * self._bending_triples  # radial DOFs only
        blocks = [el_dofs, con_dofs, node_dofs, bend_dofs]
        rows, cols = [], []
        for d in blocks:
            k = d.shape[1]
            rows.append(np.repeat(d, k, axis=1).ravel())
            cols.append(np.tile(d, (1, k)).ravel())
        r = self.free_index[np.concatenate(rows)]
        c = self.free_index[np.concatenate(cols)]
        keep = (r >= 0) & (c >= 0)
        n = self.n_dofs
        keys = r[keep].astype(np.int64) * n + c[keep]
        unique, slot = np.unique(keys, return_inverse=True)
        self._pattern_indices = (unique % n).astype(np.int32)
        self._pattern_indptr = np.searchsorted(unique // n, np.arange(n + 1)).astype(np.int32)
        slots = np.full(len(r), -1)
        slots[keep] = slot
        sizes = np.cumsum([0] + [d.size * d.shape[1] for d in blocks])
        self._slots = [slots[sizes[i]:sizes[i + 1]] for i in range(4)]
        self._keep = [s >= 0 for s in self._slots]
        self._nnz = len(unique)
        # the bending stiffness is constant in the cylindrical unknowns: assemble it once
        K = self._bending_weights[:, :, None] * self._bending_weights[:, None, :]
        self._bending_data = np.bincount(self._slots[3][self._keep[3]], weights=K.ravel()[self._keep[3]],
                                         minlength=self._nnz)

    def csr(self, element_blocks, connector_blocks, node_blocks):
        """Assemble local blocks (n, 12, 12), (n, 6, 6), (n_nodes, 3, 3) into the free-DOF CSR matrix."""
        data = self._bending_data.copy() if self.bending else np.zeros(self._nnz)
        for blocks, slots, keep in zip((element_blocks, connector_blocks, node_blocks), self._slots, self._keep):
            if blocks is not None:
                data += np.bincount(slots[keep], weights=blocks.ravel()[keep], minlength=self._nnz)
        return sp.csr_matrix((data, self._pattern_indices, self._pattern_indptr), shape=(self.n_dofs,) * 2)

    def scatter_free(self, nodal):
        """(n_nodes, 3) nodal vector -> free-DOF vector."""
        return nodal.ravel()[self.free]

    def expand(self, q, du_free):
        """q + du on the free DOFs, as a new (n_nodes, 3) array."""
        y = q.copy().ravel()
        y[self.free] += du_free
        return y.reshape(q.shape)

    # -- membrane -----------------------------------------------------------------------------------
    def _deformation_gradient(self, x):
        xe = x[self.cells]  # (e, 4, 3)
        return np.einsum("eai,eqaI->eqiI", xe, self._grad, optimize=True)

    @staticmethod
    def _cauchy_green(F):
        return (
            np.einsum("eqi,eqi->eq", F[..., 0], F[..., 0]),
            np.einsum("eqi,eqi->eq", F[..., 1], F[..., 1]),
            np.einsum("eqi,eqi->eq", F[..., 0], F[..., 1]),
        )

    def membrane(self, x, *, tangent=True):
        """(energy N*mm, element forces (e, 12), element tangents (e, 12, 12) or None)."""
        F = self._deformation_gradient(x)
        C = self._cauchy_green(F)
        W, S, D = self.law.evaluate(C, tangent=tangent)
        energy = float(np.sum(self._weight * W))
        G = self._grad
        # B[e, q, v, a, i]: virtual Green-Lagrange strain (Voigt v) per nodal DOF (a, i)
        B = np.empty(F.shape[:2] + (3, 4, 3))
        B[:, :, 0] = G[:, :, :, 0, None] * F[:, :, None, :, 0]
        B[:, :, 1] = G[:, :, :, 1, None] * F[:, :, None, :, 1]
        B[:, :, 2] = G[:, :, :, 1, None] * F[:, :, None, :, 0] + G[:, :, :, 0, None] * F[:, :, None, :, 1]
        B = B.reshape(F.shape[:2] + (3, 12))
        wS = S.transpose(1, 2, 0) * self._weight[..., None]  # (e, q, 3)
        forces = np.einsum("eqvA,eqv->eA", B, wS, optimize=True)
        if not tangent:
            return energy, forces, None
        ne, nq = F.shape[:2]
        DB = np.matmul(D.transpose(2, 3, 0, 1) * self._weight[..., None, None], B)  # (e, q, 3, 12)
        K = np.matmul(B.reshape(ne, nq * 3, 12).transpose(0, 2, 1), DB.reshape(ne, nq * 3, 12))
        # geometric stiffness: dN_a . S . dN_b on each Cartesian component
        Smat = np.stack([np.stack([wS[..., 0], wS[..., 2]], -1), np.stack([wS[..., 2], wS[..., 1]], -1)], -2)
        Kg = np.einsum("eqaI,eqIJ,eqbJ->eab", G, Smat, G, optimize=True)
        K = K.reshape(ne, 4, 3, 4, 3)
        K += Kg[:, :, None, :, None] * np.eye(3)[None, None, :, None, :]
        return energy, forces, K.reshape(ne, 12, 12)

    def membrane_fields(self, x):
        """Per element: area stretch J, hoop and axial stretch (sqrt C11, sqrt C22), thickness (mm)."""
        F = self._deformation_gradient(x)
        c11, c22, c12 = (c.mean(axis=1) for c in self._cauchy_green(F))
        I1 = c11 + c22
        J = np.sqrt(np.maximum(c11 * c22 - c12 * c12, 0.0))
        return {
            "area_stretch": J,
            "hoop_stretch": np.sqrt(c11),
            "axial_stretch": np.sqrt(c22),
            "thickness_mm": self.law.thickness_mm * self.law.thickness_stretch(I1, J),
        }

    def current_nodal_area(self, x):
        """Tributary area of each node on the deformed midsurface (mm^2): integral of N_a dA."""
        F = self._deformation_gradient(x)
        c11, c22, c12 = self._cauchy_green(F)
        dA = self._weight * np.sqrt(np.maximum(c11 * c22 - c12 * c12, 0.0))
        contrib = np.einsum("eqa,eq->ea", self._shape, dA)
        return np.bincount(self.cells.ravel(), contrib.ravel(), minlength=self.mesh.n_nodes)

    @cached_property
    def reference_nodal_area(self):
        return self.current_nodal_area(self.X)

    # -- connectors ---------------------------------------------------------------------------------
    def connector_state(self, x):
        """(strain, current length mm, unit direction (n, 3)) of every connector."""
        a, b = self.connectors.T
        d = x[b] - x[a]
        length = np.linalg.norm(d, axis=1)
        return length / self.rest_length - 1.0, length, d / length[:, None]

    def connector_forces(self, x):
        """Axial force (N) of every connector, with the curve extended linearly past its data."""
        if self.yarn is None:
            return np.zeros(len(self.connectors))
        eps, _, _ = self.connector_state(x)
        return self.yarn.force_and_stiffness(eps, extrapolate="linear")[0]

    def connectors_assembly(self, x, *, tangent=True):
        """(energy N*mm, connector forces (n, 6), tangents (n, 6, 6) or None)."""
        if self.yarn is None:
            return 0.0, None, None
        eps, length, n = self.connector_state(x)
        F, k = self.yarn.force_and_stiffness(eps, extrapolate="linear")
        energy = float(np.sum(self.rest_length * self.yarn.work(eps)))
        fb = F[:, None] * n
        forces = np.concatenate([-fb, fb], axis=1)
        if not tangent:
            return energy, forces, None
        nn = n[:, :, None] * n[:, None, :]
        Kc = (k / self.rest_length)[:, None, None] * nn + (F / length)[:, None, None] * (np.eye(3) - nn)
        K = np.empty((len(F), 2, 3, 2, 3))
        K[:, 0, :, 0] = Kc
        K[:, 1, :, 1] = Kc
        K[:, 0, :, 1] = -Kc
        K[:, 1, :, 0] = -Kc
        return energy, forces, K.reshape(-1, 6, 6)

    # -- whole fabric -------------------------------------------------------------------------------
    def internal(self, x, *, tangent=True):
        """(energy, nodal internal force (n_nodes, 3), element blocks, connector blocks)."""
        e_m, f_m, K_m = self.membrane(x, tangent=tangent)
        e_c, f_c, K_c = self.connectors_assembly(x, tangent=tangent)
        n = self.mesh.n_nodes
        f = np.bincount(self._element_dofs, f_m.ravel(), minlength=3 * n)
        if f_c is not None:
            f += np.bincount(self._connector_dofs, f_c.ravel(), minlength=3 * n)
        return e_m + e_c, f.reshape(n, 3), K_m, K_c
