"""The soft leg (issue 18): tissue law and contact tangents by finite differences, the thick-walled
cylinder (Lame, the incompressible limit, the large-strain radial solution), the fabric on a soft
annulus against the hoop balance on the deformed skin, the stiff limit, scene files and bad input."""

import json
import math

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
from compfem.tissue import TissueBody, TissueGrid, TissueMesh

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
                     grid=TissueGrid(48, (4,)))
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
    assert out["tissue_model"]["kind"] == "plane-strain"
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
                     model="3d", grid=TissueGrid(24, (2,), 8.0))
    res = cf.solve(fabric, leg)
    assert res.report["tissue"]["kind"] == "3d" and res.max_indentation_mm > 0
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
