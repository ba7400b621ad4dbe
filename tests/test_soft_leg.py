"""The soft leg (issue 18): tissue law and contact tangents by finite differences, the thick-walled
cylinder (Lame, the incompressible limit, the large-strain radial solution), the fabric on a soft
annulus against the hoop balance on the deformed skin, the stiff limit, scene files and bad input."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import compfem as cf
from compfem.cli import main
from compfem.hoop import uniform_state
from compfem.skin_contact import SkinContact, SkinSurface, catmull_rom, radial_gap
from compfem.solvers.phases import phases
from compfem.solvers.soft import build_tissue, soft_system
from compfem.contact import contact_penalties, contact_smoothing_n
from compfem.solvers.static import equilibrium_path
from compfem.tissue import (AxisymmetricTissueBody, AxisymmetricTissueMesh, TissueBody, TissueGrid, TissueMesh,
                            axial_heights_mm)

BONE_MM, SKIN_MM = 10.0, 40.0


def small_fabric(P0=200.0, course_density=0.6, **kw):
    """A short, coarse zone (a few hundred nodes) for the coupled solves."""
    return cf.Fabric(cf.Zone(P0, course_density, length_mm=12.0), **kw)


def annulus(law, grid, heights=None, band_mm=1.0):
    ring = lambda t, z: np.full(np.shape(t), SKIN_MM)  # noqa: E731
    if heights is None:
        mesh = TissueMesh(ring, (0.0, 0.0), BONE_MM, [], grid, plane=(0.0, band_mm))
    else:
        mesh = TissueMesh(ring, (0.0, 0.0), BONE_MM, [], grid, heights_mm=heights)
    return TissueBody(mesh, [law])


def skin_pressure(segments, band_mm, x, p_mpa):
    """A follower pressure p on a closed chain of skin segments (k, 2) of nodes at x: the potential p *
    enclosed area * band, its gradient (n, 3) and Hessian (3n, 3n)."""
    s = segments
    a, b = x[s[:, 0]], x[s[:, 1]]
    area = 0.5 * np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1])
    f = np.zeros_like(x)
    np.add.at(f[:, 0], s[:, 0], 0.5 * b[:, 1])
    np.add.at(f[:, 0], s[:, 1], -0.5 * a[:, 1])
    np.add.at(f[:, 1], s[:, 0], -0.5 * b[:, 0])
    np.add.at(f[:, 1], s[:, 1], 0.5 * a[:, 0])
    n = 3 * len(x)
    rows = np.concatenate([3 * s[:, 0], 3 * s[:, 1] + 1, 3 * s[:, 0] + 1, 3 * s[:, 1]])
    cols = np.concatenate([3 * s[:, 1] + 1, 3 * s[:, 0], 3 * s[:, 1], 3 * s[:, 0] + 1])
    vals = np.repeat([0.5, 0.5, -0.5, -0.5], len(s))
    scale = p_mpa * band_mm
    return scale * area, scale * f, scale * sp.csr_matrix((vals, (rows, cols)), shape=(n, n))


def pressurised(body, p_mpa, steps=1):
    """The section under the follower pressure (TissueBody.under_pressure) in `steps` load increments."""
    u = None
    for p in np.linspace(p_mpa / steps, p_mpa, steps):
        u = body.under_pressure(p, u)
    return u


def skin_radial_mm(body, u):
    X = body.mesh.nodes_mm[body.mesh.skin_nodes, :2]
    return np.einsum("ni,ni->n", u[body.mesh.skin_nodes, :2], X) / np.linalg.norm(X, axis=1)


def lame_skin_displacement_mm(law, p_mpa):
    """Plane-strain thick-walled cylinder, inner surface fixed, external pressure: u at the skin."""
    mu, lam = law.shear_modulus_mpa, law.bulk_modulus_mpa - 2.0 * law.shear_modulus_mpa / 3.0
    A = -p_mpa / (2 * (lam + mu) + 2 * mu * BONE_MM**2 / SKIN_MM**2)
    return A * (SKIN_MM - BONE_MM**2 / SKIN_MM)


def radial_solution_skin_mm(law, p_mpa):
    """The large-strain plane-strain annulus of the same neo-Hookean energy, fixed inside, follower
    pressure outside: r(R) by shooting on dP_r/dR + (P_r - P_theta)/R = 0; the skin's displacement."""
    mu, kappa = law.shear_modulus_mpa, law.bulk_modulus_mpa

    def nominal(lr, lt):
        J, I = lr * lt, lr * lr + lt * lt + 1.0
        vol = 0.5 * kappa * (J - 1.0 / J)
        return mu * J ** (-2 / 3) * (lr - I / (3 * lr)) + vol * lt, mu * J ** (-2 / 3) * (lt - I / (3 * lt)) + vol * lr

    def rhs(R, y):
        r, lr = y
        lt = r / R
        Pr, Pt = nominal(lr, lt)
        h = 1e-7
        dPr_dlr = (nominal(lr + h, lt)[0] - nominal(lr - h, lt)[0]) / (2 * h)
        dPr_dlt = (nominal(lr, lt + h)[0] - nominal(lr, lt - h)[0]) / (2 * h)
        return [lr, ((Pt - Pr) / R - dPr_dlt * (lr / R - r / R**2)) / dPr_dlr]

    def miss(lr0):
        sol = solve_ivp(rhs, (BONE_MM, SKIN_MM), [BONE_MM, lr0], rtol=1e-11, atol=1e-12)
        r, lr = sol.y[:, -1]
        return nominal(lr, r / SKIN_MM)[0] + p_mpa * r / SKIN_MM, r

    lr0 = brentq(lambda l: miss(l)[0], 0.3, 1.2, xtol=1e-13)
    return miss(lr0)[1] - SKIN_MM


# -- the tissue body ---------------------------------------------------------------------------------
@pytest.mark.parametrize("plane", [True, False])
def test_tissue_forces_and_tangent_match_finite_differences(plane):
    ray = lambda t, z: 40.0 + 3.0 * np.cos(2 * t) + 0.05 * z  # noqa: E731  an off-centre, tapering section
    grid = TissueGrid(12, (2, 1), 5.0)
    kw = {"plane": (0.0, 20.0)} if plane else {"heights_mm": np.linspace(0.0, 20.0, 3)}
    mesh = TissueMesh(ray, (1.0, 0.5), 10.0, [5.0], grid, **kw)
    body = TissueBody(mesh, [cf.NeoHookeanTissue(10.0, 0.3), cf.NeoHookeanTissue(30.0, 0.499)])
    rng = np.random.default_rng(0)
    u = np.zeros((mesh.n_nodes, 3))
    u.ravel()[body.free] = 0.5 * rng.standard_normal(body.n_dofs)
    energy, f, data = body.assemble(u)
    K = body.tangent_csr(data).toarray()
    v, h = rng.standard_normal(body.n_dofs), 1e-6
    e_p, f_p, _ = body.assemble(body.expand(u, h * v), tangent=False)
    e_m, f_m, _ = body.assemble(body.expand(u, -h * v), tangent=False)
    assert (e_p - e_m) / (2 * h) == pytest.approx(f.ravel()[body.free] @ v, rel=1e-6)
    df = (f_p - f_m).ravel()[body.free] / (2 * h)
    assert np.linalg.norm(df - K @ v) <= 1e-6 * np.linalg.norm(df)
    assert np.abs(K - K.T).max() <= 1e-12 * np.abs(K).max()


@pytest.mark.parametrize("nu", [0.3, 0.45, 0.49, 0.499])
def test_annulus_matches_lame_without_locking(nu):
    law = cf.NeoHookeanTissue(10.0, nu)
    p = 1e-5  # MPa: strains of about 1e-3
    plane = annulus(law, TissueGrid(48, (8,)))
    exact = lame_skin_displacement_mm(law, p)
    u = skin_radial_mm(plane, pressurised(plane, p))
    assert u.mean() == pytest.approx(exact, rel=1e-2)
    assert u.std() <= 1e-6 * abs(exact)


def test_hexahedra_in_plane_strain_match_lame_at_nu_0499():
    """The 3-D body with its top and bottom held axially is in plane strain: one layer of hexahedra
    pressed through the follower load of the same section."""
    law = cf.NeoHookeanTissue(10.0, 0.499)
    body = annulus(law, TissueGrid(48, (8,)), heights=np.array([0.0, 1.0]))
    p = 1e-5
    u = np.zeros((body.mesh.n_nodes, 3))
    for _ in range(10):
        _, f, data = body.assemble(u)
        _, fp, Kp = _hex_ring_pressure(body, body.mesh.nodes_mm + u, p)
        R = (f + fp).ravel()[body.free]
        if np.linalg.norm(R) < 1e-9 * np.linalg.norm(fp):
            break
        u = body.expand(u, -spla.spsolve((body.tangent_csr(data) + Kp[body.free][:, body.free]).tocsc(), R))
    exact = lame_skin_displacement_mm(law, p)
    assert skin_radial_mm(body, u).mean() == pytest.approx(exact, rel=1e-2)


def _hex_ring_pressure(body, x, p_mpa):
    """The follower pressure on a one-layer hexahedral annulus: each face ring carries half the band."""
    mesh = body.mesh
    n_t = mesh.shape[1]
    total = [0.0, np.zeros_like(x), None]
    for k in (0, 1):
        ring = mesh.node_id(k, np.arange(n_t), mesh.shape[2] - 1)
        e, f, K = skin_pressure(np.column_stack([ring, np.roll(ring, -1)]), 0.5, x, p_mpa)
        total = [total[0] + e, total[1] + f, K if total[2] is None else total[2] + K]
    return total


def test_the_library_skin_pressure_is_the_enclosed_area_potential():
    body = annulus(cf.NeoHookeanTissue(10.0, 0.45), TissueGrid(12, (2,)), band_mm=3.0)
    rng = np.random.default_rng(2)
    u = 0.3 * rng.standard_normal((body.mesh.n_nodes, 3)) * [1.0, 1.0, 0.0]
    mine = skin_pressure(body.mesh.skin_segments, 3.0, body.mesh.nodes_mm + u, 2e-3)
    theirs = body.skin_pressure_load(u, 2e-3)
    assert theirs[0] == pytest.approx(mine[0], rel=1e-12)
    assert np.allclose(theirs[1], mine[1], rtol=0, atol=1e-15) and abs(theirs[2] - mine[2]).max() < 1e-15


def test_incompressible_annulus_on_its_bone_does_not_move_and_carries_the_pressure_hydrostatically():
    """Closed form, incompressible neo-Hookean, any load: with the inner surface fixed and no axial
    strain every ring keeps its area, so r = R and sigma = -p I (u = 0 at any pressure)."""
    law = cf.NeoHookeanTissue(10.0, 0.499)
    body = annulus(law, TissueGrid(32, (6,)))
    p = 5e-3  # half the modulus: far from small strain
    u = pressurised(body, p, steps=2)
    compressible = radial_solution_skin_mm(cf.NeoHookeanTissue(10.0, 0.3), p)
    assert np.abs(u).max() <= 0.01 * abs(compressible)
    _, hydrostatic, mises = body.stresses_kpa(u)
    assert hydrostatic == pytest.approx(-1e3 * p, rel=1e-2)
    assert mises.max() <= 1e-2 * 1e3 * p


def test_large_strain_annulus_matches_the_radial_solution():
    law = cf.NeoHookeanTissue(10.0, 0.45)
    p = 3e-3  # 0.3 E: the skin moves in by about 9 % of the tissue's depth
    body = annulus(law, TissueGrid(48, (12,)))
    reference = radial_solution_skin_mm(law, p)
    assert reference < -0.02 * (SKIN_MM - BONE_MM)
    assert skin_radial_mm(body, pressurised(body, p, steps=3)).mean() == pytest.approx(reference, rel=1e-2)
    assert lame_skin_displacement_mm(law, p) != pytest.approx(reference, rel=2e-2)  # the load is large strain


# -- the skin contact ------------------------------------------------------------------------------
def _skin_patches(d, m, rng):
    """m random patches near angle 0 of a 3 mm cylinder (4 nodes round, and 4 rows 1 mm apart where d = 2)
    and points p outside them."""
    theta = np.array([-0.2, 0.0, 0.2, 0.4])
    row = np.stack([3 * np.cos(theta), 3 * np.sin(theta), np.zeros(4)], axis=1)
    base = row if d == 1 else np.concatenate([row + [0.0, 0.0, z] for z in (-1.0, 0.0, 1.0, 2.0)])
    X = base + 0.05 * rng.standard_normal((m, len(base), 3))
    angle = 0.1 + 0.05 * rng.standard_normal(m)
    p = np.stack([3.3 * np.cos(angle), 3.3 * np.sin(angle), 0.5 + 0.1 * rng.standard_normal(m)], axis=1)
    return p, X


@pytest.mark.parametrize("d, ends", [(1, None), (2, None), (2, "low"), (2, "high")])
def test_radial_gap_gradient_and_hessian_match_finite_differences(d, ends):
    rng = np.random.default_rng(1)
    m = 6
    p, X = _skin_patches(d, m, rng)
    ends = (np.full(m, ends == "low"), np.full(m, ends == "high"))
    g, G, H, u = radial_gap(p, X, np.full((m, d), 0.5), ends)
    assert np.all((u > 0) & (u < 1))
    y = np.concatenate([p[:, None], X], axis=1).reshape(m, -1)
    h, G_fd, H_fd = 1e-6, np.zeros_like(G), np.zeros_like(H)
    for j in range(y.shape[1]):
        plus, minus = y.copy(), y.copy()
        plus[:, j] += h
        minus[:, j] -= h
        gp, Gp, _, _ = radial_gap(plus[:, :3], plus[:, 3:].reshape(X.shape), u, ends)
        gm, Gm, _, _ = radial_gap(minus[:, :3], minus[:, 3:].reshape(X.shape), u, ends)
        G_fd[:, j], H_fd[:, :, j] = (gp - gm) / (2 * h), (Gp - Gm) / (2 * h)
    assert np.abs(G - G_fd).max() <= 1e-7 * np.abs(G).max()
    assert np.abs(H - H_fd).max() <= 1e-6 * np.abs(H).max()
    assert np.abs(H - H.transpose(0, 2, 1)).max() <= 1e-12 * np.abs(H).max()
    # along the ray from the skin point the gap is the radial distance
    ray = p * [1.0, 1.0, 0.0] / np.linalg.norm(p[:, :2], axis=1)[:, None]
    assert radial_gap(p + 0.3 * ray, X, u, ends)[0] == pytest.approx(g + 0.3, rel=1e-9)


@pytest.mark.parametrize("nodes, girth_rtol", [(32, 1e-4), (64, 1e-5), (128, 1e-6)])
def test_the_smooth_skin_of_an_ellipse_has_its_girth(nodes, girth_rtol):
    """Catmull-Rom round 64 nodes on rays of an ellipse of aspect 1.3 keeps its girth to 1e-5 (the README's
    figure; the error falls as h^4)."""
    a, b = 1.3, 1.0
    theta = 2 * np.pi * np.arange(nodes) / nodes
    r = 1 / np.sqrt((np.cos(theta) / a) ** 2 + (np.sin(theta) / b) ** 2)
    P = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
    B = catmull_rom(np.linspace(0.0, 1.0, 400, endpoint=False))[0]
    curve = np.concatenate([B @ P[(j + np.arange(-1, 3)) % nodes] for j in range(nodes)])
    girth = np.linalg.norm(np.diff(np.vstack([curve, curve[:1]]), axis=0), axis=1).sum()
    m = (a - b) ** 2 / (a + b) ** 2  # Ramanujan's second approximation (error ~ 1e-10 at this aspect)
    exact = np.pi * (a + b) * (1 + 3 * m / (10 + np.sqrt(4 - 3 * m)))
    assert abs(girth / exact - 1) <= girth_rtol
    assert abs(girth / exact - 1) >= 1e-3 * girth_rtol  # the bound is the error's size, not slack


@pytest.mark.parametrize("model", ["plane-strain", "3d"])
def test_the_smooth_skin_interpolates_its_nodes_and_its_gap_is_continuous_round_the_leg(model):
    """On a deformed skin the located point lies on each node's ray, the skin passes through its nodes, and
    the gap and its gradient change continuously from patch to patch (the skin is C1 round the section)."""
    leg = cf.SoftLeg(cf.EllipticCylinder(230.0, 1.3), cf.NeoHookeanTissue(20.0, 0.45), (cf.Bone(5.0, -3.0, 12.0),),
                     model=model, grid=TissueGrid(24, (2,), 4.0))
    body, _ = build_tissue(leg, small_fabric(), equilibrium_path(small_fabric(), leg)[0].model)
    mesh = body.mesh
    rng = np.random.default_rng(3)
    y = mesh.nodes_mm + 0.3 * rng.standard_normal(mesh.nodes_mm.shape) * ~body.fixed
    skin = SkinSurface(mesh.skin_rings, mesh.plane_strain)
    z0, z1 = mesh.nodes_mm[mesh.skin_rings[[0, -1]], 2].mean(axis=1) if not mesh.plane_strain else (0.0, 0.0)
    def gap_round(samples):
        angle = np.linspace(0.0, 2 * np.pi, samples + 1)
        z = np.full_like(angle, 0.5 * (z0 + z1) + 0.37)
        p = np.stack([60 * np.cos(angle), 60 * np.sin(angle), z], axis=1)
        nodes, u, ends = skin.locate(p, y)
        assert np.all((u >= 0) & (u <= 1 + 1e-12))
        g, grad, _, _ = radial_gap(p, y[nodes], u, ends, hessian=False)
        S = p - g[:, None] * (p * [1.0, 1.0, 0.0] / 60.0)
        assert np.abs(S[:, 0] * p[:, 1] - S[:, 1] * p[:, 0]).max() <= 1e-9 * 60**2  # on the ray
        return g, grad

    # halving the sample spacing quarters a C1 curve's largest second difference (a kink: halves it; a jump:
    # keeps it)
    (g, grad), (g_fine, _) = gap_round(2000), gap_round(4000)
    assert np.abs(np.diff(g, 2)).max() / np.abs(np.diff(g_fine, 2)).max() > 3.5
    normal = grad[:, :3] / np.linalg.norm(grad[:, :3], axis=1)[:, None]
    assert np.einsum("ni,ni->n", normal[1:], normal[:-1]).min() > np.cos(2 * np.pi / 24 / 4)
    # through the nodes: a ray through a skin node finds that node
    ring = mesh.skin_rings[0]
    q = y[ring] * [1.02, 1.02, 1.0]
    if not mesh.plane_strain:
        q[:, 2] = y[ring, 2]
    nodes, u, ends = skin.locate(q, y)
    g = radial_gap(q, y[nodes], u, ends, hessian=False)[0]
    assert g == pytest.approx(0.02 * np.linalg.norm(y[ring, :2], axis=1), rel=1e-8)


@pytest.mark.parametrize("model", ["plane-strain", "3d"])
def test_coupled_fabric_tissue_tangent_matches_finite_differences(model):
    fabric = small_fabric()
    leg = cf.SoftLeg(cf.Cylinder(230.0), cf.NeoHookeanTissue(20.0, 0.45), (cf.Bone(0, 0, 12.0),), model=model,
                     grid=TissueGrid(16, (3,), 4.0))
    path, _ = equilibrium_path(fabric, leg)
    m = path.model
    body, _ = build_tissue(leg, fabric, m)
    path.advance(leg.surface)
    _, q, multipliers = path.state
    contact = SkinContact(SkinSurface(body.mesh.skin_rings, body.mesh.plane_strain), multipliers,
                          contact_penalties(m, path.options, 0.1), 0.0, contact_smoothing_n(path.options, multipliers))
    rng = np.random.default_rng(0)
    u = np.zeros((body.mesh.n_nodes, 3))
    u.ravel()[body.free] = 0.05 * rng.standard_normal(body.n_dofs)
    problem = soft_system(m, body, contact, 1.0, phases=phases())
    R, K, _, _ = problem.evaluate((q, u))
    v = 1e-3 * rng.standard_normal(problem.n)
    v[: m.n_dofs] *= np.where(m.free % 3 == 1, 1e-2, 1.0)  # angles: radians
    h = 1e-4
    R_p, _, _, e_p = problem.evaluate(problem.expand((q, u), h * v), tangent=False)
    R_m, _, _, e_m = problem.evaluate(problem.expand((q, u), -h * v), tangent=False)
    assert (e_p - e_m) / (2 * h) == pytest.approx(R @ v, rel=1e-5)
    assert np.linalg.norm((R_p - R_m) / (2 * h) - K @ v) <= 1e-6 * np.linalg.norm(K @ v)
    assert abs(K - K.T).max() <= 1e-12 * abs(K).max()


# -- the coupled solve against references ---------------------------------------------------------------
@pytest.mark.parametrize("model", ["axisymmetric", "plane-strain"])
def test_fabric_on_a_soft_annulus_matches_the_hoop_balance_on_the_deformed_skin(model):
    """p = N(lambda(r')) / r' with r'(p) the skin radius the annulus takes under p (the radial solution):
    the FE pressure's drop from the rigid leg's is the reference's within 0.5 %, for the exact axisymmetric
    reduction (the sector on the pressed skin) and for the coupled whole tube on a plane-strain section. (The
    3-D body is not held to it: its band's cut edges press less, and the tissue carries that along the leg.)"""
    fabric = small_fabric()
    law = cf.NeoHookeanTissue(5.0, 0.3)
    leg = cf.SoftLeg(cf.Cylinder(2 * math.pi * SKIN_MM), law, (cf.Bone(0.0, 0.0, BONE_MM),), model=model,
                     grid=TissueGrid(48, (4,)), tissue_beyond_mm=0.0)  # confined: the r-z section held at its ends
    res = cf.solve(fabric, leg)
    assert res.report["tissue"]["kind"] == model
    assert res.report["model"]["kind"] == ("sector" if model == "axisymmetric" else "full")

    def hoop_kpa(radius_mm):
        return uniform_state(fabric, 2 * math.pi * radius_mm).pressure_kpa

    p_ref = brentq(lambda p: p - hoop_kpa(SKIN_MM + radial_solution_skin_mm(law, 1e-3 * p)), 0.2 * hoop_kpa(SKIN_MM),
                   hoop_kpa(SKIN_MM), xtol=1e-12)
    expected_ratio = p_ref / hoop_kpa(SKIN_MM)
    assert expected_ratio < 0.97  # the tissue's give is a few per cent of the pressure here
    assert res.mean_pressure_kpa / res.rigid_leg_pressure_kpa == pytest.approx(expected_ratio, rel=5e-3)
    assert res.max_indentation_mm == pytest.approx(-radial_solution_skin_mm(law, 1e-3 * p_ref), rel=2e-2)


def test_a_stiff_tissue_gives_the_rigid_leg_and_a_soft_one_less():
    fabric = small_fabric(course_density=0.8)  # another course density than the other tests'
    grid = TissueGrid(64, (3,), 4.0)
    results = {}
    for E in (1e6, 20.0):
        leg = cf.SoftLeg(cf.EllipticCylinder(230.0, 1.3), cf.NeoHookeanTissue(E, 0.49), (cf.Bone(0, 0, 12.0),),
                         model="plane-strain", grid=grid)
        with pytest.warns(UserWarning) if E > 1e5 else _nothing():
            results[E] = cf.solve(fabric, leg)
    stiff, soft = results[1e6], results[20.0]
    assert stiff.mean_pressure_kpa == pytest.approx(stiff.rigid_leg_pressure_kpa, rel=1e-4)
    assert stiff.max_indentation_mm < 1e-3 * soft.max_indentation_mm
    assert soft.mean_pressure_kpa < stiff.mean_pressure_kpa


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


# -- scenes, the CLI and bad input ----------------------------------------------------------------------
SOFT_SCENE = """
[zone]
initial_perimeter_mm = 200
course_density_per_mm = 0.6
length_mm = 12
[leg]
shape = "soft"
section = "ellipse"
perimeter_mm = 230
aspect_ratio = 1.2
bone_radius_mm = 12
[tissue]
E_kpa = 30
nu = 0.49
around = 32
radial = [1, 2]
model = "plane-strain"
[[tissue.layer]]
thickness_mm = 4
E_kpa = 10
nu = 0.45
"""


def test_a_soft_scene_round_trips_and_the_cli_reports_indentation(tmp_path, capsys):
    path = tmp_path / "soft.toml"
    path.write_text(SOFT_SCENE)
    scene = cf.Scene.read(path)
    leg = scene.leg
    assert isinstance(leg, cf.SoftLeg) and leg.layers[0].law.E_kpa == 10.0 and leg.grid.radial == (1, 2)
    from compfem.scene import build_scene, scene_tables

    again = build_scene(scene_tables(scene.fabric, leg)).leg
    assert again.tissue_inputs() == leg.tissue_inputs() and again.inputs() == leg.inputs()
    assert main(["solve", str(path), "--json", "--compare-rigid"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["max_indentation_mm"] > 0 and 0 < out["mean_pressure_kpa"] < out["rigid_leg_pressure_kpa"]
    assert out["tissue_model"]["kind"] == "plane-strain" and "requested" in out["tissue_model"]["reason"]
    assert main(["solve", str(path), "--json"]) == 0
    assert "rigid_leg_pressure_kpa" not in json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("change, words", [
    ({"E_kpa": 0}, "E_kpa must be finite and > 0"),
    ({"E_kpa": float("nan")}, "E_kpa must be finite"),
    ({"nu": 0.5}, "nu must lie in [0, 0.5)"),
    ({"nu": -0.1}, "nu must lie in [0, 0.5)"),
    ({"bone": cf.Bone(20.0, 0.0, 20.0)}, "leaves the skin"),
    ({"bone": cf.Bone(0.0, 0.0, 36.2)}, "touches the skin"),
    ({"layer": 40.0}, "thicker than the tissue"),
])
def test_bad_soft_legs_are_refused_by_name(change, words):
    law = dict(E_kpa=change.get("E_kpa", 20.0), nu=change.get("nu", 0.49))
    with pytest.raises(cf.InputError, match=words.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")):
        layers = (cf.TissueLayer(change["layer"], cf.NeoHookeanTissue(10.0, 0.49)),) if "layer" in change else ()
        cf.SoftLeg(cf.Cylinder(230.0), cf.NeoHookeanTissue(**law), (change.get("bone", cf.Bone()),), layers)


def test_a_scan_with_no_room_for_the_bone_and_bad_scene_tables_fail_in_one_line(tmp_path, capsys):
    from compfem.legs import SHIPPED_LEGS

    scan = cf.ScannedLeg.from_file(SHIPPED_LEGS / "makehuman_left_leg.ply", fabric_centre_height_mm=200.0)
    with pytest.raises(cf.InputError, match="bone 1 .* leaves the skin"):
        cf.SoftLeg(scan, cf.NeoHookeanTissue(20.0), (cf.Bone(0.0, 0.0, 60.0),))
    for text, words in (
        (SOFT_SCENE.replace("E_kpa = 30", "E_kpa = -3"), "E_kpa must be finite and > 0"),
        (SOFT_SCENE.replace("nu = 0.49", "nu = 0.5"), "nu must lie in [0, 0.5)"),
        (SOFT_SCENE.replace("bone_radius_mm = 12", "bone_radius_mm = 40"), "leaves the skin"),
        (SOFT_SCENE.replace("thickness_mm = 4", "thickness_mm = 30"), "thicker than the tissue"),
        (SOFT_SCENE.replace("radial = [1, 2]", "radial = [2]"), "needs 2 numbers"),
        (SOFT_SCENE.replace("radial = [1, 2]", "radial = [1, 2]\nbeyond_mm = -5"), "beyond_mm (the tissue past each end"),
        (SOFT_SCENE.replace('section = "ellipse"', 'section = "cube"'), "section must be one of"),
        (SOFT_SCENE.replace("[[tissue.layer]]", "[[tissue.layers]]"), "unknown key 'layers'"),
    ):
        path = tmp_path / "bad.toml"
        path.write_text(text)
        assert main(["solve", str(path)]) == 2, words
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and words in err, err


def test_a_rigid_scene_refuses_compare_rigid_and_tissue(tmp_path, capsys):
    path = tmp_path / "rigid.toml"
    path.write_text('[zone]\npreset = "ankle"\n[leg]\nperimeter_mm = 230\n')
    assert main(["solve", str(path), "--compare-rigid"]) == 2
    assert "--compare-rigid" in capsys.readouterr().err
    path.write_text('[zone]\npreset = "ankle"\n[leg]\nperimeter_mm = 230\n[tissue]\nE_kpa = 10\n')
    assert main(["solve", str(path)]) == 2
    assert "[tissue] goes with a soft leg" in capsys.readouterr().err


def test_a_soft_result_exports_its_tissue_and_renders_the_section(tmp_path):
    import meshio
    from PIL import Image

    fabric = small_fabric(P0=210.0, course_density=0.7)
    leg = cf.SoftLeg(cf.EllipticCylinder(230.0, 1.2), cf.NeoHookeanTissue(30.0, 0.49), (cf.Bone(0, 0, 12.0),),
                     model="3d", grid=TissueGrid(24, (2,), 8.0), tissue_beyond_mm=10.0)  # a short reach: a fast test
    res = cf.solve(fabric, leg)
    assert res.report["tissue"]["kind"] == "3d" and res.max_indentation_mm > 0
    assert res.report["tissue"]["beyond_band_mm"] == [10.0, 10.0] and res.report["tissue"]["ends"] == "traction-free"
    written = {p.name for p in res.export(tmp_path)}
    assert {"tissue.vtu", "tissue_section.png", "result.json", "fabric.vtu"} <= written
    back = meshio.read(tmp_path / "tissue.vtu")
    assert back.cells[0].type == "hexahedron" and len(back.cells[0].data) == res.tissue.mesh.n_elements
    assert np.allclose(back.cell_data["von_mises_kpa"][0], res.tissue_stresses_kpa[2])
    assert np.allclose(back.points, res.tissue_positions_mm)
    # the hexahedra are valid in VTK's order: positive volumes
    import pyvista as pv

    assert float(pv.read(tmp_path / "tissue.vtu").compute_cell_sizes()["Volume"].min()) > 0
    image = np.asarray(Image.open(tmp_path / "tissue_section.png").convert("RGB"), float)
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50  # a coloured section, not a blank frame
    assert json.loads((tmp_path / "result.json").read_text())["max_indentation_mm"] == pytest.approx(res.max_indentation_mm)


def test_a_second_bone_holds_the_tissue_inside_it_and_the_makehuman_bones_fit_the_scan():
    from compfem.legs import SHIPPED_LEGS
    from compfem.legs import makehuman_bones

    fabric = small_fabric()
    leg = cf.SoftLeg(cf.EllipticCylinder(300.0, 1.2), cf.NeoHookeanTissue(20.0), (cf.Bone(-8.0, 0.0, 12.0),
                                                                                  cf.Bone(22.0, 5.0, 6.0)),
                     grid=TissueGrid(48, (6,)))
    path, _ = equilibrium_path(fabric, leg)
    body, report = build_tissue(leg, fabric, path.model)
    inside = np.hypot(*(body.mesh.nodes_mm[:, :2] - [22.0, 5.0]).T) <= 6.0
    assert report["held_bone_nodes"] == inside.sum() > 0 and body.fixed[inside].all()
    assert np.hypot(*(body.mesh.nodes_mm[body.mesh.ring == 0, :2] - [-8.0, 0.0]).T) == pytest.approx(12.0)
    tiny = cf.SoftLeg(leg.surface, cf.NeoHookeanTissue(20.0), (cf.Bone(-8.0, 0.0, 12.0), cf.Bone(22.0, 5.0, 0.2)),
                      grid=TissueGrid(16, (2,)))
    with pytest.raises(cf.InputError, match="bone 2 .* holds no node"):
        build_tissue(tiny, fabric, path.model)
    scan = cf.ScannedLeg.from_file(SHIPPED_LEGS / "makehuman_left_leg.ply", fabric_centre_height_mm=240.0)
    tibia, fibula = makehuman_bones(scan, 240.0)
    cf.SoftLeg(scan, cf.NeoHookeanTissue(20.0), (tibia, fibula))  # inside the skin, apart: no error
    # the tibia lies ahead (-y in the input frame) and medial (-x) of the fibula
    t, f = (scan.to_input_frame(np.array([[b.centre_x_mm, b.centre_y_mm, 240.0]]))[0] for b in (tibia, fibula))
    assert t[1] < f[1] and t[0] < f[0]


def test_patch_groups_partition_the_fabric_nodes_by_patch():
    """Every fabric node is in exactly one group, and the nodes of a group share their patch's control nodes."""
    from compfem.skin_contact import patch_groups

    rng = np.random.default_rng(4)
    patches = rng.permutation(7 * 16).reshape(7, 16)  # a skin node is the corner of one patch only
    nodes = patches[rng.integers(0, 7, size=200)]
    order, start = patch_groups(nodes)
    assert np.array_equal(np.sort(order), np.arange(200))
    groups = [order[start[q]:start[q + 1]] for q in range(len(start) - 1)]
    assert len(groups) == len(np.unique(nodes, axis=0))
    assert all(np.all(nodes[g] == nodes[g[0]]) for g in groups)


# -- the tissue beyond the band (issue 31): the axisymmetric r-z section and the extended 3-D body -------------
RESEARCHER = {"bone_mm": 12.0, "skin_mm": 36.61, "half_band_mm": 25.0, "beyond_mm": 150.0, "E_kpa": 20.0, "p_kpa": 2.2}
#: her axisymmetric FE (linear elastic, free ends): the skin's indentation at the band's centre (mm) by nu
RESEARCHER_INDENTATION_MM = {0.45: 1.10, 0.49: 0.83, 0.499: 0.77}
#: what today's confined models report for it (plane strain, F_zz = 1: Lame)
CONFINED_INDENTATION_MM = {0.45: 0.52, 0.49: 0.107, 0.499: 0.011}


def test_axisymmetric_tissue_forces_and_tangent_match_finite_differences():
    mesh = AxisymmetricTissueMesh(12.0, 36.0, [5.0], (2, 3), axial_heights_mm(-10.0, 10.0, 5.0, 12.0, 8.0))
    body = AxisymmetricTissueBody(mesh, [cf.NeoHookeanTissue(10.0, 0.3), cf.NeoHookeanTissue(30.0, 0.499)])
    rng = np.random.default_rng(0)
    u = np.zeros((mesh.n_nodes, 3))
    u.ravel()[body.free] = 0.5 * rng.standard_normal(body.n_dofs)
    assert not body.fixed[(mesh.row == 0) & (mesh.ring > 0), 2].any()  # free ends
    energy, f, data = body.assemble(u)
    K = body.tangent_csr(data).toarray()
    v, h = rng.standard_normal(body.n_dofs), 1e-6
    e_p, f_p, _ = body.assemble(body.expand(u, h * v), tangent=False)
    e_m, f_m, _ = body.assemble(body.expand(u, -h * v), tangent=False)
    assert (e_p - e_m) / (2 * h) == pytest.approx(f.ravel()[body.free] @ v, rel=1e-6)
    df = (f_p - f_m).ravel()[body.free] / (2 * h)
    assert np.linalg.norm(df - K @ v) <= 1e-6 * np.linalg.norm(df)
    assert np.abs(K - K.T).max() <= 1e-12 * np.abs(K).max()


def test_graded_heights_cover_the_band_uniformly_and_reach_exactly():
    z = axial_heights_mm(0.0, 50.0, 4.0, 100.0, 30.0)
    inside = z[(z >= 0.0) & (z <= 50.0)]
    assert z[0] == pytest.approx(-100.0) and z[-1] == pytest.approx(80.0)
    assert np.allclose(np.diff(inside), 50.0 / 13) and inside[0] == 0.0 and inside[-1] == 50.0
    steps = np.diff(z[z >= 50.0 - 1e-9])
    assert np.all(steps[1:] > steps[:-1])  # growing away from the band
    assert np.array_equal(axial_heights_mm(0.0, 50.0, 4.0), inside)


@pytest.mark.parametrize("nu", [0.45, 0.499])
def test_confined_axisymmetric_section_is_the_large_strain_plane_strain_annulus(nu):
    """Held axially at both ends and loaded evenly, the r-z section has u_z = 0: it is the plane-strain annulus
    (the shooting solution of the same energy at a large load, and Lame at a small one)."""
    law = cf.NeoHookeanTissue(10.0, nu)
    body = AxisymmetricTissueBody(AxisymmetricTissueMesh(BONE_MM, SKIN_MM, [], (12,), np.linspace(0.0, 4.0, 3)), [law],
                                  held_ends=True)
    skin = body.mesh.skin_nodes
    p = 3e-3 if nu < 0.49 else 1e-5
    reference = radial_solution_skin_mm(law, p) if nu < 0.49 else lame_skin_displacement_mm(law, p)
    # the follower pressure p on the pressed skin is the radial line load 2 pi r' p: a fixed point in r'
    u, r = None, SKIN_MM
    for _ in range(30):
        u = body.under_band_load(2 * math.pi * r * p, 0.0, 4.0, u, rtol=1e-9)
        r, r_before = SKIN_MM + u[skin, 0].mean(), r
        if abs(r - r_before) < 1e-12 * SKIN_MM:
            break
    assert np.abs(u[:, 2]).max() <= 1e-9 * abs(reference)
    assert u[skin, 0] == pytest.approx(reference, rel=1e-2 if nu < 0.49 else 2e-2)


def _linear_axisymmetric_reference_mm(nu, radial=8):
    """The researcher's case in scikit-fem's own linear axisymmetric elasticity (quadratic quadrilaterals,
    weight 2 pi r, hoop strain u_r / r, written here as a BilinearForm): the skin's inward displacement (mm)
    at the band's centre under 2.2 kPa on the reference skin, bone held, ends free."""
    from skfem import Basis, BilinearForm, ElementQuad2, ElementVector, FacetBasis, LinearForm, MeshQuad, asm, condense
    from skfem import solve as skfem_solve

    c = RESEARCHER
    E = 1e-3 * c["E_kpa"]
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    a, b, half = c["bone_mm"], c["skin_mm"], c["half_band_mm"]
    r = np.linspace(a, b, radial + 1)
    h = (b - a) / radial
    z = list(np.linspace(0.0, half, int(round(half / h)) + 1))
    while z[-1] < half + c["beyond_mm"]:
        h *= 1.08
        z.append(min(z[-1] + h, half + c["beyond_mm"]))
    z = np.array(z)
    mesh = MeshQuad.init_tensor(r, np.concatenate([-z[::-1], z[1:]]))
    element = ElementVector(ElementQuad2())
    basis = Basis(mesh, element, intorder=5)

    @BilinearForm
    def stiffness(u, v, w):
        def strain(u):
            g = u.grad
            return g[0][0], g[1][1], u[0] / w.x[0], 0.5 * (g[0][1] + g[1][0])

        er, ez, et, erz = strain(u)
        fr, fz, ft, frz = strain(v)
        return 2 * np.pi * w.x[0] * (lam * (er + ez + et) * (fr + fz + ft) + 2 * mu * (er * fr + ez * fz + et * ft + 2 * erz * frz))

    p = 1e-3 * c["p_kpa"]

    @LinearForm
    def load(v, w):
        return -p * v[0] * 2 * np.pi * w.x[0]

    band = FacetBasis(mesh, element, intorder=5,
                      facets=mesh.facets_satisfying(lambda x: (np.abs(x[0] - b) < 1e-9) & (np.abs(x[1]) <= half + 1e-9)))
    u = skfem_solve(*condense(asm(stiffness, basis), asm(load, band), D=basis.get_dofs(lambda x: np.abs(x[0] - a) < 1e-9).all()))
    centre = np.flatnonzero((np.abs(mesh.p[0] - b) < 1e-9) & (np.abs(mesh.p[1]) < 1e-9))[0]
    return -u[basis.nodal_dofs[0, centre]]


def _compfem_researcher_case(nu, p_kpa, beyond_mm=None, radial=6):
    """compfem's r-z tissue (`radial` elements through the depth, 6 on the default grid) on her case: the skin's
    inward displacement (mm) at the band's centre under the radial line load 2 pi R p (p kPa on the reference
    skin)."""
    c = RESEARCHER
    beyond = c["beyond_mm"] if beyond_mm is None else beyond_mm
    half = c["half_band_mm"]
    depth = c["skin_mm"] - c["bone_mm"]
    mesh = AxisymmetricTissueMesh(c["bone_mm"], c["skin_mm"], [], (radial,),
                                  axial_heights_mm(-half, half, depth / radial, beyond, beyond))
    body = AxisymmetricTissueBody(mesh, [cf.NeoHookeanTissue(c["E_kpa"], nu)], held_ends=beyond == 0)
    u = body.under_band_load(2 * math.pi * c["skin_mm"] * 1e-3 * p_kpa, -half, half, rtol=1e-8)
    skin = mesh.skin_nodes
    return -u[skin[np.argmin(np.abs(mesh.nodes_mm[skin, 2]))], 0]


@pytest.mark.parametrize("nu", [0.45, 0.49, 0.499])
def test_axisymmetric_tissue_beyond_the_band_matches_a_linear_rz_reference_and_the_researchers_fe(nu):
    """At a small load (2.2 Pa: the linear limit) compfem's r-z section with free ends, scaled to 2.2 kPa, is
    scikit-fem's quadratic linear-elastic r-z FE within 1 % on the default grid (6 elements through the depth:
    -0.3, -0.5, -0.6 % at nu 0.45, 0.49, 0.499) and within 0.3 % at twice its resolution (the error falls with
    the mesh), and the researcher's figures within 3 %; the confined section (today's) is the Lame figure she
    compared against, 2 to 70 x too small."""
    reference = _linear_axisymmetric_reference_mm(nu)
    coarse, fine = (1e3 * _compfem_researcher_case(nu, 2.2e-3, radial=n) for n in (6, 12))
    assert coarse == pytest.approx(reference, rel=1e-2) and fine == pytest.approx(reference, rel=3e-3)
    assert abs(fine - reference) < abs(coarse - reference)
    assert fine == pytest.approx(RESEARCHER_INDENTATION_MM[nu], rel=3e-2)
    confined = 1e3 * _compfem_researcher_case(nu, 2.2e-3, beyond_mm=0.0)
    assert confined == pytest.approx(CONFINED_INDENTATION_MM[nu], rel=5e-2)


@pytest.mark.slow
@pytest.mark.parametrize("nu", [0.45, 0.49])
def test_axisymmetric_section_at_2_2_kpa_is_the_extended_3d_body(nu):
    """At the researcher's 2.2 kPa the neo-Hookean law is 7-9 % stiffer than her linear FE (the figure the
    validation quotes); two independent implementations of it agree there: the r-z section and the 3-D
    hexahedra (Cartesian, 32 round) with free ends under the same dead radial load, within 1 %."""
    c = RESEARCHER
    law = cf.NeoHookeanTissue(c["E_kpa"], nu)
    half, depth = c["half_band_mm"], c["skin_mm"] - c["bone_mm"]
    z = axial_heights_mm(-half, half, depth / 6, 100.0, 100.0)
    rz = _compfem_researcher_case(nu, c["p_kpa"], beyond_mm=100.0)
    assert 0.88 < rz / RESEARCHER_INDENTATION_MM[nu] < 0.95  # large strain: stiffer than linear
    mesh = TissueMesh(lambda t, zz: np.full(np.shape(t), c["skin_mm"]), (0.0, 0.0), c["bone_mm"], [],
                      TissueGrid(32, (6,)), heights_mm=z)
    body = TissueBody(mesh, [law], held_ends=False)
    weights = AxisymmetricTissueMesh(c["bone_mm"], c["skin_mm"], [], (6,), z).skin_weights_mm(-half, half)
    q = 2 * math.pi * c["skin_mm"] * 1e-3 * c["p_kpa"]
    external = np.zeros((mesh.n_nodes, 3))
    for k, ring in enumerate(mesh.skin_rings):
        external[ring, :2] = -q * weights[k] / len(ring) * mesh.nodes_mm[ring, :2] / c["skin_mm"]
    fe, u = external.ravel()[body.free], np.zeros((mesh.n_nodes, 3))
    for _ in range(20):
        _, f, data = body.assemble(u)
        R = f.ravel()[body.free] - fe
        if np.linalg.norm(R) < 1e-9 * np.linalg.norm(fe):
            break
        u = body.expand(u, -spla.spsolve(body.tangent_csr(data).tocsc(), R))
    ring = mesh.skin_rings[np.argmin(np.abs(z))]
    hexa = -np.mean(np.einsum("ni,ni->n", u[ring, :2], mesh.nodes_mm[ring, :2])) / c["skin_mm"]
    assert hexa == pytest.approx(rz, rel=1e-2)


def test_the_tissue_model_is_chosen_with_its_reason_and_reaches_past_the_band():
    fabric = small_fabric()
    circle = cf.SoftLeg(cf.Cylinder(230.0), cf.NeoHookeanTissue(20.0), (cf.Bone(0.0, 0.0, 12.0),))
    ellipse = cf.SoftLeg(cf.EllipticCylinder(230.0, 1.3), cf.NeoHookeanTissue(20.0), (cf.Bone(0.0, 0.0, 12.0),))
    asked = cf.SoftLeg(cf.EllipticCylinder(230.0, 1.3), cf.NeoHookeanTissue(20.0), (cf.Bone(0.0, 0.0, 12.0),),
                       model="plane-strain")
    assert circle.tissue_model(fabric)[0] == "axisymmetric" and "r-z" in circle.tissue_model(fabric)[1]
    kind, why = ellipse.tissue_model(fabric)
    assert kind == "3d" and "plane strain would hold it" in why
    assert asked.tissue_model(fabric) == ("plane-strain", "plane-strain tissue model requested")
    path, _ = equilibrium_path(fabric, circle)
    body, report = build_tissue(circle, fabric, path.model)
    height = fabric.mesh.height_mm
    assert report["beyond_band_mm"] == pytest.approx([2 * height, 2 * height]) and report["ends"] == "traction-free"
    assert report["reach"] == (f"{2 * height:.4g} mm below, {2 * height:.4g} mm above the fabric: the default 2 fabric "
                               f"lengths ({2 * height:.4g} mm) past each end")  # nothing cuts it on a circle
    assert not body.fixed[(body.mesh.row == 0) & (body.mesh.ring > 0), 2].any()
    body, report = build_tissue(ellipse, fabric, equilibrium_path(fabric, ellipse)[0].model)
    asked_mm = replace(ellipse, tissue_beyond_mm=30.0)
    assert build_tissue(asked_mm, fabric, equilibrium_path(fabric, asked_mm)[0].model)[1]["reach"] == (
        "30 mm below, 30 mm above the fabric: 30 mm past each end, as asked")
    assert report["kind"] == "3d" and report["along"] > height / ellipse.grid.axial_size_mm + 4
    held = cf.SoftLeg(cf.Cylinder(230.0), cf.NeoHookeanTissue(20.0), (cf.Bone(0.0, 0.0, 12.0),), tissue_beyond_mm=0)
    body, report = build_tissue(held, fabric, path.model)
    assert report["beyond_band_mm"] == [0.0, 0.0] and body.fixed[body.mesh.row == 0, 2].all()
    from compfem.scene import build_scene, scene_tables

    again = build_scene(scene_tables(fabric, replace(held, tissue_beyond_mm=30.0))).leg
    assert again.tissue_beyond_mm == 30.0 and again.tissue_inputs()["beyond_mm"] == 30.0
    assert "beyond_mm" not in circle.tissue_inputs()  # the default is not written
    with pytest.raises(cf.InputError, match=r"beyond_mm .* must lie in \[0, 1000\] mm"):
        cf.SoftLeg(cf.Cylinder(230.0), cf.NeoHookeanTissue(20.0), tissue_beyond_mm=-1.0)


def test_the_tissue_stops_where_the_scan_ends_or_the_bones_leave_the_skin():
    from compfem.legs import SHIPPED_LEGS, makehuman_bones

    scan = cf.ScannedLeg.from_file(SHIPPED_LEGS / "makehuman_left_leg.ply", fabric_centre_height_mm=240.0)
    leg = cf.SoftLeg(scan, cf.NeoHookeanTissue(20.0), makehuman_bones(scan, 240.0))
    below, above, why = leg.tissue_reach_mm(215.0, 265.0)
    lo, hi = scan.height_range_mm
    assert 0.0 <= below <= 100.0 and 0.0 <= above <= 100.0 and 215.0 - below >= lo and 265.0 + above <= hi
    leg.check_fits([215.0 - below, 265.0 + above])  # the bones fit where the tissue ends
    assert (below < 100.0 or above < 100.0) == bool(why)


def test_a_fabric_on_the_extended_axisymmetric_tissue_presses_it_in_further_and_reads_less():
    """The same fabric and law on tissue free to flow past the band (default) and confined to it: the free tissue
    is indented more and the band mean falls further below the rigid leg's; the band's mean skin radius is the
    fabric's radius, so the band mean is the hoop balance there (the report's local spread brackets it)."""
    fabric = small_fabric()
    law = cf.NeoHookeanTissue(5.0, 0.49)
    res = {}
    for beyond in (None, 0.0):
        leg = cf.SoftLeg(cf.Cylinder(2 * math.pi * SKIN_MM), law, (cf.Bone(0.0, 0.0, BONE_MM),), grid=TissueGrid(48, (4,)),
                         tissue_beyond_mm=beyond)
        res[beyond] = cf.solve(fabric, leg)
    free, held = res[None], res[0.0]
    assert free.report["tissue"]["kind"] == "axisymmetric" and free.report["tissue"]["ends"] == "traction-free"
    assert free.max_indentation_mm > 3 * held.max_indentation_mm
    assert free.mean_pressure_kpa < held.mean_pressure_kpa < held.rigid_leg_pressure_kpa
    lo, hi = free.report["tissue"]["band_local_hoop_balance_kpa"]
    hoop = uniform_state(fabric, 2 * math.pi * free.report["tissue"]["skin_radius_mm"]).pressure_kpa
    assert lo - 1e-9 <= hoop <= hi + 1e-9


def test_bone_cover_is_the_tissue_between_each_bone_and_the_skin():
    """On a circle of radius R a bone of radius r centred d off the axis has R - d - r of tissue over it (exact)."""
    R = 230.0 / (2 * math.pi)
    leg = cf.SoftLeg(cf.Cylinder(230.0), cf.NeoHookeanTissue(20.0), (cf.Bone(0.0, 0.0, 12.0), cf.Bone(0.0, -20.0, 7.0)))
    cover = leg.bone_cover_mm([0.0, 50.0])
    assert cover.shape == (2, 2)
    assert cover == pytest.approx(np.array([[R - 12.0, R - 27.0]] * 2), abs=1e-9)


def test_the_default_reach_stops_where_the_tissue_over_a_bone_thins_to_half_its_thinnest_under_the_fabric():
    """The MakeHuman ankle (z 240 mm): the tibia comes within 1.5 mm of the skin 75 mm below the band; the default
    reach stops at the last 5 mm step where every bone keeps half its thinnest cover under the fabric, and says so;
    a reach asked for is cut only where the bones leave the skin."""
    from compfem.legs import SHIPPED_LEGS, makehuman_bones
    from compfem.legs.soft import REACH_COVER_FRACTION, REACH_STEP_MM

    scan = cf.ScannedLeg.from_file(SHIPPED_LEGS / "makehuman_left_leg.ply", fabric_centre_height_mm=240.0)
    leg = cf.SoftLeg(scan, cf.NeoHookeanTissue(20.0), makehuman_bones(scan, 240.0))
    low, high = 215.0, 265.0
    keep = REACH_COVER_FRACTION * leg.bone_cover_mm(np.linspace(low, high, 11)).min(axis=0)
    below, above, why = leg.tissue_reach_mm(low, high)
    assert 0.0 < below < 2 * (high - low) and above == 2 * (high - low)  # the leg thickens above the ankle
    kept = np.arange(REACH_STEP_MM, below + 1e-9, REACH_STEP_MM)
    assert (leg.bone_cover_mm(low - kept) >= keep).all()  # every step kept keeps the cover
    cut = leg.bone_cover_mm([low - below - REACH_STEP_MM])[0]
    assert (cut < keep).any() and f"past {low - below:.4g} mm the tissue over bone 1 thins" in why
    assert leg.bone_cover_mm([low - below - REACH_STEP_MM])[0][0] < keep[0]  # bone 1, the tibia, as it says
    asked = replace(leg, tissue_beyond_mm=60.0)
    assert asked.tissue_reach_mm(low, high) == (60.0, 60.0, "")  # the bones fit 60 mm down: not cut
