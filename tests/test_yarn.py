"""Inlay yarn curve: PCHIP law, slack in compression, data range, CSV validation."""

import numpy as np
import pytest

from compfem.errors import InputError, YarnStrainOutOfRange
from compfem.materials.yarn import YarnCurve, default_yarn_curve


def test_default_curve_passes_through_zero_and_is_monotone():
    c = default_yarn_curve()
    eps = np.linspace(0, c.max_strain, 400)
    F, dF = c.force_and_stiffness(eps)
    assert F[0] == 0.0
    assert np.all(np.diff(F) >= 0)
    assert np.all(dF >= 0)


def test_slack_in_compression():
    c = default_yarn_curve()
    F, dF = c.force_and_stiffness(np.array([-0.5, -1e-9]))
    assert np.all(F == 0) and np.all(dF == 0)


def test_stiffness_and_work_match_finite_differences():
    c = default_yarn_curve()
    eps = np.linspace(0.05, 1.0, 11)
    h = 1e-7
    F, dF = c.force_and_stiffness(eps)
    Fp, _ = c.force_and_stiffness(eps + h)
    Fm, _ = c.force_and_stiffness(eps - h)
    assert np.allclose(dF, (Fp - Fm) / (2 * h), rtol=1e-5)
    assert np.allclose(F, (c.work(eps + h) - c.work(eps - h)) / (2 * h), rtol=1e-6)


def test_beyond_data_raises_with_range_unless_extrapolated():
    c = default_yarn_curve()
    with pytest.raises(YarnStrainOutOfRange, match=r"strain 1\.5.*\[0, 1\.092\]"):
        c(np.array([1.5]))
    F, dF = c.force_and_stiffness(np.array([c.max_strain + 0.1]), extrapolate="linear")
    end_F, end_dF = c.force_and_stiffness(np.array([c.max_strain]))
    assert np.isclose(dF[0], end_dF[0]) and np.isclose(F[0], end_F[0] + 0.1 * end_dF[0])


@pytest.mark.parametrize(
    "text, message",
    [
        ("strain,force_n\n0.1,0.01\n0.05,0.02\n", "line 3: strains must increase"),
        ("strain,force_n\n0.1,-0.01\n", "line 2: strain and force_n must be finite and >= 0"),
        ("strain,force_n\n0.1,abc\n", "line 2: expected two numbers"),
        ("strain,force_n\n0.1,nan\n", "line 2: strain and force_n must be finite"),
        ("epsilon,F\n0.1,0.01\n", "line 1: header must be 'strain,force_n'"),
        ("# only comments\n", "no data rows"),
        ("strain,force_n\n0.1,0.2,0.3\n", "line 2: expected two numbers"),
    ],
)
def test_csv_errors_name_file_and_line(tmp_path, text, message):
    p = tmp_path / "curve.csv"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        YarnCurve.from_csv(p)
    assert str(p) in str(info.value) and message in str(info.value)


def test_csv_roundtrip(tmp_path):
    p = tmp_path / "curve.csv"
    p.write_text("# test\nstrain,force_n\n0.5,0.05\n1.0,0.12\n")
    c = YarnCurve.from_csv(p)
    assert np.isclose(c(np.array([0.5]))[0], 0.05) and c.max_strain == 1.0
