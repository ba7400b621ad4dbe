"""Bad input through the Python API: InputError naming the input and its allowed range."""

import math

import pytest

import compfem as cf


@pytest.mark.parametrize(
    "build, needle",
    [
        (lambda: cf.Cylinder(-5.0), "perimeter"),
        (lambda: cf.Cylinder(math.nan), "perimeter"),
        (lambda: cf.Zone(-148.0, 1.467), "P0"),
        (lambda: cf.Zone(148.0, 0.0), "Cd"),
        (lambda: cf.Zone(148.0, 1.467, helices=1.5), "helices"),
        (lambda: cf.Zone(148.0, 0.01), "too coarse"),
        (lambda: cf.Zone(148.0, 1.467, thickness_mm=math.inf), "thickness"),
        (lambda: cf.Fabric.paper("knee"), "zone"),
        (lambda: cf.Fabric.paper("ankle", refine=0), "refine"),
        (lambda: cf.Fabric.paper("ankle", yarn_ends="glued"), "yarn_ends"),
        (lambda: cf.membrane_law("rubber"), "shell law"),
        (lambda: cf.YarnCurve([0.1, 0.05], [0.01, 0.02]), "increase"),
        (lambda: cf.YarnCurve([0.0, 0.1], [0.01, 0.02]), "zero strain"),
    ],
)
def test_bad_input_raises_input_error(build, needle):
    with pytest.raises(cf.InputError, match=needle):
        build()


def test_input_error_is_a_value_error():
    assert issubclass(cf.InputError, ValueError)


def test_solver_options_validated():
    with pytest.raises(cf.InputError, match="contact_surface"):
        cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0), contact_surface="outside")
