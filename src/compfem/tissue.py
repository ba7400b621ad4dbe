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


def element_stresses_kpa(body, u):
    """Per element of a tissue body (3-D or r-z): the Cauchy stress (e, 3, 3), the hydrostatic stress (e,)
    (negative in compression) and the von Mises stress (e,), kPa, at the displacements u (mm), from the
    body's own kinematics and its condensed dilatation (Q1/P0)."""
    sigma = np.zeros((body.mesh.n_elements, 3, 3))
    for chunk in body._chunks():
        _, w, F = body._kinematics(u, chunk)
        mu, kappa = body.mu[chunk], body.kappa[chunk]
        _, J, _, I1 = isochoric(F, mu[:, None])
        V, theta = body._dilatation(w, J)
        p = volumetric(theta, kappa)[1]
        left = np.einsum("eqiJ,eqkJ->eqik", F, F)  # left Cauchy-Green tensor b = F F^T
        dev = (mu[:, None] * np.cbrt(J) ** -5)[..., None, None] * (left - (I1 / 3.0)[..., None, None] * np.eye(3))
        sigma[chunk] = np.einsum("eq,eqik->eik", w, dev) / V[:, None, None] + p[:, None, None] * np.eye(3)
    sigma = mpa_to_kpa(sigma)
    hydrostatic = np.trace(sigma, axis1=1, axis2=2) / 3.0
    s = sigma - hydrostatic[:, None, None] * np.eye(3)
    von_mises = np.sqrt(1.5 * np.einsum("eij,eij->e", s, s))
    return sigma, hydrostatic, von_mises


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
    `held_nodes` adds nodes held in all three directions (a second bone inside the tissue); `held_ends`
    holds the 3-D body's top and bottom faces axially (the confined model: no tissue beyond the band; they
    are traction-free otherwise)."""

    def __init__(self, mesh: TissueMesh, layer_laws, held_nodes=(), held_ends=True):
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
        elif held_ends:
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
        return element_stresses_kpa(self, u)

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


# -- tissue beyond the band, and the axisymmetric r-z body ------------------------------------------------
#: growth of the axial element size from the band's outward (a geometric grading keeps the DOFs small)
AXIAL_GROWTH = 1.25


def axial_heights_mm(low_mm, high_mm, size_mm, below_mm=0.0, above_mm=0.0, growth=AXIAL_GROWTH):
    """Node heights along the leg: uniform over the fabric's span, graded beyond it.

    Parameters
    ----------
    low_mm, high_mm : float
        The span meshed uniformly (mm), at about `size_mm`.
    size_mm : float
        The element size over the span (mm).
    below_mm, above_mm : float, optional
        How far the mesh runs below `low_mm` and above `high_mm` (mm; 0: not at all).
    growth : float, optional
        Each element's size over the one before it, outward from the span (dimensionless).

    Returns
    -------
    numpy.ndarray
        The node heights (mm), increasing, with `low_mm` and `high_mm` among them.
    """
    n = max(1, int(np.ceil((high_mm - low_mm) / size_mm - 1e-9)))
    inside = np.linspace(low_mm, high_mm, n + 1)
    h0 = (high_mm - low_mm) / n

    def outward(length):
        if length <= 0:
            return np.zeros(0)
        steps, h = [], h0
        while sum(steps) < length - 1e-9:
            h *= growth
            steps.append(h)
        d = np.cumsum(steps)
        d *= length / d[-1]  # the last element ends on the span's end
        return d

    return np.concatenate([low_mm - outward(below_mm)[::-1], inside, high_mm + outward(above_mm)])


class AxisymmetricTissueMesh:
    """The r-z section of an annulus of tissue between a bone and a circular skin, as quadrilaterals.

    Its nodes lie in the plane y = 0 (x is the radius), so that the results and exports read it as they
    read the other tissue meshes (shape (rows, 1, rings)); ring 0 lies on the bone, elements run radially
    fastest.

    Parameters
    ----------
    bone_radius_mm, skin_radius_mm : float
        The bone's and the skin's radii (mm).
    layer_depths_mm : list of float
        Depth below the skin (mm) of each layer's inner face but the deepest's.
    radial : tuple of int
        Elements through each layer, skin inward (count).
    heights_mm : array_like
        The node heights (mm), increasing (`axial_heights_mm`).
    """

    plane_strain = False
    axisymmetric = True

    def __init__(self, bone_radius_mm, skin_radius_mm, layer_depths_mm, radial, heights_mm):
        self.centre_mm = np.zeros(2)
        self.bone_radius_mm = float(bone_radius_mm)
        radial = tuple(int(n) for n in radial)
        n_r = sum(radial)
        z = np.asarray(heights_mm, float)
        self.heights_mm = z
        self.band_mm = float(z[-1] - z[0])
        self.shape = (len(z), 1, n_r + 1)
        depth_total = float(skin_radius_mm) - self.bone_radius_mm
        tops = [0.0] + list(layer_depths_mm) + [depth_total]
        depth = np.concatenate([tops[l] + (tops[l + 1] - tops[l]) * np.arange(n) / n for l, n in enumerate(radial)]
                               + [[depth_total]])[::-1]  # ring 0 on the bone
        radius = float(skin_radius_mm) - depth
        R, Z = np.meshgrid(radius, z)  # (rows, rings)
        self.nodes_mm = np.stack([R.ravel(), np.zeros(R.size), Z.ravel()], axis=1)
        self.tissue_depth_mm = np.full((len(z), 1), depth_total)
        self.ring = np.tile(np.arange(n_r + 1), len(z))
        self.row = np.repeat(np.arange(len(z)), n_r + 1)
        k, i = np.meshgrid(np.arange(len(z) - 1), np.arange(n_r), indexing="ij")
        k, i = k.ravel(), i.ravel()
        corners = QUAD_CORNERS  # (radial, along) offsets in skfem's counter-clockwise order in (r, z)
        self.elements = self.node_id(k[:, None] + corners[:, 1], 0, i[:, None] + corners[:, 0])
        ring_layer = np.repeat(np.arange(len(radial))[::-1], radial[::-1])
        self.element_layer = ring_layer[i]
        self.skin_nodes = np.flatnonzero(self.ring == n_r)
        self.skin_rings = self.skin_nodes[:, None]  # one node per row

    def node_id(self, k, j, i):
        return np.asarray(k) * self.shape[2] + np.asarray(i)

    @property
    def n_nodes(self):
        return len(self.nodes_mm)

    @property
    def n_elements(self):
        return len(self.elements)

    @cached_property
    def basis(self):
        """(shape functions N_a (e, q, a), their gradients d/dR, d/dZ (e, q, a, 2), quadrature radii R (e, q) mm,
        weights 2 pi R dA (e, q) mm^3)."""
        mesh = skfem.MeshQuad(self.nodes_mm[:, [0, 2]].T.copy(), self.elements.T.copy())
        basis = skfem.CellBasis(mesh, skfem.ElementQuad1(), intorder=2)
        k = self.elements.shape[1]
        N = np.stack([basis.basis[a][0].value for a in range(k)], axis=-1)  # (e, q, a)
        G = np.stack([basis.basis[a][0].grad for a in range(k)]).transpose(2, 3, 0, 1)  # (e, q, a, 2)
        R = basis.global_coordinates().value[0]
        return N, G, R, 2 * np.pi * R * basis.dx

    def skin_weights_mm(self, low_mm, high_mm):
        """Each skin node's share of the skin between two heights: the consistent load of a uniform line load.

        Parameters
        ----------
        low_mm, high_mm : float
            The heights (mm) the load spans; node heights of the mesh (an element that crosses them is left out).

        Returns
        -------
        numpy.ndarray
            Per skin node (bottom row first), its share of the span (mm of reference height).
        """
        z = self.nodes_mm[self.skin_nodes, 2]
        seg = np.diff(z)
        inside = (z[:-1] >= low_mm - 1e-9) & (z[1:] <= high_mm + 1e-9)
        w = np.zeros(len(z))
        np.add.at(w, np.flatnonzero(inside), 0.5 * seg[inside])
        np.add.at(w, np.flatnonzero(inside) + 1, 0.5 * seg[inside])
        return w

    def counts(self):
        return {"tissue_nodes": self.n_nodes, "tissue_elements": self.n_elements,
                "tissue_element": "quad4 axisymmetric (r-z)", "around": 1, "radial": self.shape[2] - 1,
                "along": self.shape[0] - 1}


class AxisymmetricTissueBody:
    """The axisymmetric tissue: residual, tangent and energy on an AxisymmetricTissueMesh.

    The same law as TissueBody (Q1/P0 mean dilatation), with the weight 2 pi R and the hoop stretch
    1 + u_r / R in F. The unknowns are the radial (x) and axial (z) nodal displacements (mm); the bone's
    nodes are held.

    Parameters
    ----------
    mesh : AxisymmetricTissueMesh
        The r-z section.
    layer_laws : sequence of NeoHookeanTissue
        One law per layer, skin inward, the deep tissue last.
    held_ends : bool, optional
        Hold the end rows axially (the confined model: no tissue beyond the band); they are
        traction-free otherwise.
    """

    def __init__(self, mesh: AxisymmetricTissueMesh, layer_laws, held_ends=False):
        from . import kernels

        self.mesh = mesh
        self.layer_laws = tuple(layer_laws)
        self.mu = np.array([self.layer_laws[l].shear_modulus_mpa for l in mesh.element_layer])
        self.kappa = np.array([self.layer_laws[l].bulk_modulus_mpa for l in mesh.element_layer])
        n = mesh.n_nodes
        fixed = np.zeros((n, 3), bool)
        fixed[mesh.ring == 0] = True
        fixed[:, 1] = True  # no twist
        if held_ends:
            fixed[(mesh.row == 0) | (mesh.row == mesh.shape[0] - 1), 2] = True
        self.fixed = fixed
        self.free = np.flatnonzero(~fixed.ravel())
        self.free_index = np.full(3 * n, -1)
        self.free_index[self.free] = np.arange(len(self.free))
        self._element_dofs = self.free_index[3 * mesh.elements[:, :, None] + np.arange(3)].reshape(mesh.n_elements, -1)
        self._indptr, self._indices = kernels.csr_pattern(len(self.free), [self._element_dofs])

    n_dofs = TissueBody.n_dofs
    zero_data = TissueBody.zero_data
    tangent_csr = TissueBody.tangent_csr
    expand = TissueBody.expand
    _chunks = TissueBody._chunks
    _dilatation = staticmethod(TissueBody._dilatation)

    def _kinematics(self, u, chunk):
        """(B (e, q, 3k, 3, 3): dF/du of each nodal component, weights (e, q), F (e, q, 3, 3)) with F in the
        (r, theta, z) frame: F_iJ = delta_iJ + sum B_m,iJ u_m."""
        N, G, R, w = (b[chunk] for b in self.mesh.basis)
        e, q, k = N.shape
        B = np.zeros((e, q, k, 3, 3, 3))
        B[:, :, :, 0, 0, 0] = G[..., 0]
        B[:, :, :, 0, 0, 2] = G[..., 1]
        B[:, :, :, 0, 1, 1] = N / R[..., None]
        B[:, :, :, 2, 2, 0] = G[..., 0]
        B[:, :, :, 2, 2, 2] = G[..., 1]
        B = B.reshape(e, q, 3 * k, 3, 3)
        ue = u[self.mesh.elements[chunk]].reshape(e, 3 * k)
        F = np.eye(3) + np.einsum("em,eqmiJ->eqiJ", ue, B)
        return B, w, F

    def assemble(self, u, *, scale=1.0, tangent=True):
        """Energy, nodal forces and tangent at the nodal displacements u.

        Parameters
        ----------
        u : numpy.ndarray
            Nodal displacements (n, 3) (mm), components r, theta (held at 0), z.
        scale : float, optional
            Factor on the moduli (dimensionless; the stiffness homotopy).
        tangent : bool, optional
            Whether to assemble the tangent.

        Returns
        -------
        tuple
            (energy (N mm; inf where an element turns inside out), nodal forces dPi/du (n, 3) (N), CSR data
            of the free-DOF tangent (N/mm) or None).
        """
        from . import kernels

        mesh = self.mesh
        energy = 0.0
        forces = np.zeros(3 * mesh.n_nodes)
        data = self.zero_data() if tangent else None
        eye = np.eye(3)
        for chunk in self._chunks():
            B, w, F = self._kinematics(u, chunk)
            mu, kappa = scale * self.mu[chunk], scale * self.kappa[chunk]
            W, J, Finv, I1 = isochoric(F, mu[:, None])
            if np.any(J <= 0) or not np.all(np.isfinite(J)):
                return np.inf, np.full((mesh.n_nodes, 3), np.nan), data
            V, theta = self._dilatation(w, J)
            U, dU, d2U = volumetric(theta, kappa)
            energy += float(np.sum(w * W) + np.sum(V * U))
            FiT = Finv.transpose(0, 1, 3, 2)
            c = mu[:, None] * np.cbrt(J) ** -2  # (e, q)
            P = c[..., None, None] * (F - (I1 / 3.0)[..., None, None] * FiT) + dU[:, None, None, None] * J[..., None, None] * FiT
            fe = np.einsum("eq,eqiJ,eqmiJ->em", w, P, B)
            dofs = 3 * mesh.elements[chunk][:, :, None] + np.arange(3)
            forces += np.bincount(dofs.ravel(), fe.ravel(), minlength=3 * mesh.n_nodes)
            if tangent:
                # dP_iJ/dF_kL: isochoric c [d_ik d_JL - 2/3 (F_iJ Fi_Lk + Fi_Ji F_kL) + 2/9 I1 Fi_Ji Fi_Lk
                # + 1/3 I1 Fi_Jk Fi_Li]; volumetric at fixed theta U' J (Fi_Ji Fi_Lk - Fi_Jk Fi_Li)
                I = I1[..., None, None, None, None]
                A = np.einsum("ik,JL->iJkL", eye, eye)[None, None] * 1.0
                A = A - (2.0 / 3.0) * (np.einsum("eqiJ,eqkL->eqiJkL", F, FiT) + np.einsum("eqiJ,eqkL->eqiJkL", FiT, F))
                A = A + (2.0 / 9.0) * I * np.einsum("eqiJ,eqkL->eqiJkL", FiT, FiT)
                cross = np.einsum("eqJk,eqLi->eqiJkL", Finv, Finv)
                A = c[..., None, None, None, None] * (A + I / 3.0 * cross)
                A += (dU[:, None] * J)[..., None, None, None, None] * (np.einsum("eqiJ,eqkL->eqiJkL", FiT, FiT) - cross)
                BA = np.einsum("eqmiJ,eqiJkL->eqmkL", B, A)
                K = np.einsum("eq,eqmkL,eqnkL->emn", w, BA, B)
                b = np.einsum("eq,eqiJ,eqmiJ->em", w * J, FiT, B)
                K += (d2U / V)[:, None, None] * (b[:, :, None] * b[:, None, :])
                kernels.add_blocks(data, self._indptr, self._indices, self._element_dofs[chunk], K)
        return energy, forces.reshape(-1, 3), data

    def stresses_kpa(self, u):
        """Per element stresses at the displacements u.

        Parameters
        ----------
        u : numpy.ndarray
            Nodal displacements (n, 3) (mm).

        Returns
        -------
        tuple
            (Cauchy stress (e, 3, 3) in the (r, theta, z) frame, hydrostatic stress (e,) (negative in
            compression), von Mises stress (e,)), all in kPa.
        """
        return element_stresses_kpa(self, u)

    def under_band_load(self, line_load_n_per_mm, low_mm, high_mm, u=None, *, rtol=1e-10, max_iterations=40):
        """Displacements under a radial line load on the skin between two heights.

        The load is dead (it keeps its direction and its reference length): the fabric's normal force per
        unit of its height. Newton from u, the load stepped up from rest in 2, 4, ... 64 increments where
        that fails.

        Parameters
        ----------
        line_load_n_per_mm : float
            The load per mm of reference height over the whole girth (N/mm): 2 pi R p for a pressure p on
            the reference skin.
        low_mm, high_mm : float
            The heights (mm) it spans (node heights).
        u : numpy.ndarray, optional
            Displacements (n, 3) (mm) to start from (default: rest).
        rtol : float, optional
            Newton's tolerance on the residual over the load (dimensionless).
        max_iterations : int, optional
            Newton iterations per load step (count).

        Returns
        -------
        numpy.ndarray
            The displacements (n, 3) (mm).

        Raises
        ------
        ConvergenceError
            If neither the whole load nor 64 steps of it converge.
        """
        from .errors import ConvergenceError

        mesh = self.mesh
        unit = np.zeros((mesh.n_nodes, 3))
        unit[mesh.skin_nodes, 0] = -mesh.skin_weights_mm(low_mm, high_mm)
        unit = unit.ravel()[self.free]
        rest = np.zeros((mesh.n_nodes, 3))
        found = self._newton(line_load_n_per_mm * unit, rest if u is None else u, rtol, max_iterations)
        steps = 2
        while found is None and steps <= 64:
            found = rest
            for q in np.linspace(line_load_n_per_mm / steps, line_load_n_per_mm, steps):
                found = self._newton(q * unit, found, rtol, max_iterations)
                if found is None:
                    break
            steps *= 2
        if found is None:
            raise ConvergenceError(f"the axisymmetric tissue under {line_load_n_per_mm:.4g} N/mm did not converge in "
                                   f"{max_iterations} Newton iterations, nor in 64 load steps")
        return found

    def _newton(self, external, u, rtol, max_iterations):
        """Displacements (n, 3) in equilibrium with the external free-DOF forces `external` by Newton from u
        (halving a step that turns an element inside out), or None if it does not converge."""
        import scipy.sparse.linalg as spla

        load = np.linalg.norm(external)
        u = u.copy()
        for _ in range(max_iterations):
            energy, f, data = self.assemble(u)
            if not np.isfinite(energy):
                return None
            R = f.ravel()[self.free] - external
            if np.linalg.norm(R) <= rtol * max(load, 1e-300):
                return u
            du = -spla.spsolve(self.tangent_csr(data).tocsc(), R)
            step = 1.0
            while step > 1e-3 and not np.isfinite(self.assemble(self.expand(u, step * du), tangent=False)[0]):
                step *= 0.5
            u = self.expand(u, step * du)
        return None
