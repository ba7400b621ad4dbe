"""Membrane laws: stress = dW/dC and tangent = dS/dC by finite differences; small-strain limit."""

import numpy as np
import pytest

from compfem.gallery import ThinNeoHookean
from compfem.materials.membrane import Hencky, NeoHookean, SaintVenantKirchhoff

LAWS = [Hencky(0.02, 0.1), Hencky(1.0, 0.45), SaintVenantKirchhoff(0.02, 0.1), NeoHookean(0.02, 0.3), NeoHookean(5.0, 0.0),
        ThinNeoHookean(0.05, 0.3)]


def _voigt(F):
    C = F.T @ F
    return np.array([C[0, 0], C[1, 1], C[0, 1]])


def _fd_stress_tangent(law, Cv, h=1e-6):
    S_fd, D_fd = np.zeros(3), np.zeros((3, 3))
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        factor = 2.0 if k < 2 else 1.0  # c12 stands for both off-diagonal entries
        S_fd[k] = factor * (law.energy(Cv + e) - law.energy(Cv - e)) / (2 * h)
        D_fd[:, k] = factor * (law.stress(Cv + e) - law.stress(Cv - e)) / (2 * h)
    return S_fd, D_fd


@pytest.mark.parametrize("law", LAWS, ids=lambda l: f"{l.name}-E{l.E_mpa}-nu{l.nu}")
@pytest.mark.parametrize("amplitude", [0.3, 0.05, 1e-3])
def test_stress_and_tangent_match_finite_differences(law, amplitude, rng):
    for _ in range(3):
        F = np.eye(2) + amplitude * rng.standard_normal((2, 2))
        Cv = _voigt(F)
        S, D = law.stress_and_tangent(Cv)
        S_fd, D_fd = _fd_stress_tangent(law, Cv, h=1e-5)
        assert np.allclose(S, S_fd, rtol=1e-5, atol=1e-7 * law.plane_stress_modulus * amplitude)
        assert np.allclose(D, D_fd, rtol=1e-5, atol=1e-5 * law.plane_stress_modulus)
        assert np.allclose(D, D.T)


@pytest.mark.parametrize("law", LAWS, ids=lambda l: l.name)
def test_small_strain_limit_is_plane_stress_elasticity(law):
    _, D = law.stress_and_tangent(np.array([1.0, 1.0, 0.0]))
    K, nu = law.plane_stress_modulus, law.nu
    expected = K * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])
    assert np.allclose(D, expected, rtol=1e-9, atol=1e-12)


def test_hencky_hoop_force_closed_form():
    law = Hencky(0.02, 0.1)
    lam = np.array([1.2, 1.5, np.e, 4.0])
    N, _ = law.hoop_tension(lam, 1.0)
    assert np.allclose(N, law.plane_stress_modulus * np.log(lam) / lam, rtol=1e-12)
    # the hoop force peaks at lambda = e and falls beyond
    assert N[2] > N[1] and N[2] > N[3]


def test_neo_hookean_thickness_is_plane_stress():
    law = NeoHookean(1.0, 0.3)
    J = np.array([0.8, 1.0, 1.7])
    l3 = law.thickness_stretch(None, J)
    mu, lam = law._lame
    assert np.allclose(mu * (l3**2 - 1) + lam * np.log(J * l3), 0.0, atol=1e-13)


def test_impossible_constants_rejected():
    from compfem.errors import InputError

    for E, nu in [(-1.0, 0.1), (0.0, 0.1), (float("nan"), 0.1), (0.02, 0.5), (0.02, -0.1)]:
        with pytest.raises(InputError, match="E|nu"):
            Hencky(E, nu)
