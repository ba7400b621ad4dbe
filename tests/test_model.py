"""Discrete model: mesh topology, patch test, slack connectors, tangents against finite differences."""

import math

import numpy as np
import pytest

import compfem as cf
from compfem import dofs, gallery
from compfem.contact import RigidContact
from compfem.model import Model
from compfem.contact import default_penalty
from compfem.system import System

SMALL = gallery.small_tube().zone


def membrane_tangent_oracle(model, x):
    """Element membrane tangents (n_el, 12, 12) in Cartesian DOFs, written independently of the compiled
    kernel with numpy: K = sum_q w (B^T D B + geometric part), B the virtual Green-Lagrange strain."""
    Fr = model._deformation_gradient(x)
    W, S, D = model.law.evaluate(model._cauchy_green_eiq(Fr), tangent=True)
    weight = model._weight
    F = Fr.transpose(0, 2, 1, 3)  # (e, q, i, I)
    wS = S.transpose(1, 2, 0) * weight[..., None]
    ne, nq = weight.shape
    G = model._grad
    B = np.empty(F.shape[:2] + (3, 4, 3))
    B[:, :, 0] = G[:, :, :, 0, None] * F[:, :, None, :, 0]
    B[:, :, 1] = G[:, :, :, 1, None] * F[:, :, None, :, 1]
    B[:, :, 2] = G[:, :, :, 1, None] * F[:, :, None, :, 0] + G[:, :, :, 0, None] * F[:, :, None, :, 1]
    B = B.reshape(F.shape[:2] + (3, 12))
    DB = np.matmul(D.transpose(2, 3, 0, 1) * weight[..., None, None], B)
    K = np.matmul(B.reshape(ne, nq * 3, 12).transpose(0, 2, 1), DB.reshape(ne, nq * 3, 12))
    Smat = np.stack([np.stack([wS[..., 0], wS[..., 2]], -1), np.stack([wS[..., 2], wS[..., 1]], -1)], -2)
    Kg = np.einsum("eqaI,eqIJ,eqbJ->eab", G, Smat, G)
    K = K.reshape(ne, 4, 3, 4, 3) + Kg[:, :, None, :, None] * np.eye(3)[None, None, :, None, :]
    return K.reshape(ne, 12, 12)


@pytest.mark.parametrize("law", ["hencky", "svk", "neo-hookean", "numpy"])
@pytest.mark.parametrize("free_z", [False, True])
def test_compiled_membrane_tangent_equals_the_numpy_oracle(law, free_z, rng):
    """The compiled kernel (pulled back to the cylindrical unknowns, added into the CSR pattern) against
    the oracle's Cartesian blocks pulled back and added by the generic block kernel; forces and energy
    too. The built-in laws are evaluated inside the kernel, a law written in numpy before it."""
    shell = gallery.ThinNeoHookean(0.05, 0.3) if law == "numpy" else cf.membrane_law(law, 0.05, 0.3)
    model = Model(gallery.small_tube(shell=shell, yarn=None), free_z=free_z)
    assert (model._compiled_laws is None) == (law == "numpy")
    q = model.Q.copy()
    q[:, 0] *= 1.3
    q = model.expand(q, 0.02 * rng.standard_normal(model.n_dofs))
    x = dofs.to_cartesian(q)
    data, forces = model.zero_data(), np.zeros((model.mesh.n_nodes, 3))
    energy = model.assemble_membrane(x, q, data, forces)
    oracle = model.zero_data()
    model.add_blocks(oracle, "element", membrane_tangent_oracle(model, x), q=q)
    assert np.abs(data - oracle).max() <= 1e-12 * np.abs(oracle).max()
    oracle_energy, element_forces = model.membrane_forces(x)
    oracle_forces = model.nodal_sum(model._element_dofs, element_forces)
    assert np.allclose(forces, oracle_forces, rtol=0, atol=1e-12 * np.abs(forces).max())
    assert energy == pytest.approx(oracle_energy, rel=1e-12)
    residual_only = np.zeros_like(forces)  # without a tangent (the line search's trials)
    assert model.assemble_membrane(x, q, None, residual_only) == pytest.approx(energy, rel=1e-14)
    assert np.array_equal(residual_only, forces)


def test_mesh_counts_and_helix():
    m = cf.Fabric.paper("ankle").mesh
    z = m.zone
    assert z.cells_around == round(148 / (1 / 1.467))
    assert m.counts()["connectors"] == z.cells_around * z.rows
    # following each connector chain from the bottom row gives exactly `helices` yarns
    nxt = dict(m.connectors)
    starts = set(m.connectors[:, 0]) - set(m.connectors[:, 1])
    assert len(starts) == z.helices
    for s in starts:  # each yarn climbs `helices` courses per turn: its z rises by helices*h per turn
        node, steps = s, 0
        while node in nxt and steps < z.cells_around:
            node, steps = nxt[node], steps + 1
        rise = m.material_coordinates[1, node] - m.material_coordinates[1, s]
        assert math.isclose(rise, z.helices * z.cell_height_mm, rel_tol=1e-9)


def test_reference_state_is_stress_free():
    model = Model(cf.Fabric(SMALL))
    R, _, _, energy = System.of_fabric(model).evaluate(model.Q, tangent=False)
    assert abs(energy) < 1e-12 and np.abs(R).max() < 1e-13
    a, b = model.connectors.T
    assert np.allclose(np.linalg.norm(model.X[b] - model.X[a], axis=1), model.rest_length, rtol=1e-13)


@pytest.mark.parametrize("law", [cf.Hencky(0.02, 0.1), cf.SaintVenantKirchhoff(0.5, 0.3), cf.NeoHookean(0.1, 0.2)])
def test_patch_uniform_biaxial_stretch(law):
    """Uniform hoop and axial stretch: exact C at every point, nodal forces of the ring formula."""
    model = Model(cf.Fabric(SMALL, shell=law, yarn=None))
    l1, l2 = 1.4, 0.9
    q = model.Q.copy()
    q[:, 0] *= l1
    q[:, 2] *= l2
    c11, c22, c12 = model.cauchy_green(dofs.to_cartesian(q))
    assert np.allclose(c11, l1**2, rtol=1e-12) and np.allclose(c22, l2**2, rtol=1e-12)
    assert np.allclose(c12, 0.0, atol=1e-12)
    f = System.of_fabric(model).fabric_part(q).cartesian_forces_n  # the membrane's alone (no yarn)
    N1, _ = law.hoop_tension(l1, l2)  # per current axial length
    mesh = model.mesh
    interior = (mesh.material_coordinates[1] > 2) & (mesh.material_coordinates[1] < 6)
    f_radial = np.einsum("ni,ni->n", f, model.X * [1, 1, 0] / np.hypot(model.X[:, 0], model.X[:, 1])[:, None])
    # inward radial force per node = hoop force x 2 sin(pi/n) x current node height
    expected = N1 * 2 * np.sin(np.pi / mesh.columns) * mesh.element_height_mm * l2
    assert np.allclose(f_radial[interior], expected, rtol=1e-10)


def test_slack_connectors_carry_nothing():
    model = Model(cf.Fabric(SMALL))
    x = model.X * [0.9, 0.9, 1.0]  # shrink the cross-section: every yarn is compressed
    e, forces, (_, axial, lateral) = model.connectors_assembly(x)
    assert e == 0.0 and np.all(forces == 0.0) and np.all(axial == 0.0) and np.all(lateral == 0.0)
    data = model.zero_data()
    model.add_connector_tangent(data, (_, axial, lateral), model.Q)
    assert np.all(data == 0.0)


def _fd_check(evaluate, expand, q, n, rng, h=1e-6):
    R, K, _, E = evaluate(q)
    v = rng.standard_normal(n)
    Rp, _, _, Ep = evaluate(expand(q, h * v))
    Rm, _, _, Em = evaluate(expand(q, -h * v))
    tangent_err = np.linalg.norm((Rp - Rm) / (2 * h) - K @ v) / np.linalg.norm(K @ v)
    residual_err = abs((Ep - Em) / (2 * h) - R @ v) / abs(R @ v)
    return tangent_err, residual_err


@pytest.mark.parametrize("law", ["hencky", "svk", "neo-hookean"])
@pytest.mark.parametrize("free_z", [False, True])
@pytest.mark.parametrize("sector_columns", [None, 2])
def test_assembled_tangent_and_residual_against_finite_differences(law, free_z, sector_columns, rng):
    """Membrane + connectors + bending + AL contact, in the cylindrical unknowns; whole tube and a
    screw-periodic sector (whose image nodes add their forces and stiffness to their masters')."""
    fabric = cf.Fabric(SMALL, shell=cf.membrane_law(law, 0.05, 0.3))
    model = Model(fabric, free_z=free_z, sector_columns=sector_columns)
    leg = cf.Cylinder(60.0)
    q = model.Q.copy()
    q[:, 0] *= leg.radius_mm / q[:, 0].min()
    q = model.expand(q, 0.02 * rng.standard_normal(model.n_dofs))  # a generic state, some nodes off the leg
    lam = 1e-3 * cf.uniform_state(fabric, 60.0).pressure_kpa * model.reference_nodal_area
    contact = RigidContact(leg, lam, default_penalty(model, 0.5), 0.0, 1e-2 * float(np.median(lam)))
    problem = System.of_fabric(model, [contact])
    tangent_err, residual_err = _fd_check(problem.evaluate, model.expand, q, model.n_dofs, rng)
    assert tangent_err < 1e-6
    assert residual_err < 1e-6


def test_contact_tangent_cartesian(rng):
    leg = cf.Cylinder(100.0)
    x = rng.standard_normal((50, 3)) * 2 + np.array([leg.radius_mm, 0, 0])
    lam = np.abs(rng.standard_normal(50))
    c = RigidContact(leg, lam, np.full(50, 3.0), 0.1, smoothing_n=0.05)
    _, f, K = c.potential(x)
    h = 1e-6
    for i in range(3):
        d = np.zeros_like(x)
        d[:, i] = h
        fp = c.potential(x + d)[1]
        fm = c.potential(x - d)[1]
        assert np.allclose((fp - fm) / (2 * h), K[:, :, i], atol=1e-6)
    e = [c.potential(x + s * 1e-6 * np.eye(3)[0])[0] for s in (1, -1)]
    assert np.isclose((e[0] - e[1]) / 2e-6, f[:, 0].sum(), rtol=1e-6)


@pytest.mark.parametrize("sector_columns", [None, 2])
def test_pattern_holds_exactly_the_coupled_pairs(sector_columns):
    """The compiled pattern builder against scipy's COO -> CSR over every local block."""
    import scipy.sparse as sp

    model = Model(cf.Fabric(SMALL), sector_columns=sector_columns)
    rows, cols = [], []
    for d in model._block_dofs.values():
        d = d.astype(np.int64)
        both = (d[:, :, None] >= 0) & (d[:, None, :] >= 0)
        rows.append(np.broadcast_to(d[:, :, None], both.shape)[both])
        cols.append(np.broadcast_to(d[:, None, :], both.shape)[both])
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    ref = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(model.n_dofs,) * 2)
    ref.sum_duplicates()
    assert np.array_equal(model.pattern_indptr, ref.indptr)
    assert np.array_equal(model.pattern_indices, ref.indices)


@pytest.mark.parametrize("sector_columns", [None, 1, 2])
@pytest.mark.parametrize("orders", ["whole", "chunk", "connectors"])
def test_element_colours_never_share_a_dof(sector_columns, orders):
    """Elements (connectors) assembled in parallel (one colour) touch disjoint nodes, images counted as
    their masters."""
    model = Model(cf.Fabric(SMALL), sector_columns=sector_columns)
    order, start = {"whole": model._element_colours, "chunk": model._chunk_colours[0],
                    "connectors": model._connector_colours}[orders]
    masters = model.mesh.master_node[model.connectors if orders == "connectors" else model.cells]
    for c in range(len(start) - 1):
        # one element may hold a master and its image (a one-column sector): count each once
        touched = np.concatenate([np.unique(e) for e in masters[order[start[c]:start[c + 1]]]])
        assert len(np.unique(touched)) == len(touched)
    assert np.array_equal(np.sort(order), np.arange(len(masters)))


def test_interpolation_from_a_coarser_tube_is_bilinear():
    """Grid sequencing's prolongation: partition of unity, coarse nodes carried over, Z (a linear
    field across the seam too) reproduced exactly."""
    from compfem.mesh import TubeMesh

    coarse, fine = TubeMesh(SMALL, 1), TubeMesh(SMALL, 2)
    P = fine.interpolation_from(coarse)
    assert P.shape == (fine.n_nodes, coarse.n_nodes)
    assert np.allclose(P.sum(axis=1), 1.0)
    Zc, Zf = coarse.material_coordinates[1], fine.material_coordinates[1]
    assert np.allclose(P @ Zc, Zf, atol=1e-12)
    on_coarse = P.max(axis=1).toarray().ravel() == 1.0
    assert on_coarse.sum() == coarse.n_nodes
    with pytest.raises(ValueError):
        TubeMesh(SMALL, 3).interpolation_from(TubeMesh(SMALL, 2))


def test_residual_only_and_cached_evaluations_match_a_fresh_one(rng):
    """evaluate(q, tangent=False) gives the same residual and potential; after a multiplier update at
    the same q (the fabric's part reused) residual and tangent equal a fresh problem's."""
    fabric = cf.Fabric(SMALL)
    model = Model(fabric)
    leg = cf.Cylinder(60.0)
    q = model.Q.copy()
    q[:, 0] *= leg.radius_mm / q[:, 0].min()
    q = model.expand(q, 0.02 * rng.standard_normal(model.n_dofs))
    lam = 1e-3 * cf.uniform_state(fabric, 60.0).pressure_kpa * model.reference_nodal_area
    contact = RigidContact(leg, lam, default_penalty(model, 0.5), 0.0, 1e-2 * float(np.median(lam)))
    problem = System.of_fabric(model, [contact])
    R, K, scale, Pi = problem.evaluate(q)
    R0, K0, scale0, Pi0 = System.of_fabric(model, [contact]).evaluate(q, tangent=False)  # the BLAS residual path
    assert K0 is None and scale0 == pytest.approx(scale, rel=1e-14) and Pi0 == pytest.approx(Pi, rel=1e-14)
    assert np.allclose(R0, R, rtol=0, atol=1e-12 * np.abs(R).max())
    contact.update_multipliers(dofs.to_cartesian(q))
    R1, K1, _, Pi1 = problem.evaluate(q)
    R2, K2, _, Pi2 = System.of_fabric(model, [contact]).evaluate(q)
    assert not np.allclose(R1, R)  # the multipliers did change the residual
    assert np.allclose(R1, R2, rtol=0, atol=1e-14 * np.abs(R2).max()) and Pi1 == pytest.approx(Pi2, rel=1e-14)
    assert abs(K1 - K2).max() <= 1e-13 * abs(K2).max()


def test_the_tangent_array_pool_reuses_only_arrays_nothing_holds():
    import scipy.sparse as sp

    from compfem.model import ArrayPool

    pool = ArrayPool(4, keep=2)
    first = pool.zeros()
    first += 1.0
    held_by_a_matrix = sp.csr_matrix((first, np.arange(4), np.arange(5)), shape=(4, 4))
    second = pool.copy_of(np.arange(4.0))
    assert second is not first and np.array_equal(second, np.arange(4.0))
    view = second[1:]
    third = pool.zeros()  # both pooled arrays are held (a matrix, a view): a new one, not pooled
    assert third is not first and third is not second and np.all(third == 0) and np.all(held_by_a_matrix.data == 1)
    del held_by_a_matrix, first
    again = pool.zeros()
    assert np.all(again == 0) and again is pool._arrays[0] and np.array_equal(view, [1.0, 2.0, 3.0])
