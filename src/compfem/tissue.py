"""The soft leg's tissue body: a structured mesh between the bone and the skin, and its hyperelastic
residual, tangent and energy (materials.tissue), assembled with scikit-fem bases.

The mesh runs along rays from the main bone's centre: ring 0 lies on the bone, the last ring is the
skin, each layer (skin inward) has its own rings. Along the leg it is either a stack of hexahedra
(the 3-D body, `heights_mm` given) or one layer of quadrilaterals in plane strain (the reduced model:
F_zz = 1, the section carries the load of a band `thickness_mm` high). The unknowns are Cartesian
nodal displacements (mm); the bone's nodes are held, and so are the axial DOFs of the 3-D body's top
and bottom faces (as the fabric's are) and of every node in plane strain.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import skfem

from .errors import InvalidTrial
from .materials.tissue import isochoric, volumetric
from .units import mpa_to_kpa

#: skfem's node order of a hexahedron and a quadrilateral, as (radial, around, along) offsets
HEX_CORNERS = np.array([(0, 0, 0), (0, 1, 0), (1, 0, 0), (0, 0, 1), (1, 1, 0), (0, 1, 1), (1, 0, 1), (1, 1, 1)])
QUAD_CORNERS = np.array([(0, 0), (0, 1), (1, 1), (1, 0)])
ELEMENT_CHUNK = 16384  # elements per chunk of assembly (bounds the quadrature-point arrays)


@dataclass(frozen=True)
class TissueGrid:
    """How finely a soft leg's tissue is meshed.

    Parameters
    ----------
    around : int, optional
        Elements round the section (count, 8 to 2048).
    radial : tuple of int, optional
        Elements through each layer's depth (count per layer), skin inward; the deepest entry reaches the bone.
    axial_size_mm : float, optional
        Axial element size of the 3-D body (mm).
    """

    around: int = 128
    radial: tuple = (6,)
    axial_size_mm: float = 5.0


class TissueMesh:
    """Nodes and elements of the tissue (see the module doc).

    ray_length(theta, z) -> the distance (mm) from the bone centre to the skin along the ray at angles
    theta (rad) and heights z (mm); centre_mm (2,) and bone_radius_mm the main bone; layer_depths_mm the
    depth (mm below the skin) of each layer's inner face but the deepest's (which is the bone);
    grid a TissueGrid; heights_mm the node heights of the 3-D body, or None with plane=(z_mm, band_mm)
    for the plane-strain section at height z carrying a band band_mm high.
    """

    def __init__(self, ray_length, centre_mm, bone_radius_mm, layer_depths_mm, grid, heights_mm=None, plane=None):
        self.centre_mm = np.asarray(centre_mm, float)
        self.bone_radius_mm = float(bone_radius_mm)
        self.plane_strain = heights_mm is None
        self.grid = grid
        n_t = grid.around
        radial = tuple(grid.radial)
        n_r = sum(radial)
        z = np.array([plane[0]]) if self.plane_strain else np.asarray(heights_mm, float)
        self.band_mm = float(plane[1]) if self.plane_strain else float(z[-1] - z[0])
        self.shape = (len(z), n_t, n_r + 1)  # (along, around, radial) node counts
        theta = 2 * np.pi * np.arange(n_t) / n_t
        T, Z = np.meshgrid(theta, z)  # (n_z, n_t)
        D = ray_length(T.ravel(), Z.ravel()).reshape(T.shape)  # centre to skin: the skin nodes lie on the surface
        self.tissue_depth_mm = D - self.bone_radius_mm  # skin to bone along each ray
        # depth below the skin of every ring (n_z, n_t, n_r + 1), ring 0 on the bone
        tops = [0.0] + list(layer_depths_mm)
        depth = []
        for layer, n in enumerate(radial):
            top = np.full(D.shape, tops[layer])
            bottom = self.tissue_depth_mm if layer == len(radial) - 1 else np.full(D.shape, tops[layer + 1])
            depth.append(top[..., None] + (bottom - top)[..., None] * (np.arange(n) / n))
        depth.append(self.tissue_depth_mm[..., None])
        depth = np.concatenate(depth, axis=-1)[..., ::-1]  # radial index from the bone outward
        radius = D[..., None] - depth
        self.nodes_mm = np.stack([self.centre_mm[0] + radius * np.cos(T)[..., None],
                                  self.centre_mm[1] + radius * np.sin(T)[..., None],
                                  np.broadcast_to(Z[..., None], radius.shape)], axis=-1).reshape(-1, 3)
        self.ring = np.broadcast_to(np.arange(n_r + 1), radius.shape).ravel()
        self.row = np.broadcast_to(np.arange(len(z))[:, None, None], radius.shape).ravel()
        # each element's layer, by its radial ring (layers listed skin inward, rings bone outward)
        ring_layer = np.repeat(np.arange(len(radial))[::-1], radial[::-1])
        corners = QUAD_CORNERS if self.plane_strain else HEX_CORNERS
        k, j, i = np.meshgrid(np.arange(max(len(z) - 1, 1)), np.arange(n_t), np.arange(n_r), indexing="ij")
        k, j, i = k.ravel(), j.ravel(), i.ravel()
        dk = np.zeros(len(corners), int) if self.plane_strain else corners[:, 2]
        self.elements = self.node_id(k[:, None] + dk, j[:, None] + corners[:, 1], i[:, None] + corners[:, 0])
        self.element_layer = ring_layer[i]
        self.skin_nodes = np.flatnonzero(self.ring == n_r)
        self.skin_rings = self.node_id(np.arange(len(z))[:, None], np.arange(n_t)[None, :], n_r)  # (rows, around)

    @property
    def skin_segments(self):
        """The first row's skin as segments (n_around, 2) of node ids, counter-clockwise (the plane-strain
        section's boundary, whose enclosed area the follower pressure works on)."""
        ring = self.skin_rings[0]
        return np.column_stack([ring, np.roll(ring, -1)])

    def node_id(self, k, j, i):
        n_z, n_t, n_i = self.shape
        return (np.asarray(k) * n_t + np.asarray(j) % n_t) * n_i + np.asarray(i)

    @property
    def n_nodes(self):
        return len(self.nodes_mm)

    @property
    def n_elements(self):
        return len(self.elements)

    @cached_property
    def basis(self):
        """(shape-function gradients dN_a/dX (e, q, a, 3), quadrature weights (e, q) in mm^3)."""
        if self.plane_strain:
            mesh = skfem.MeshQuad(self.nodes_mm[:, :2].T.copy(), self.elements.T.copy())
            basis = skfem.CellBasis(mesh, skfem.ElementQuad1(), intorder=2)
        else:
            mesh = skfem.MeshHex(self.nodes_mm.T.copy(), self.elements.T.copy())
            basis = skfem.CellBasis(mesh, skfem.ElementHex1(), intorder=2)
        k = self.elements.shape[1]
        grad = np.stack([basis.basis[a][0].grad for a in range(k)])  # (a, dim, e, q)
        G = np.zeros(grad.shape[2:] + (k, 3))
        G[..., : grad.shape[1]] = grad.transpose(2, 3, 0, 1)
        weight = basis.dx * (self.band_mm if self.plane_strain else 1.0)
        return G, weight

    def counts(self):
        return {"tissue_nodes": self.n_nodes, "tissue_elements": self.n_elements,
                "tissue_element": "quad4 plane strain" if self.plane_strain else "hex8",
                "around": self.shape[1], "radial": self.shape[2] - 1, "along": max(self.shape[0] - 1, 0)}


class TissueBody:
    """The tissue's residual, tangent and energy on the mesh with one law per layer (skin inward), and
    its DOF map: free Cartesian displacement components, the others held (see the module doc).
    `held_nodes` adds nodes held in all three directions (a second bone inside the tissue)."""

    def __init__(self, mesh: TissueMesh, layer_laws, held_nodes=()):
        from . import kernels

        self.mesh = mesh
        self.layer_laws = tuple(layer_laws)
        self.mu = np.array([self.layer_laws[l].shear_modulus_mpa for l in mesh.element_layer])
        self.kappa = np.array([self.layer_laws[l].bulk_modulus_mpa for l in mesh.element_layer])
        n = mesh.n_nodes
        fixed = np.zeros((n, 3), bool)
        fixed[mesh.ring == 0] = True
        fixed[np.asarray(held_nodes, int)] = True
        if mesh.plane_strain:
            fixed[:, 2] = True
        else:
            fixed[(mesh.row == 0) | (mesh.row == mesh.shape[0] - 1), 2] = True
        self.fixed = fixed
        self.free = np.flatnonzero(~fixed.ravel())
        self.free_index = np.full(3 * n, -1)
        self.free_index[self.free] = np.arange(len(self.free))
        self._element_dofs = self.free_index[3 * mesh.elements[:, :, None] + np.arange(3)].reshape(mesh.n_elements, -1)
        self._indptr, self._indices = kernels.csr_pattern(len(self.free), [self._element_dofs])

    @property
    def n_dofs(self):
        return len(self.free)

    def zero_data(self):
        return np.zeros(len(self._indices))

    def tangent_csr(self, data):
        return sp.csr_matrix((data, self._indices, self._indptr), shape=(self.n_dofs,) * 2)

    def expand(self, u, du_free):
        """u (n, 3) + du on the free components, a new array."""
        y = u.copy().ravel()
        y[self.free] += du_free
        return y.reshape(u.shape)

    def _chunks(self):
        n = self.mesh.n_elements
        return [slice(a, min(a + ELEMENT_CHUNK, n)) for a in range(0, n, ELEMENT_CHUNK)]

    def _kinematics(self, u, chunk):
        G, w = (b[chunk] for b in self.mesh.basis)
        ue = u[self.mesh.elements[chunk]]  # (e, a, 3)
        F = np.einsum("eai,eqaJ->eqiJ", ue, G) + np.eye(3)
        return G, w, F

    @staticmethod
    def _dilatation(w, J):
        """(reference volume (e,), volume ratio theta (e,)) of each element from its weights and J (e, q)."""
        V = w.sum(axis=1)
        return V, np.sum(w * J, axis=1) / V

    def assemble(self, u, *, scale=1.0, tangent=True):
        """(energy N*mm, nodal forces (n, 3) N = dPi/du, CSR data of the free-DOF tangent or None) at the
        nodal displacements u (n, 3) mm, the moduli multiplied by `scale` (the stiffness homotopy)."""
        from . import kernels

        mesh = self.mesh
        energy = 0.0
        forces = np.zeros(3 * mesh.n_nodes)
        data = self.zero_data() if tangent else None
        k = mesh.elements.shape[1]
        for chunk in self._chunks():
            G, w, F = self._kinematics(u, chunk)
            mu, kappa = scale * self.mu[chunk], scale * self.kappa[chunk]
            W, J, Finv, I1 = isochoric(F, mu[:, None])
            if np.any(J <= 0) or not np.all(np.isfinite(J)):
                return np.inf, np.full((mesh.n_nodes, 3), np.nan), data
            V, theta = self._dilatation(w, J)
            U, dU, d2U = volumetric(theta, kappa)
            energy += float(np.sum(w * W) + np.sum(V * U))
            c = w * mu[:, None] * np.cbrt(J) ** -2  # (e, q)
            g = np.einsum("eqaJ,eqJi->eqai", G, Finv)  # spatial gradients F^-T dN/dX
            f = np.einsum("eqiJ,eqaJ->eqai", F, G)
            wJ = w * J
            fe = np.einsum("eq,eqai->eai", c, f - (I1 / 3.0)[..., None, None] * g)
            fe += dU[:, None, None] * np.einsum("eq,eqai->eai", wJ, g)
            dofs = 3 * mesh.elements[chunk][:, :, None] + np.arange(3)
            forces += np.bincount(dofs.ravel(), fe.ravel(), minlength=3 * mesh.n_nodes)
            if tangent:
                K = self._element_tangents(G, c, f, g, I1, wJ, V, dU, d2U, k)
                kernels.add_blocks(data, self._indptr, self._indices, self._element_dofs[chunk], K)
        return energy, forces.reshape(-1, 3), data

    @staticmethod
    def _element_tangents(G, c, f, g, I1, wJ, V, dU, d2U, k):
        """Element tangents (e, 3k, 3k): the isochoric part's
        c [d_ik G_a.G_b - 2/3 (f_ai g_bk + g_ai f_bk) + 2/9 I1 g_ai g_bk + 1/3 I1 g_ak g_bi], c = w mu J^-2/3,
        with f_a = F dN_a/dX and g_a = F^-T dN_a/dX, and the volumetric part's
        U''/V b b^T + U' sum_q w J (g_ai g_bk - g_ak g_bi), b = sum_q w J g."""
        e = len(c)
        fv, gv = f.reshape(e, -1, 3 * k), g.reshape(e, -1, 3 * k)

        def outer(weight, a, b):
            return np.matmul((a * weight[..., None]).transpose(0, 2, 1), b)

        def swap(M):  # M[a, i, b, k] -> M[a, k, b, i]
            return M.reshape(e, k, 3, k, 3).transpose(0, 1, 4, 3, 2).reshape(e, 3 * k, 3 * k)

        GG = np.einsum("eq,eqaJ,eqbJ->eab", c, G, G)
        K = np.einsum("eab,ik->eaibk", GG, np.eye(3)).reshape(e, 3 * k, 3 * k)
        fg = outer(c, fv, gv)
        K -= (2.0 / 3.0) * (fg + fg.transpose(0, 2, 1))
        gg = outer(c * I1, gv, gv)
        K += (2.0 / 9.0) * gg + (1.0 / 3.0) * swap(gg)
        b = np.einsum("eq,eqm->em", wJ, gv)
        K += (d2U / V)[:, None, None] * (b[:, :, None] * b[:, None, :])
        ggJ = outer(wJ, gv, gv)
        K += dU[:, None, None] * (ggJ - swap(ggJ))
        return K

    def stresses_kpa(self, u):
        """Per element: Cauchy stress (e, 3, 3), hydrostatic stress (mean normal stress, negative in
        compression) and von Mises stress, kPa, at the displacements u (n, 3) mm."""
        sigma = np.zeros((self.mesh.n_elements, 3, 3))
        for chunk in self._chunks():
            G, w, F = self._kinematics(u, chunk)
            mu, kappa = self.mu[chunk], self.kappa[chunk]
            _, J, _, I1 = isochoric(F, mu[:, None])
            V, theta = self._dilatation(w, J)
            p = volumetric(theta, kappa)[1]
            B = np.einsum("eqiJ,eqkJ->eqik", F, F)
            dev = (mu[:, None] * np.cbrt(J) ** -5)[..., None, None] * (B - (I1 / 3.0)[..., None, None] * np.eye(3))
            sigma[chunk] = np.einsum("eq,eqik->eik", w, dev) / V[:, None, None] + p[:, None, None] * np.eye(3)
        sigma = mpa_to_kpa(sigma)
        hydrostatic = np.trace(sigma, axis1=1, axis2=2) / 3.0
        s = sigma - hydrostatic[:, None, None] * np.eye(3)
        von_mises = np.sqrt(1.5 * np.einsum("eij,eij->e", s, s))
        return sigma, hydrostatic, von_mises

    def skin_pressure_load(self, u, pressure_mpa):
        """(potential N*mm, nodal forces (n, 3), tangent (3n, 3n) CSR) of a uniform follower pressure (MPa) on
        the plane-strain section's skin: p times the area the skin encloses times the band."""
        mesh = self.mesh
        x = mesh.nodes_mm + u
        s = mesh.skin_segments
        a, b = x[s[:, 0]], x[s[:, 1]]
        area = 0.5 * np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1])
        scale = pressure_mpa * mesh.band_mm
        n = 3 * mesh.n_nodes
        f = np.zeros(n)
        np.add.at(f, 3 * s[:, 0], 0.5 * scale * b[:, 1])
        np.add.at(f, 3 * s[:, 1], -0.5 * scale * a[:, 1])
        np.add.at(f, 3 * s[:, 0] + 1, -0.5 * scale * b[:, 0])
        np.add.at(f, 3 * s[:, 1] + 1, 0.5 * scale * a[:, 0])
        rows = np.concatenate([3 * s[:, 0], 3 * s[:, 1] + 1, 3 * s[:, 0] + 1, 3 * s[:, 1]])
        cols = np.concatenate([3 * s[:, 1] + 1, 3 * s[:, 0], 3 * s[:, 1], 3 * s[:, 0] + 1])
        vals = np.repeat([0.5, 0.5, -0.5, -0.5], len(s)) * scale
        return scale * area, f.reshape(-1, 3), sp.csr_matrix((vals, (rows, cols)), shape=(n, n))

    def under_pressure(self, pressure_mpa, u=None, *, rtol=1e-10, max_iterations=40):
        """Displacements (n, 3) mm of the plane-strain section under a uniform follower pressure (MPa) on its
        skin, by Newton from u (default: rest); ConvergenceError if it does not converge."""
        import scipy.sparse.linalg as spla

        from .errors import ConvergenceError

        if not self.mesh.plane_strain:
            raise ValueError("under_pressure loads a plane-strain section")
        u = np.zeros((self.mesh.n_nodes, 3)) if u is None else u.copy()
        load = np.linalg.norm(self.skin_pressure_load(np.zeros_like(u), pressure_mpa)[1].ravel()[self.free])
        for _ in range(max_iterations):
            _, f, data = self.assemble(u)
            _, fp, Kp = self.skin_pressure_load(u, pressure_mpa)
            R = (f + fp).ravel()[self.free]
            if np.linalg.norm(R) <= rtol * max(load, 1e-300):
                return u
            K = self.tangent_csr(data) + Kp[self.free][:, self.free]
            du = -spla.spsolve(K.tocsc(), R)
            step = 1.0
            while step > 1e-3 and not np.isfinite(self.assemble(self.expand(u, step * du), tangent=False)[0]):
                step *= 0.5  # an element turned inside out: a shorter step
            u = self.expand(u, step * du)
        raise ConvergenceError(f"the tissue under {mpa_to_kpa(pressure_mpa):.4g} kPa did not converge in {max_iterations} "
                               "Newton iterations")


class TissueItem:
    """The tissue's strain energy, forces and tangent as an item of the System, its moduli times `scale`
    (the stiffness homotopy of the soft-leg solve)."""

    unknowns = ("tissue",)

    def __init__(self, body, scale=1.0):
        self.body, self.scale = body, float(scale)

    def assemble(self, state, out):
        energy, forces, data = self.body.assemble(state.u, scale=self.scale, tangent=out.tangent)
        if not np.isfinite(energy):
            raise InvalidTrial("the tissue folds at this trial state")
        out.add_energy(energy)
        out.add_tissue(forces, data)
