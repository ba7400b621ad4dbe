"""Bad input through the Python API: InputError naming the input and its allowed range."""

import math

import pytest

import compfem as cf
from compfem import gallery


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


@pytest.mark.parametrize("options, needle", [
    ({"contact_surface": "outside"}, "contact_surface"), ({"model": "half"}, "model must be one of"),
    ({"extrapolate": "cubic"}, "extrapolate"), ({"rtol": -1.0}, "rtol"), ({"gap_rtol": "1e-6"}, "gap_rtol"),
    ({"max_newton": 2.5}, "max_newton"), ({"max_al_updates": True}, "max_al_updates"), ({"bogus": 1}, "bogus"),
])
def test_solver_options_validated(options, needle):
    """Every kind of solver option is checked before any work, with a message naming it."""
    with pytest.raises(cf.InputError, match=needle):
        cf.solve(gallery.small_tube(), cf.Cylinder(56.0), **options)


def test_numbers_given_as_strings_or_bools_are_refused():
    for build, needle in ((lambda: cf.Cylinder("240"), "perimeter"), (lambda: cf.Zone(148.0, True), "Cd"),
                          (lambda: cf.Hencky("0.03"), "E"), (lambda: cf.Zone(148.0, 1.467, helices=2.0 + 1e-9), "helices")):
        with pytest.raises(cf.InputError, match=needle):
            build()


def test_a_law_with_another_thickness_than_its_zone_is_refused():
    zone = cf.Zone(160.0, 1.3, thickness_mm=1.0)
    with pytest.raises(cf.InputError, match="thickness"):
        cf.Fabric(zone, shell=cf.Hencky(0.03, 0.2, thickness_mm=1.2))
    assert cf.Fabric(zone, shell=cf.Hencky(0.03, 0.2)).shell.thickness_mm == 1.0
    assert cf.Fabric(zone, shell=cf.Hencky(0.03, 0.2, thickness_mm=1.0)).shell.thickness_mm == 1.0
