"""Perimeter sweeps: continued points equal independent solves, cost less, and cross P0 cleanly."""

import json

import numpy as np
import pytest

import compfem as cf
from compfem import gallery
from compfem.cli import main
from compfem.hoop import polygon_pressure_kpa
from compfem.sweep import hoop_tangent_n_per_mm, parse_perimeters, sweep

# ring courses (no helix): the discretised tube's uniform state is then exact (laplace.polygon_pressure_kpa)
SMALL = gallery.long_ring_tube().zone


@pytest.fixture(scope="module")
def fabric():
    return cf.Fabric(SMALL)


def test_continued_points_match_independent_solves_and_cost_less(fabric):
    perimeters = [70.0, 75.0, 80.0]
    sw = sweep(fabric, perimeters, progress=False)
    for row, res in zip(sw.rows, sw.results):
        single = cf.solve(fabric, cf.Cylinder(row["perimeter_mm"]))
        assert row["converged"] and row["contact"]
        assert row["mean_pressure_kpa"] == pytest.approx(single.mean_pressure_kpa, rel=1e-6)
        assert row["mean_pressure_kpa"] == pytest.approx(polygon_pressure_kpa(fabric, row["perimeter_mm"]), rel=1e-7)
        if res.report["continued"]:
            assert res.report["newton_iterations"] < single.report["newton_iterations"]
    assert [r.report["continued"] for r in sw.results] == [False, True, True]


def test_sweep_crosses_the_relaxed_perimeter_both_ways(fabric):
    sw = sweep(fabric, [66.0, 58.0, 50.0, 62.0, 66.0], progress=False)
    p = [r["mean_pressure_kpa"] for r in sw.rows]
    assert [r["contact"] for r in sw.rows] == [True, False, False, True, True]
    assert p[1] == 0.0 and p[2] == 0.0
    assert sw.results[1].report["preconditioner_setups"] == 0 and sw.results[2].report["preconditioner_setups"] == 0
    assert p[4] == pytest.approx(p[0], rel=1e-6)  # back at 66 mm, from a different history
    assert sw.results[3].report["continued"] is False  # restarted from rest after the gap


def test_decreasing_sweep_matches_closed_form(fabric):
    sw = sweep(fabric, parse_perimeters("80:70:-5"), progress=False)
    for row in sw.rows:
        assert row["mean_pressure_kpa"] == pytest.approx(polygon_pressure_kpa(fabric, row["perimeter_mm"]), rel=1e-7)
        assert row["uniform_state_stable"] is True and row["hoop_tangent_n_per_mm"] > 0


def test_parse_perimeters():
    assert parse_perimeters("200:220:10") == [200.0, 210.0, 220.0]
    assert parse_perimeters("220, 230,240") == [220.0, 230.0, 240.0]
    assert parse_perimeters("140,150:170:10") == [140.0, 150.0, 160.0, 170.0]
    for bad in ("200:300", "200:300:0", "300:200:5", "abc", "", "-5,200", "nan", "200:inf:5"):
        with pytest.raises(cf.InputError):
            parse_perimeters(bad)


def test_past_the_yarn_data_fails_before_solving_unless_extrapolated(fabric):
    with pytest.raises(cf.YarnStrainOutOfRange, match="data"):
        sweep(fabric, [80.0, 200.0], progress=False)


def test_cli_sweep_outputs(tmp_path, capsys):
    csv, png = tmp_path / "s.csv", tmp_path / "s.png"
    argv = ["sweep", "--P0", "60", "--course-density", "1", "--length", "12", "--perimeters", "55,70:80:10",
            "--json", "--quiet", "--csv", str(csv), "--plot", str(png)]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    rows = out["results"]
    assert [r["perimeter_mm"] for r in rows] == [55.0, 70.0, 80.0]
    for key in ("perimeter_mm", "mean_pressure_kpa", "std_pressure_kpa", "laplace_pressure_kpa", "contact",
                "converged"):
        assert all(key in r for r in rows)
    assert rows[0]["contact"] is False and rows[0]["mean_pressure_kpa"] == 0.0
    assert csv.read_text().count("\n") == 4
    import matplotlib.image as mpimg

    img = mpimg.imread(png)
    assert img.shape[1] > 600 and len(np.unique((img[..., :3] * 255).astype(int).reshape(-1, 3), axis=0)) > 20
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv", "s.png"]


@pytest.mark.parametrize("perimeters, needle", [("200:100:5", "step"), ("-3", "perimeter"), ("x", "perimeters")])
def test_cli_sweep_bad_perimeters(perimeters, needle, tmp_path, capsys):
    csv = tmp_path / "s.csv"
    assert main(["sweep", "--zone", "ankle", "--perimeters", perimeters, "--csv", str(csv)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err
    assert not csv.exists()


def test_inertia_flags_the_unstable_points_of_a_softening_yarn():
    """Where the yarn softens the hoop tangent is negative: the FE tangent then has negative
    eigenvalues (the tube can localise round the frictionless leg); elsewhere it has none."""
    soft = cf.YarnCurve([0, 0.1, 0.2, 0.35, 0.5, 0.7, 1.5], [0, 0.04, 0.06, 0.045, 0.04, 0.06, 0.2], source="softening")
    fabric = cf.Fabric(SMALL, yarn=soft)
    sw = sweep(fabric, [66.0, 78.0, 102.0], progress=False, inertia=True)
    assert [r["uniform_state_stable"] for r in sw.rows] == [True, False, True]
    assert sw.rows[0]["negative_eigenvalues"] == 0 and sw.rows[2]["negative_eigenvalues"] == 0
    assert sw.rows[1]["negative_eigenvalues"] > 0
    for row in sw.rows:
        assert row["mean_pressure_kpa"] == pytest.approx(polygon_pressure_kpa(fabric, row["perimeter_mm"]), rel=1e-5)


def test_arclength_in_leg_perimeter_follows_the_exact_path_and_stops_at_the_softening_bifurcation(fabric):
    from compfem.sweep import arclength_sweep

    path = arclength_sweep(fabric, 64.0, 100.0, progress=False)
    assert path.stopped == "end perimeter reached" and path.perimeter_mm[-1] >= 100.0 and not path.events
    for P, p, gap in zip(path.perimeter_mm, path.mean_pressure_kpa, path.gap_error_mm):
        lam = P / 60.0
        log_slope = lam * hoop_tangent_n_per_mm(fabric, P) / cf.uniform_state(fabric, P).hoop_tension_n_per_mm
        allowed = 2 * (abs(log_slope) + 1) * max(gap, 1e-9) / (P / (2 * np.pi)) + 1e-7
        assert abs(p / polygon_pressure_kpa(fabric, P) - 1) <= allowed
    soft = cf.YarnCurve([0, 0.1, 0.2, 0.35, 0.5, 0.7, 1.5], [0, 0.04, 0.06, 0.045, 0.04, 0.06, 0.2], source="softening")
    path = arclength_sweep(cf.Fabric(SMALL, yarn=soft), 64.0, 100.0, progress=False)
    event = path.events[-1]
    assert event["kind"] == "bifurcation" and event["negative_eigenvalues"] > 0
    assert 70.0 < event["perimeter_mm"] < 89.0  # the hoop tangent is negative from about 74 mm
    assert path.stopped.startswith("bifurcation at leg perimeter")


def _plotted_figure(monkeypatch, draw):
    """The matplotlib figure `draw()` saves (kept from pyplot's close)."""
    import matplotlib.pyplot as plt

    kept = []
    monkeypatch.setattr(plt, "close", lambda fig=None: kept.append(fig))
    draw()
    return kept[-1]


def test_the_papers_points_are_on_a_sweep_plot_only_when_asked(tmp_path, monkeypatch, capsys):
    """A designer's sweep of the paper's ankle (its own preset) carries no marker of the paper's FE points
    unless --paper (paper=True) asks for them; --paper needs --plot and a paper zone (one line, exit 2)."""
    sw = cf.sweep(cf.Fabric.paper("ankle"), [230.0, 240.0])

    def paper_marks(fig):  # the lines drawn on the axes (not the legend's handles)
        return [a for ax in fig.axes for a in ax.lines if a.get_label().startswith("paper")]

    assert paper_marks(_plotted_figure(monkeypatch, lambda: sw.plot(tmp_path / "a.png"))) == []
    [marks] = paper_marks(_plotted_figure(monkeypatch, lambda: sw.plot(tmp_path / "b.png", paper=True)))
    assert marks.get_marker() == "s" and len(marks.get_xdata()) == 3  # Table 3: 220, 230, 240 mm
    monkeypatch.undo()
    assert main(["sweep", "--zone", "ankle", "--perimeters", "230", "--paper"]) == 2
    assert capsys.readouterr().err.count("\n") == 1
    png = tmp_path / "c.png"
    assert main(["sweep", "--P0", "60", "--course-density", "1", "--length", "12", "--perimeters", "70",
                 "--plot", str(png), "--paper", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "paper" in err and not png.exists()
