"""Where the pressure is read (issue 31 items 3, 4, 10): the band clear of the cut edges on a short tube, in
whole turns of the helix; a sensor's window on the leg, averaged exactly; the sector's taper criterion over
the helix's rise per turn; what a taper's hoop-balance reference is (the slide's: tests/test_explicit.py)."""

import math

import numpy as np
import pytest

import compfem as cf
from compfem import gallery
from compfem.errors import InputError
from compfem.legs.base import SCREW_TAPER_TOLERANCE
from compfem.observables import render_text
from compfem.reduction import leg_screw_breaker

ANKLE = {"initial_perimeter_mm": 148.0, "course_density_per_mm": 1.467, "name": "ankle"}


def text(res):
    """The CLI text of a result."""
    return render_text(res, res.summary())


# -- item 3: short tubes ---------------------------------------------------------------------------

def test_a_short_tube_reads_its_band_clear_of_the_cut_edges_and_says_so():
    fabric = cf.Fabric(cf.Zone(length_mm=10.0, **ANKLE))
    res = cf.solve(fabric, cf.Cylinder(230.0))
    mesh, c = fabric.mesh, 1 / 1.467
    uniform = res.laplace_pressure_kpa
    # the cut edges are out: every band node reads the uniform state (on main: 0.157 to 4.24 kPa)
    assert res.band_min_pressure_kpa == pytest.approx(uniform, rel=2e-4)
    assert res.band_max_pressure_kpa == pytest.approx(uniform, rel=2e-4)
    assert res.std_pressure_kpa < 1e-4 * uniform
    # the edge zone: one helix rise per turn (2 courses) plus two courses; the band what is left of the rows
    assert mesh.edge_zone_mm == pytest.approx(4 * c, rel=1e-12)
    assert res.band_length_mm == pytest.approx(fabric.zone.rows * c - 2 * 4 * c, rel=1e-12)
    # no band node lies within the edge zone of a cut edge (the helical rows' heights)
    Zh = mesh.helical_heights_mm[res.band_mask]
    assert Zh.min() >= mesh.edge_zone_mm - 1e-9 and Zh.max() <= fabric.zone.rows * c - mesh.edge_zone_mm + 1e-9
    summary = res.summary()
    assert summary["band_length_mm"] == res.band_length_mm and summary["band_edge_zone_mm"] == mesh.edge_zone_mm
    assert any("only 10 mm long" in w and f"{res.band_length_mm:.3g} mm" in w for w in summary["warnings"])
    assert f"over the central {res.band_length_mm:.3g} mm band, shortened from 30 mm" in text(res)


def test_a_tube_of_normal_length_keeps_the_papers_band_and_a_tiny_one_is_warned_of_its_edges():
    res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0))
    assert res.band_length_mm == 30.0 and not any("mm long:" in w for w in res.warnings)
    assert "over the central 30 mm band)" in text(res)
    tiny = cf.solve(cf.Fabric(cf.Zone(length_mm=5.0, **ANKLE)), cf.Cylinder(230.0))
    mesh = tiny.fabric.mesh
    assert not mesh.band_clear_of_edges() and tiny.band_length_mm == pytest.approx(2 / 1.467, rel=1e-12)
    assert any("no band is clear of the cut edges" in w for w in tiny.warnings)
    assert "the cut edges' 2.73 mm zones reach into it" in text(tiny)


# -- item 10 (c): the band in whole turns of the helix -------------------------------------------------

def test_the_band_mean_on_an_ellipse_does_not_depend_on_where_the_band_cuts_the_helix():
    # a coarse knit (2 mm courses) on a 1.5 ellipse: the pressure varies round the leg by its curvature
    fabric = cf.Fabric(cf.Zone(100.0, 0.5, length_mm=44.0), yarn=cf.YarnCurve.linear(0.05, max_strain=2.0))
    res = cf.solve(fabric, cf.EllipticCylinder(140.0, 1.5))
    mesh = fabric.mesh
    exact = res.laplace_pressure_kpa  # 2 pi N / C: the mean of N kappa round any convex section
    force = res.contact_pressure_kpa * res.nodal_area_mm2
    means = []
    for length in (30.0, 27.0, 23.0, 19.0, 12.0):  # whole turns of the helical rows, whatever the length
        w = res.weights_in_band(mesh.band_nodes(length))
        means.append(np.sum(w * force) / np.sum(w * res.nodal_area_mm2))
    # bands cut by planes of Z on main: -1.58 % to +0.58 % of 2 pi N / C as the length goes from 27 to 12 mm;
    # in whole turns within 1.7e-4 of one another, all 0.15 % below it (this knit's 2 mm cells are chords of
    # the ellipse; the paper ankle's: 0.002 %)
    assert np.ptp(means) < 2.5e-4 * exact
    assert np.all(np.abs(np.array(means) / exact - 1) < 2e-3)


# -- item 4: a sensor's window on the leg ------------------------------------------------------------

def _uniform_ankle(refine):
    return cf.solve(cf.Fabric(cf.Zone(**ANKLE), refine=refine), cf.Cylinder(230.0))


@pytest.mark.parametrize("refine", [1, 2, pytest.param(4, marks=pytest.mark.slow)])
def test_a_window_on_the_uniform_cylinder_reads_the_hoop_balance_at_any_size_and_refinement(refine):
    res = _uniform_ankle(refine)
    band = res.band_mask
    for window in ((5.0, 5.0), (5.0, 5.112), (10.0, 10.0)):  # 7.33, 7.50 and 14.7 courses high on the leg
        p = res.local_pressure_kpa(window)[band]
        # on main at refine 4, 5 x 5 mm: 2.105 to 2.378 kPa (the courses a box placed there happens to hold)
        assert np.all(np.abs(p / 2.2010 - 1) < 1e-3), (window, p.min(), p.max())


def test_the_window_is_in_mm_of_skin_on_the_deformed_fabric():
    res = _uniform_ankle(1)
    mesh = res.fabric.mesh
    hoop, axial = res.stretch_on_leg
    assert np.median(hoop[res.band_mask]) == pytest.approx(230.0 / 148.0 * 1.0, rel=2e-2)  # the skin's girth / P0
    # a pressure on one meridian only: one column of nodes carries force P x its area
    column = (mesh.node_columns % mesh.columns) == 0
    P = 3.0
    res.contact_pressure_kpa = np.where(column, P, 0.0)
    res.__dict__.pop("local_pressure", None)
    node = np.flatnonzero(column & res.band_mask)[5]
    cell_on_leg = res.nodal_area_mm2[node] / (mesh.node_height_mm[node] * axial[node])  # its width on the skin
    for width in (3.0, 5.0, 8.0):  # windows wider than a cell round the leg: all of the column's force inside
        reading = res.local_pressure_kpa((width, 5.0))[node]
        # the window's force over its area on the skin: P x the column's width / the window's width (on main,
        # the window in knitted mm: 1.55 x this)
        assert reading == pytest.approx(P * cell_on_leg / width, rel=2e-3)
    assert res.cell_window_on_leg_mm[0] == pytest.approx(mesh.element_width_mm * np.mean(hoop[res.band_mask]))


@pytest.mark.parametrize("window", [(0.0, 5.0), (5.0, -1.0), (5.0, float("nan")), (5.0,), "5x5"])
def test_a_bad_window_is_named(window):
    res = cf.solve(cf.Fabric(gallery.small_tube().zone), cf.Cylinder(56.0))
    with pytest.raises(InputError, match="window_mm"):
        res.local_pressure_kpa(window)


# -- item 10 (a), (b): a taper ------------------------------------------------------------------------

def _taper(change_per_turn):
    """A linear profile whose radius changes by change_per_turn of itself over the ankle's rise per turn."""
    mesh = cf.Fabric.paper("ankle").mesh
    slope = change_per_turn * (230.0 / (2 * math.pi)) / mesh.rise_per_turn_mm  # dr/dz
    half = math.pi * slope * 100.0  # half the girth change over 100 mm
    return cf.LegProfile((100.0, 200.0), (230.0 - half, 230.0 + half), fabric_centre_height_mm=150.0)


def test_the_sector_is_judged_on_a_taper_over_the_helix_rise_per_turn_not_one_columns_pitch():
    fabric = cf.Fabric.paper("ankle")
    mesh = fabric.mesh
    assert mesh.rise_per_turn_mm == pytest.approx(2 / 1.467, rel=1e-12)  # 1.36 mm, against 0.0063 per column
    low = 150.0 - 0.5 * mesh.height_mm
    assert leg_screw_breaker(_taper(0.8 * SCREW_TAPER_TOLERANCE), mesh, low) is None
    reason = leg_screw_breaker(_taper(1.5 * SCREW_TAPER_TOLERANCE), mesh, low)
    # on main this taper passed: over one column's pitch its radius changes by 7e-5 of itself
    assert reason is not None and "rise per turn (1.36 mm)" in reason and "0.015 of itself" in reason


def test_a_tapers_reference_is_the_hoop_balance_at_the_centre_girth_not_exact():
    fabric = cf.Fabric.paper("ankle")
    mild = cf.solve(fabric, cf.LegProfile((100.0, 200.0), (215.0, 245.0), fabric_centre_height_mm=150.0)).summary()
    assert mild["laplace_reference_applies"] is True
    note = mild["laplace_reference_note"]
    assert "centre girth 230 mm" in note and "not exact" in note and not note.startswith("exact")
    assert "225.5 to 234.5 mm" in note  # the girth over the 30 mm band
    steep = cf.solve(fabric, cf.LegProfile((100.0, 200.0), (200.0, 260.0), fabric_centre_height_mm=150.0)).summary()
    assert steep["laplace_reference_applies"] is False and "tapers 5.45 deg" in steep["laplace_reference_note"]
    cylinder = cf.solve(fabric, cf.Cylinder(230.0)).summary()
    assert cylinder["laplace_reference_note"].startswith("exact hoop balance")
