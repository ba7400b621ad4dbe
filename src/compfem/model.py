"""Fabric description and the discrete model: residual, tangent and energy of the hybrid tube.

The loop structure is a total-Lagrangian membrane on the scikit-fem strip basis (bilinear quads,
2x2 Gauss); the inlay yarns are two-node trusses with the yarn's force-strain law. Everything is
vectorised over elements and assembled into a sparsity pattern built once per model.
"""

import sys
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import skfem

from .dofs import to_cartesian, to_cylindrical
from .errors import InputError, check_positive
from .knit import Zone, paper_zone
from .materials.membrane import VOIGT_PAIRS, Hencky, MembraneLaw
from .materials.yarn import YarnCurve, default_yarn_curve
from .mesh import SectorMesh, TubeMesh, check_refine

PAPER_SHELL = Hencky()  # the paper's E = 0.02 MPa, nu = 0.1
ELEMENT_CHUNK = 65536  # elements per chunk of tangent assembly (about 0.3 GB of local blocks)


@dataclass(frozen=True, eq=False)
class Fabric:
    """A knitted zone with its materials: loop-structure membrane law and inlay-yarn curve.

    Parameters
    ----------
    zone : Zone
        The knit: relaxed perimeter P0 (mm), course density Cd (courses per mm), length and thickness (mm).
    shell : MembraneLaw, optional
        The loop structure's membrane law (default the paper's Hencky, E 0.02 MPa, nu 0.1); it takes the
        zone's thickness (a law given another thickness is an InputError).
    yarn : YarnCurve or None, optional
        The inlay yarn's force (N) against strain; None for a fabric without inlay. Default: the curve
        identified from the paper.
    refine : int, optional
        Elements per unit-cell edge (count; 1 = one shell element per unit cell, as in the paper).
    bending : bool, optional
        Include the shell's bending stiffness D = E t^3 / (12 (1 - nu^2)) (the paper's S4 shells bend
        too). It acts on the radial waviness only, as the linearised bending of a shell about the leg
        axis: a uniform tube has none, so the hoop balance is untouched; it keeps a lifted edge node
        from wrinkling freely.
    yarn_ends : str, optional
        "anchored" (default): each inlay helix end node on the cut edges is held circumferentially, as
        if by the yarn's continuation in the stocking. "free": the ends are loose, the yarn tension
        twists the tube and tears the edge cells (slow to solve).

    Raises
    ------
    InputError
        A shell, yarn, refine, bending or yarn_ends outside the above, or a shell whose thickness is not
        the zone's.

    See Also
    --------
    Stocking : Several zones along the leg, knitted as one tube.
    solve : Pull the fabric onto a leg.

    Examples
    --------
    >>> import compfem as cf
    >>> fabric = cf.Fabric.paper("ankle")
    >>> fabric.zone.initial_perimeter_mm, fabric.shell.E_mpa
    (148.0, 0.02)
    >>> zone = cf.Zone(initial_perimeter_mm=160, course_density_per_mm=1.3, thickness_mm=1.2)
    >>> fabric = cf.Fabric(zone, shell=cf.Hencky(E_mpa=0.03, nu=0.2), yarn=cf.YarnCurve.linear(0.08, max_strain=2.0))
    >>> print(f"{cf.uniform_state(fabric, 240).pressure_kpa:.3f} kPa")
    1.627 kPa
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
        object.__setattr__(self, "refine", check_refine(self.refine))
        if not isinstance(self.bending, bool):
            raise InputError(f"bending must be True or False, got {self.bending!r}")
        if self.yarn_ends not in ("anchored", "free"):
            raise InputError(f"yarn_ends must be 'anchored' or 'free', got {self.yarn_ends!r}")
        self._check_zone()
        if self.shell.thickness_mm is not None and self.shell.thickness_mm != self.zone.thickness_mm:
            raise InputError(
                f"thickness: the shell law has thickness_mm = {self.shell.thickness_mm:g} but the zone has "
                f"{self.zone.thickness_mm:g} mm; give the thickness once, on the Zone (thickness_mm=...)")
        if self.shell.thickness_mm is None:
            object.__setattr__(self, "shell", self.shell.with_thickness(self.zone.thickness_mm))

    lower_edge_height_mm = None  # a zone is placed by the leg (Leg.fabric_centre_height_mm); a Stocking by its zones

    def _check_zone(self):
        if not isinstance(self.zone, Zone):
            raise InputError(f"zone must be a Zone, got {self.zone!r}")

    def material_groups(self, courses):
        """Give the materials of the items at fractional course indices (one zone here).

        Parameters
        ----------
        courses : array_like of float
            Fractional course indices from the lower edge (count).

        Returns
        -------
        list of tuple
            [(zone index, shell law, yarn curve, boolean mask over `courses`)].
        """
        return [(0, self.shell, self.yarn, np.ones(np.shape(courses), bool))]

    def __getstate__(self):  # a fabric ships without its mesh (rebuilt on first use)
        state = dict(self.__dict__)
        state.pop("mesh", None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)

    def with_refine(self, refine):
        """Return the same fabric meshed `refine` elements per unit-cell edge.

        Parameters
        ----------
        refine : int
            Elements per unit-cell edge (count).

        Returns
        -------
        Fabric
            The fabric with that refinement.
        """
        return replace(self, refine=refine)

    def screw_symmetry_breakers(self):
        """List what of this fabric breaks the tube's screw motion.

        Returns
        -------
        list of str
            The reasons (empty: nothing; the scene analysis may then model a screw-periodic sector).
        """
        if self.yarn is not None and self.yarn_ends == "free":
            return ["yarn_ends='free': the loose helix ends twist the tube"]
        return []

    @classmethod
    def paper(cls, zone_name, **overrides):
        """Build the paper's fabric for zone "ankle" or "calf" (Table 1).

        Hencky E = 0.02 MPa, nu = 0.1, the shipped yarn curve.

        Parameters
        ----------
        zone_name : str
            "ankle" or "calf".
        **overrides
            Any other Fabric field (shell, yarn, refine, bending, yarn_ends).

        Returns
        -------
        Fabric
            The paper's fabric.

        Raises
        ------
        InputError
            An unknown zone name.
        """
        return cls(paper_zone(zone_name), **overrides)

    @cached_property
    def mesh(self):
        """The fabric's tube mesh (built on first use, not pickled)."""
        return TubeMesh(self.zone, self.refine)


class Model:
    """Discrete hybrid tube: membrane elements + inlay connectors, with its DOF map.

    The unknowns are nodal cylindrical coordinates (rho mm, theta rad, z mm), see `dofs`. The axial
    DOFs are held (as in the paper) unless `free_z`; then only node 0's axial DOF is pinned against
    rigid axial translation. Node 0's angle is always pinned: frictionless contact on a cylinder
    leaves the rigid rotation about the leg axis free.

    Parameters
    ----------
    fabric : Fabric or Stocking
        The tube to discretise.
    free_z : bool or str, optional
        False: axial DOFs held; True: free; "interior": free but on the two cut edges, which stay at
        their height (the membrane then carries the axial part of the contact force on a tapered leg).
    pin_translation : bool, optional
        Also hold the circumferential DOF of the nodes a quarter and a half turn from node 0 on its
        course (removes the rigid translations across the axis where no leg centres the tube).
    sector_columns : int, optional
        Model only this many element columns (count), closed by the screw identification; exact for
        the tube's screw-invariant states (see `reduction`).
    axial_stretch : float, optional
        The held axial DOFs sit at this stretch of their reference heights (dimensionless, 1: as knitted).
    height_offset_mm : float, optional
        Height of the tube's lower edge on the leg (mm); the stretch is about that edge.
    centreline : callable, optional
        A leg's `Leg.centreline`, for a leg that follows its bend (needs the axial DOFs held).
    images_touch : bool, optional
        A sector's image nodes touch the leg too (by default only the masters do).

    Raises
    ------
    InputError
        A free_z, axial_stretch or combination outside the above.
    """

    def __init__(self, fabric: Fabric, *, free_z=False, pin_translation=False, sector_columns=None, axial_stretch=1.0,
                 height_offset_mm=0.0, centreline=None, images_touch=False):
        self.axial_stretch = check_positive("axial_stretch", axial_stretch, upper=10.0)
        if free_z not in (False, True, "interior"):
            raise InputError(f"free_z must be False, True or 'interior', got {free_z!r}")
        if free_z is True and self.axial_stretch != 1.0:
            raise InputError("axial_stretch prescribes the axial DOFs: it cannot go with free_z (drop one)")
        self.fabric = fabric
        self.pin_translation = bool(pin_translation)
        if sector_columns is None:
            self.mesh = fabric.mesh
        else:
            if pin_translation:
                raise InputError("pin_translation needs the whole tube, not a sector")
            self.mesh = SectorMesh(fabric.zone, fabric.refine, sector_columns)
        self.sector = isinstance(self.mesh, SectorMesh)
        self.free_z = free_z
        self.law = fabric.shell
        self.yarn = fabric.yarn
        m = self.mesh
        # materials by zone (a Stocking's zones may have their own): [(law, element indices)], [(yarn, connector
        # indices)]; one group covering everything for a uniform zone
        self._law_groups = [(law, np.flatnonzero(mask)) for _, law, _, mask in fabric.material_groups(m.element_courses)]
        self._yarn_groups = [(yarn, np.flatnonzero(mask)) for _, _, yarn, mask in fabric.material_groups(m.connector_courses)
                             if yarn is not None]
        basis = skfem.CellBasis(m.reference_strip, skfem.ElementQuad1(), intorder=2)
        # dN_a/dX_I at the quadrature points, (n_el, n_qp, 4, 2), and weights (n_el, n_qp)
        self._grad = np.stack([basis.basis[a][0].grad for a in range(4)]).transpose(2, 3, 0, 1).copy()
        self._shape = np.stack([np.asarray(basis.basis[a][0]) for a in range(4)]).transpose(1, 2, 0).copy()
        self._weight = basis.dx.copy()
        # a structured tube has one element shape: then F and the forces are two plain (BLAS) products
        self._one_shape = bool(np.allclose(self._grad, self._grad[:1], rtol=0, atol=1e-12 * np.abs(self._grad).max()))
        self.cells = m.cells.T.copy()  # (n_el, 4)
        self.connectors = m.connectors
        self.rest_length = m.connector_rest_length_mm
        self.height_offset_mm = float(height_offset_mm)
        self.X = m.reference_positions + np.array([0.0, 0.0, self.height_offset_mm])
        self.Q = to_cylindrical(self.X)  # the start state: the relaxed tube at the prescribed axial stretch
        self.Q[:, 2] = self.height_offset_mm + self.axial_stretch * (self.Q[:, 2] - self.height_offset_mm)
        self.contact_nodes = None  # the nodes that touch the leg (None: all)
        found = None if centreline is None else centreline(self.Q[:, 2])
        self.lateral_offset_mm = None
        if found is not None:
            if free_z:
                raise InputError("free_z on a leg that follows its centreline: each node's lateral offset is that "
                                 "of its height's section centre, which needs the axial DOFs held")
            self.lateral_offset_mm = np.column_stack([found[0], np.zeros(len(found[0]))])
        if self.sector:  # an image's angle is its master's plus the screw angle, whatever arctan2 says
            image = self.mesh.master_node != np.arange(self.mesh.n_nodes)
            self.Q[image, 1] = self.Q[self.mesh.master_node[image], 1] + self.mesh.screw_angle_rad
            # and its radius its master's (they share the radial DOF; along a stocking the knitted radius
            # differs by the change of P0 over the screw rise)
            self.Q[image, 0] = self.Q[self.mesh.master_node[image], 0]
            self.contact_nodes = None if images_touch else ~image
        self._element_dofs = (3 * self.cells[:, :, None] + np.arange(3)).ravel()
        self.connector_dofs = (3 * self.connectors[:, :, None] + np.arange(3)).ravel()
        self.bending = bool(fabric.bending)
        self._build_bending()
        self._build_dofs()
        self._build_pattern()

    # -- bending ------------------------------------------------------------------------------------
    def _build_bending(self):
        """Second-difference stencils of the radial position, weighted by sqrt(D A) / l^2."""
        mesh = self.mesh
        D = np.zeros(mesh.n_nodes)  # N*mm, by the zone each node lies in
        for _, law, _, mask in self.fabric.material_groups(mesh.node_courses):
            D[mask] = law.E_mpa * law.thickness_mm**3 / (12.0 * (1.0 - law.nu**2))
        area = mesh.node_width_mm * mesh.node_height_mm
        triples, weights = [], []
        for tri, spacing in mesh.bending_stencils:
            middle = tri[:, 1]
            triples.append(tri)
            weights.append(np.array([1.0, -2.0, 1.0]) * (np.sqrt(D[middle] * area[middle]) / spacing**2)[:, None])
        self._bending_triples = np.vstack(triples)
        self._bending_weights = np.vstack(weights)
        self.bending_stiffness_nmm = float(D.max())

    @cached_property
    def _bending_matrix(self):
        """The bending energy is 1/2 rho.Kb.rho with the constant sparse Kb = sum w w^T (N/mm)."""
        n = self.mesh.n_nodes
        t, w = self._bending_triples, self._bending_weights
        rows, cols = np.repeat(t, 3, axis=1).ravel(), np.tile(t, (1, 3)).ravel()
        vals = (w[:, :, None] * w[:, None, :]).ravel()
        return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))

    def bending_energy(self, q):
        """Energy and radial force of the linearised bending term.

        Parameters
        ----------
        q : numpy.ndarray
            (n_nodes, 3) cylindrical unknowns (rho mm, theta rad, z mm).

        Returns
        -------
        energy : float
            The bending energy (N mm).
        force : numpy.ndarray
            (n_nodes,) generalised force on the radial DOFs (N).
        """
        if not self.bending:
            return 0.0, np.zeros(self.mesh.n_nodes)
        force = self._bending_matrix @ q[:, 0]
        return 0.5 * float(q[:, 0] @ force), force

    # -- DOFs ---------------------------------------------------------------------------------------
    def _build_dofs(self):
        n = self.mesh.n_nodes
        fixed = np.zeros((n, 3), bool)
        if self.free_z == "interior":
            rows = self.mesh.node_rows
            fixed[(rows == 0) | (rows == self.mesh.element_rows), 2] = True
        elif self.free_z:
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
        master = self.mesh.master_node
        image = master != np.arange(n)
        fixed[image] = fixed[master[image]]
        self.fixed = fixed.ravel()
        self.free = np.flatnonzero(~self.fixed & ~np.repeat(image, 3))  # independent unknowns
        self.free_index = np.full(3 * n, -1)
        self.free_index[self.free] = np.arange(len(self.free))
        # an image node's DOFs are its master's (the screw offset is constant in cylindrical DOFs)
        self.free_index = self.free_index.reshape(n, 3)[master].ravel()
        self._has_images = bool(image.any())

    @property
    def n_dofs(self):
        """Free (unknown) DOFs."""
        return len(self.free)

    def counts(self):
        """Count the mesh's nodes, elements and connectors, and the free and total DOFs.

        Returns
        -------
        dict
            The mesh's counts and "dofs", "dofs_total" (count).
        """
        return {**self.mesh.counts(), "dofs": self.n_dofs, "dofs_total": 3 * self.mesh.n_nodes}

    def _build_pattern(self):
        """CSR pattern (int32) of the free-DOF tangent and the free DOF indices of every local block;
        the kernels find each entry's slot by binary search in its row."""
        n = self.n_dofs
        free_index = self.free_index.astype(np.int32)
        self._block_dofs = {
            "element": free_index[(3 * self.cells[:, :, None] + np.arange(3)).reshape(-1, 12)],
            "connector": free_index[(3 * self.connectors[:, :, None] + np.arange(3)).reshape(-1, 6)],
            "node": free_index[3 * np.arange(self.mesh.n_nodes)[:, None] + np.arange(3)],
            "bending": free_index[3 * self._bending_triples],  # radial DOFs only
        }
        self._block_nodes = {"element": self.cells, "connector": self.connectors,
                             "node": np.arange(self.mesh.n_nodes)[:, None]}

        from . import kernels

        self._pattern_indptr, self._pattern_indices = kernels.csr_pattern(n, list(self._block_dofs.values()))
        self._nnz = len(self._pattern_indices)
        # the bending stiffness is constant in the cylindrical unknowns: assemble it once
        self._bending_data = self.zero_data()
        if self.bending:
            w = self._bending_weights
            self.add_blocks(self._bending_data, "bending", w[:, :, None] * w[:, None, :])

    def add_blocks(self, data, kind, blocks, *, q=None):
        """Add local tangent blocks in the free unknowns into CSR data.

        With the cylindrical positions q, the blocks are Cartesian and are pulled back to the cylindrical
        unknowns first (T^T K T).

        Parameters
        ----------
        data : numpy.ndarray
            (nnz,) CSR data of the tangent's pattern (N/mm), added to in place.
        kind : str
            "element" (m, 12, 12), "connector" (m, 6, 6), "node" (m, 3, 3) or "bending" (m, 3, 3).
        blocks : numpy.ndarray
            The local blocks (N/mm).
        q : numpy.ndarray, optional
            (n_nodes, 3) cylindrical positions (rho mm, theta rad, z mm) to pull Cartesian blocks back at.
        """
        from . import kernels

        blocks = np.ascontiguousarray(blocks, dtype=float)
        if q is None:
            kernels.add_blocks(data, self._pattern_indptr, self._pattern_indices, self._block_dofs[kind], blocks)
        else:
            kernels.add_blocks_pulled_back(data, self._pattern_indptr, self._pattern_indices, self._block_dofs[kind],
                                           self._block_nodes[kind], blocks, np.ascontiguousarray(q))

    @property
    def pattern_indptr(self):
        """The free-DOF tangent's CSR row pointers (int32)."""
        return self._pattern_indptr

    @property
    def pattern_indices(self):
        """The free-DOF tangent's CSR column indices (int32)."""
        return self._pattern_indices

    @property
    def bending_data(self):
        """The bending's constant tangent as CSR data of the pattern (zeros without bending)."""
        return self._bending_data

    def zero_data(self):
        """Return a new zero CSR data array of the tangent's pattern.

        Returns
        -------
        numpy.ndarray
            (nnz,) zeros.
        """
        return np.zeros(self._nnz)

    @cached_property
    def _tangent_arrays(self):
        return ArrayPool(self._nnz)

    def reused_zero_data(self):
        """Return zero CSR data in an array of the model's pool (no fresh page faults).

        Returns
        -------
        numpy.ndarray
            (nnz,) zeros.
        """
        return self._tangent_arrays.zeros()

    def reused_copy(self, data):
        """Copy CSR data into an array of the model's pool.

        Parameters
        ----------
        data : numpy.ndarray
            (nnz,) CSR data (N/mm).

        Returns
        -------
        numpy.ndarray
            The copy.
        """
        return self._tangent_arrays.copy_of(data)

    def scatter_free(self, nodal):
        """Gather nodal generalised forces onto the free DOFs (an image node's add to its master's).

        Parameters
        ----------
        nodal : numpy.ndarray
            (n_nodes, 3) generalised forces (N, N mm, N).

        Returns
        -------
        numpy.ndarray
            (n_dofs,) free-DOF vector.
        """
        if not self._has_images:
            return nodal.ravel()[self.free]
        keep = self.free_index >= 0
        return np.bincount(self.free_index[keep], nodal.ravel()[keep], minlength=self.n_dofs)

    def expand(self, q, du_free):
        """Add a step on the free DOFs to q (images move with their masters).

        Parameters
        ----------
        q : numpy.ndarray
            (n_nodes, 3) cylindrical unknowns (rho mm, theta rad, z mm).
        du_free : numpy.ndarray
            (n_dofs,) step on the free DOFs (mm, rad).

        Returns
        -------
        numpy.ndarray
            The new (n_nodes, 3) array.
        """
        y = q.copy().ravel()
        if not self._has_images:
            y[self.free] += du_free
        else:
            keep = self.free_index >= 0
            y[keep] += du_free[self.free_index[keep]]
        return y.reshape(q.shape)

    # -- membrane -----------------------------------------------------------------------------------
    @cached_property
    def _grad_x(self):
        """The shape gradients laid out for the batched matmul of F: (e or 1, a, q*I)."""
        G = self._grad[:1] if self._one_shape else self._grad
        return G.transpose(0, 2, 1, 3).reshape(len(G), 4, -1).copy()

    @cached_property
    def _grad_f(self):
        """The shape gradients laid out for the batched matmul of the forces: (e or 1, q*I, a)."""
        G = self._grad[:1] if self._one_shape else self._grad
        return G.transpose(0, 1, 3, 2).reshape(len(G), -1, 4).copy()

    def _deformation_gradient(self, x, elements=slice(None)):
        """F laid out (n_el, 3, n_qp, 2) for the elements in the slice `elements`."""
        xe = x[self.cells[elements]].transpose(0, 2, 1)  # (e, i, a)
        ne, nq = len(xe), self._weight.shape[1]
        if self._one_shape:
            F = np.ascontiguousarray(xe).reshape(-1, 4) @ self._grad_x[0]
        else:
            F = np.matmul(xe, self._grad_x[elements])
        return F.reshape(ne, 3, nq, 2)

    def _forces_from_stress(self, F, wS, elements=slice(None)):
        """Element forces (e, 12), f_ai = sum_q P_iI dN_a/dX_I w, from P = F S; F as (e, i, q, I), wS (3, e, q)."""
        ne, nq = F.shape[0], F.shape[2]
        # P_iI = F_iI S_II + F_iJ S_12 (J != I)
        P = F * np.stack([wS[0], wS[1]], axis=-1)[:, None] + F[..., ::-1] * wS[2][:, None, :, None]
        if self._one_shape:
            f = P.reshape(-1, 2 * nq) @ self._grad_f[0]
        else:
            f = np.matmul(P.reshape(ne, 3, 2 * nq), self._grad_f[elements])
        return f.reshape(ne, 3, 4).transpose(0, 2, 1).reshape(ne, 12)

    @staticmethod
    def _cauchy_green_eiq(Fr):
        """(C11, C22, C12) at the quadrature points, (e, q) each, from F laid out (e, i, q, I)."""
        return (np.einsum("eiq,eiq->eq", Fr[..., 0], Fr[..., 0]), np.einsum("eiq,eiq->eq", Fr[..., 1], Fr[..., 1]),
                np.einsum("eiq,eiq->eq", Fr[..., 0], Fr[..., 1]))

    def element_chunks(self):
        """List slices of at most ELEMENT_CHUNK elements: tangents are built chunk by chunk to bound memory.

        Returns
        -------
        list of slice
            The element chunks.
        """
        n = self.mesh.n_elements
        return [slice(a, min(a + ELEMENT_CHUNK, n)) for a in range(0, n, ELEMENT_CHUNK)]

    def _evaluate_law(self, C, elements, *, tangent):
        """(W, S, D) of the membrane law(s) at the quadrature points of the elements in the slice `elements`:
        each zone's law on its own elements."""
        if len(self._law_groups) == 1:
            return self._law_groups[0][0].evaluate(C, tangent=tangent)
        start, stop = elements.indices(self.mesh.n_elements)[:2]
        out = None
        for law, index in self._law_groups:
            local = index[(index >= start) & (index < stop)] - start
            if not len(local):
                continue
            part = law.evaluate(tuple(c[local] for c in C), tangent=tangent)
            if out is None:
                out = [None if v is None else np.zeros(v.shape[:-2] + C[0].shape) for v in part]
            for o, v in zip(out, part):
                if o is not None:
                    o[..., local, :] = v
        return tuple(out)

    def membrane_forces(self, x):
        """Membrane energy and element forces, without a tangent.

        The tangent is assembled by the compiled kernel (see `assemble_membrane`).

        Parameters
        ----------
        x : numpy.ndarray
            (n_nodes, 3) Cartesian positions (mm).

        Returns
        -------
        energy : float
            The membrane energy (N mm).
        forces : numpy.ndarray
            (n_el, 12) element forces (N).
        """
        Fr = self._deformation_gradient(x)
        W, S, _ = self._evaluate_law(self._cauchy_green_eiq(Fr), slice(None), tangent=False)
        return float(np.sum(self._weight * W)), self._forces_from_stress(Fr, S * self._weight)

    def assemble_membrane(self, x, q, data, forces):
        """Assemble the membrane: its tangent into CSR data, its nodal forces into an array; return its energy.

        Built-in laws are evaluated inside the compiled assembly; a law written in numpy only, chunk by
        chunk of elements.

        Parameters
        ----------
        x : numpy.ndarray
            (n_nodes, 3) Cartesian positions (mm).
        q : numpy.ndarray
            (n_nodes, 3) cylindrical unknowns (rho mm, theta rad, z mm).
        data : numpy.ndarray or None
            (nnz,) CSR data the tangent (N/mm) is added to; None: no tangent.
        forces : numpy.ndarray
            (n_nodes, 3) Cartesian nodal forces (N), added to in place.

        Returns
        -------
        float
            The membrane energy (N mm).
        """
        from . import kernels

        data = np.empty(0) if data is None else data
        n_cart = 2 if self._axial_held else 3
        grad = self._grad[:1] if self._one_shape else self._grad
        laws = self._compiled_laws
        if laws is not None:
            order, colour_start = self._element_colours
            return kernels.membrane_assembly(x, q, grad, self._weight, *laws, self.cells, self._block_dofs["element"],
                                             self._pattern_indptr, self._pattern_indices, data, forces, order,
                                             colour_start, n_cart, kernels.threads())
        energy = 0.0
        for chunk in self.element_chunks():
            Fr = self._deformation_gradient(x, chunk)
            W, S, D = self._evaluate_law(self._cauchy_green_eiq(Fr), chunk, tangent=len(data) > 0)
            weight = self._weight[chunk]
            energy += float(np.sum(weight * W))
            D6 = np.empty((0,) + W.shape) if D is None else np.stack([D[p, q] for p, q in VOIGT_PAIRS])
            order, colour_start = self._chunk_colours[chunk.start]
            kernels.membrane_from_states(Fr, grad if self._one_shape else grad[chunk], weight, S, D6, q,
                                         self.cells[chunk], self._block_dofs["element"][chunk], self._pattern_indptr,
                                         self._pattern_indices, data, forces, order, colour_start, n_cart,
                                         kernels.threads())
        return energy

    @cached_property
    def _compiled_laws(self):
        """(element group (n_el,), law codes (g,), law constants (g, 4)) for the compiled assembly, or None
        when a zone's law has no compiled point function."""
        if not all(law.kernel_code for law, _ in self._law_groups):
            return None
        group = np.zeros(self.mesh.n_elements, np.int64)
        for g, (_, index) in enumerate(self._law_groups):
            group[index] = g
        return (group, np.array([law.kernel_code for law, _ in self._law_groups], np.int64),
                np.array([law.kernel_constants for law, _ in self._law_groups], float))

    @cached_property
    def _element_colour(self):
        """A colour per element such that no two elements of a colour share a node (kernels.colour_elements),
        by master node: a sector's image shares its master's DOFs, so the two must not be written at once."""
        from . import kernels

        return kernels.colour_elements(self.mesh.master_node[self.cells], self.mesh.n_nodes)

    @staticmethod
    def _colour_order(colour):
        """The elements ordered by colour and where each colour starts, for conflict-free parallel assembly."""
        return np.argsort(colour, kind="stable"), np.searchsorted(np.sort(colour), np.arange(colour.max() + 2))

    @cached_property
    def _element_colours(self):
        return self._colour_order(self._element_colour)

    @cached_property
    def _chunk_colours(self):
        """Per element chunk (by its start): _colour_order of the chunk's elements (local indices)."""
        return {chunk.start: self._colour_order(self._element_colour[chunk]) for chunk in self.element_chunks()}

    @cached_property
    def _axial_held(self):
        return bool(self.fixed.reshape(-1, 3)[:, 2].all())

    def cauchy_green(self, x):
        """In-plane right Cauchy-Green components at the quadrature points (1: around, 2: along).

        Parameters
        ----------
        x : numpy.ndarray
            (n_nodes, 3) Cartesian positions (mm).

        Returns
        -------
        tuple of numpy.ndarray
            (C11, C22, C12), (n_el, n_qp) each (dimensionless).
        """
        return self._cauchy_green_eiq(self._deformation_gradient(x))

    def membrane_fields(self, x):
        """Per-element membrane fields: area stretch, hoop and axial stretch, thickness.

        Parameters
        ----------
        x : numpy.ndarray
            (n_nodes, 3) Cartesian positions (mm).

        Returns
        -------
        dict
            "area_stretch" J, "hoop_stretch" sqrt C11, "axial_stretch" sqrt C22 (dimensionless) and
            "thickness_mm" (mm), (n_el,) each.
        """
        c11, c22, c12 = (c.mean(axis=1) for c in self.cauchy_green(x))
        I1 = c11 + c22
        J = np.sqrt(np.maximum(c11 * c22 - c12 * c12, 0.0))
        thickness = np.zeros(len(J))
        for law, index in self._law_groups:
            thickness[index] = law.thickness_mm * law.thickness_stretch(I1[index], J[index])
        return {"area_stretch": J, "hoop_stretch": np.sqrt(c11), "axial_stretch": np.sqrt(c22), "thickness_mm": thickness}

    def principal_membrane_state(self, x):
        """Per element, from its mean C: the smallest principal stretch and stress, and their direction.

        Parameters
        ----------
        x : numpy.ndarray
            The model's unknowns (positions in mm, angles in rad), as the solvers carry them.

        Returns
        -------
        stretch : numpy.ndarray
            (n_elements,) smallest principal stretch (dimensionless).
        stress : numpy.ndarray
            (n_elements,) smallest principal 2nd Piola-Kirchhoff membrane stress (N/mm; < 0: the membrane
            is compressed in that direction, where a knit would wrinkle).
        axial : numpy.ndarray
            (n_elements,) bool: that direction is nearer the axial than the hoop one.
        """
        c11, c22, c12 = (c.mean(axis=1) for c in self.cauchy_green(x))
        mean, radius = 0.5 * (c11 + c22), np.hypot(0.5 * (c11 - c22), c12)
        stretch = np.sqrt(np.maximum(mean - radius, 0.0))
        stress = np.zeros(len(c11))
        for law, index in self._law_groups:
            S11, S22, S12 = law.stress((c11[index], c22[index], c12[index]))
            stress[index] = 0.5 * (S11 + S22) - np.hypot(0.5 * (S11 - S22), S12)
        return stretch, stress, c22 < c11

    def current_nodal_area(self, x):
        """Tributary area of each node on the deformed midsurface: the integral of N_a dA.

        Parameters
        ----------
        x : numpy.ndarray
            (n_nodes, 3) Cartesian positions (mm).

        Returns
        -------
        numpy.ndarray
            (n_nodes,) areas (mm^2).
        """
        return np.bincount(self.cells.ravel(), self.element_nodal_areas(x).ravel(), minlength=self.mesh.n_nodes)

    def element_nodal_areas(self, x):
        """Each element's share of its nodes' tributary areas on the deformed midsurface.

        Parameters
        ----------
        x : numpy.ndarray
            (n_nodes, 3) Cartesian positions (mm).

        Returns
        -------
        numpy.ndarray
            (n_el, 4) areas (mm^2).
        """
        c11, c22, c12 = self.cauchy_green(x)
        dA = self._weight * np.sqrt(np.maximum(c11 * c22 - c12 * c12, 0.0))
        return np.einsum("eqa,eq->ea", self._shape, dA)

    @cached_property
    def reference_nodal_area(self):
        """Tributary area of each node on the relaxed midsurface (mm^2)."""
        return self.current_nodal_area(self.X)

    # -- connectors ---------------------------------------------------------------------------------
    def connector_state(self, x):
        """Strain, length and direction of every connector.

        Parameters
        ----------
        x : numpy.ndarray
            (n_nodes, 3) Cartesian positions (mm).

        Returns
        -------
        strain : numpy.ndarray
            Engineering strains (dimensionless).
        length : numpy.ndarray
            Current lengths (mm).
        direction : numpy.ndarray
            (n, 3) unit directions.
        """
        a, b = self.connectors.T
        d = x[b] - x[a]
        length = np.linalg.norm(d, axis=1)
        return length / self.rest_length - 1.0, length, d / length[:, None]

    def _yarn(self, method, eps, *args, **kw):
        """Each zone's yarn curve's `method` (force_and_stiffness, force_and_stiffness_ahead, work) on the
        strains of its own connectors, as arrays over all connectors (0 where a zone has no yarn)."""
        if len(self._yarn_groups) == 1 and len(self._yarn_groups[0][1]) == len(eps):
            return getattr(self._yarn_groups[0][0], method)(eps, *args, **kw)
        out = None
        for yarn, index in self._yarn_groups:
            part = getattr(yarn, method)(eps[index], *args, **kw)
            part = part if isinstance(part, tuple) else (part,)
            if out is None:
                out = tuple(np.zeros(len(eps)) for _ in part)
            for o, v in zip(out, part):
                o[index] = v
        out = out or (np.zeros(len(eps)), np.zeros(len(eps)))
        return out[0] if method == "work" else out

    @property
    def has_yarn(self):
        """True where some zone has an inlay yarn (connectors with a force-strain curve)."""
        return bool(self._yarn_groups)

    def check_yarn_strain(self, strain, extrapolate, where=None):
        """Check each zone's connector strains against its yarn curve's data.

        The group furthest past its data is checked first, so the error names the worst place.

        Parameters
        ----------
        strain : numpy.ndarray
            Every connector's strain (dimensionless).
        extrapolate : str or None
            None (past the data raises) or "linear".
        where : callable, optional
            where(connector, strain) -> (text, widens): where the most strained connector is (check_strain's
            `where`).

        Returns
        -------
        bool
            True if any strain was extrapolated.

        Raises
        ------
        YarnStrainOutOfRange
            A strain past a curve's data without extrapolation.
        """
        groups = sorted(((yarn, index) for yarn, index in self._yarn_groups if len(index)),
                        key=lambda g: -float(np.max(strain[g[1]])) / g[0].max_strain)
        found = False
        for yarn, index in groups:
            part = strain[index]
            context = None
            if where is not None and extrapolate is None and yarn.past_data(part):
                k = int(np.argmax(part))
                context = where(int(index[k]), float(part[k]))
            found = bool(yarn.check_strain(part, extrapolate, where=context)) or found
        return found

    def connector_forces(self, x):
        """Axial force of every connector, the curve extended linearly past its data.

        Parameters
        ----------
        x : numpy.ndarray
            (n_nodes, 3) Cartesian positions (mm).

        Returns
        -------
        numpy.ndarray
            Forces (N).
        """
        if not self._yarn_groups:
            return np.zeros(len(self.connectors))
        eps, _, _ = self.connector_state(x)
        return self._yarn("force_and_stiffness", eps, extrapolate="linear")[0]

    def connectors_assembly(self, x, *, tangent=True, lookahead_strain=0.0):
        """Energy, forces and tangent terms of the connectors.

        The tangent terms are those of Kc = axial n n^T + lateral (1 - n n^T), added by
        `add_connector_tangent`. With lookahead_strain > 0 the stiffnesses are bounds over the strains up
        to that much ahead (YarnCurve.force_and_stiffness_ahead), for the explicit solver's stable time
        step; energy and forces are the state's own.

        Parameters
        ----------
        x : numpy.ndarray
            (n_nodes, 3) Cartesian positions (mm).
        tangent : bool, optional
            Give the tangent terms.
        lookahead_strain : float, optional
            How far ahead to bound the stiffness (dimensionless strain).

        Returns
        -------
        energy : float
            The connectors' energy (N mm).
        forces : numpy.ndarray or None
            (n, 6) connector forces (N); None without yarn.
        terms : tuple or None
            (unit direction (n, 3), axial stiffness k / L0 (n,) N/mm, lateral stiffness F / length (n,)
            N/mm), or None.
        """
        if not self._yarn_groups:
            return 0.0, None, None
        eps, length, n = self.connector_state(x)
        F, k = self._yarn("force_and_stiffness", eps, extrapolate="linear")
        energy = float(np.sum(self.rest_length * self._yarn("work", eps)))
        fb = F[:, None] * n
        forces = np.concatenate([-fb, fb], axis=1)
        if not tangent:
            return energy, forces, None
        if lookahead_strain > 0:
            F, k = self._yarn("force_and_stiffness_ahead", eps, lookahead_strain)
        return energy, forces, (n, k / self.rest_length, F / length)

    def add_connector_tangent(self, data, terms, q):
        """Add the connectors' tangent from `connectors_assembly`'s terms into CSR data, in the unknowns q.

        Parameters
        ----------
        data : numpy.ndarray
            (nnz,) CSR data of the tangent's pattern (N/mm), added to in place.
        terms : tuple
            (unit directions (n, 3), axial stiffness (n,) N/mm, lateral stiffness (n,) N/mm).
        q : numpy.ndarray
            (n_nodes, 3) cylindrical unknowns (rho mm, theta rad, z mm).
        """
        from . import kernels

        direction, axial, lateral = (np.ascontiguousarray(v, dtype=float) for v in terms)
        order, colour_start = self._connector_colours
        kernels.add_connectors_pulled_back(data, self._pattern_indptr, self._pattern_indices, self._block_dofs["connector"],
                                           self.connectors, direction, axial, lateral, np.ascontiguousarray(q), order,
                                           colour_start, kernels.threads())

    @cached_property
    def _connector_colours(self):
        """The connectors ordered by colour (no two of a colour share a node, images as their masters)."""
        from . import kernels

        return self._colour_order(kernels.colour_elements(self.mesh.master_node[self.connectors], self.mesh.n_nodes))

    # -- whole fabric -------------------------------------------------------------------------------
    def nodal_sum(self, local_dofs, local_forces):
        """Sum local force vectors onto the nodes.

        Parameters
        ----------
        local_dofs : numpy.ndarray
            (m * k,) the DOF (3 node + component) of each local entry (count).
        local_forces : numpy.ndarray
            (m, k) local forces (N).

        Returns
        -------
        numpy.ndarray
            (n_nodes, 3) nodal forces (N).
        """
        n = self.mesh.n_nodes
        return np.bincount(local_dofs, local_forces.ravel(), minlength=3 * n).reshape(n, 3)

    def positions(self, q):
        """Cartesian positions of the unknowns q: cylindrical about each node's section centre.

        Parameters
        ----------
        q : numpy.ndarray
            (n_nodes, 3) cylindrical unknowns (rho mm, theta rad, z mm).

        Returns
        -------
        numpy.ndarray
            (n_nodes, 3) positions (mm).
        """
        x = to_cartesian(q)
        return x if self.lateral_offset_mm is None else x + self.lateral_offset_mm

    def coordinates(self, x):
        """The unknowns q of Cartesian positions x (the inverse of `positions`).

        Parameters
        ----------
        x : numpy.ndarray
            (n_nodes, 3) Cartesian positions (mm).

        Returns
        -------
        numpy.ndarray
            (n_nodes, 3) q (rho mm, theta rad, z mm).
        """
        return to_cylindrical(x if self.lateral_offset_mm is None else x - self.lateral_offset_mm)


class ArrayPool:
    """Float arrays of one length, handed out again once nothing else holds them: a fresh array of tens
    of MB is paid for in page faults on its first writes (inside the parallel assembly kernels, where the
    threads fault at once), a reused one is not."""

    def __init__(self, length, keep=3):
        self.length, self.keep = int(length), int(keep)
        self._arrays = []

    def _free_array(self):
        for array in self._arrays:
            if sys.getrefcount(array) == 3:  # the pool's list, this loop's name and getrefcount's argument
                return array
        array = np.empty(self.length)
        if len(self._arrays) < self.keep:
            self._arrays.append(array)
        return array

    def zeros(self):
        array = self._free_array()
        array.fill(0.0)
        return array

    def copy_of(self, values):
        array = self._free_array()
        np.copyto(array, values)
        return array


class MembraneItem:
    """The loop structure's membrane energy, forces and tangent (compiled assembly, see Model.assemble_membrane)."""

    state_only = True

    def __init__(self, model):
        self.model = model

    def assemble(self, state, out):
        out.add_energy(self.model.assemble_membrane(state.x, state.q, out.data, out.cartesian_forces_n))



class ConnectorItem:
    """The inlay yarns' connectors: energy, forces and tangent. lookahead_strain > 0: stiffness bounds over the
    strains that far ahead (Model.connectors_assembly), for the explicit solver's stable time step."""

    state_only = True

    def __init__(self, model, lookahead_strain=0.0):
        self.model, self.lookahead_strain = model, float(lookahead_strain)

    def assemble(self, state, out):
        m = self.model
        energy, forces, terms = m.connectors_assembly(state.x, tangent=out.tangent, lookahead_strain=self.lookahead_strain)
        if forces is None:
            return
        out.add_cartesian_force(m.nodal_sum(m.connector_dofs, forces))
        out.add_energy(energy)
        if out.tangent:
            m.add_connector_tangent(out.data, terms, state.q)



class BendingItem:
    """The shell's linearised bending of the radial waviness (Model.bending_energy): its constant tangent is added
    last."""

    state_only = True

    def __init__(self, model):
        self.model = model

    def assemble(self, state, out):
        energy, radial_force = self.model.bending_energy(state.q)
        out.add_energy(energy)
        force = np.zeros((len(radial_force), 3))
        force[:, 0] = radial_force
        out.add_generalised_force(force)
        if out.tangent:
            out.constant_data.append(self.model.bending_data)



def fabric_items(model, lookahead_strain=0.0):
    """The fabric's own items: membrane, connectors, bending (in that order)."""
    return [MembraneItem(model), ConnectorItem(model, lookahead_strain), BendingItem(model)]
