"""The registry of observables: a user's own observable appears in the summary, --json, the CLI text, the
sweep rows and the batch columns; the built-in ones give the names they declare for each kind of scene;
bad registrations are one InputError naming what is wrong."""

import json

import pytest

import compfem as cf
from compfem import gallery, observables
from compfem.cli import main
from compfem.errors import InputError


def max_over_min(res):
    """The band's largest local pressure over its smallest (1 on a round leg; None where a node lifts off)."""
    low = res.band_min_pressure_kpa
    return {"pressure_max_over_min": res.band_max_pressure_kpa / low if low > 0 else None}


# module level, so that a batch's worker threads (and pickles by reference) find it
RATIO = cf.Observable("pressure_max_over_min", max_over_min, ("pressure_max_over_min",),
                      applies=lambda kind: not kind.stocking,
                      text=lambda res, s: [f"max / min round the leg {s['pressure_max_over_min']:.3f}"])


@pytest.fixture
def ratio():
    cf.register_observable(RATIO)
    yield RATIO
    cf.unregister_observable(RATIO.name)


@pytest.fixture(scope="module")
def ankle():
    return cf.solve(cf.Fabric.paper("ankle"), cf.EllipticCylinder(230.0, 1.2))


def test_a_custom_observable_is_in_the_summary_the_json_and_the_text(ratio, ankle, capsys):
    summary = ankle.summary()
    assert list(summary)[-1] == "pressure_max_over_min"
    assert summary["pressure_max_over_min"] == ankle.band_max_pressure_kpa / ankle.band_min_pressure_kpa > 1.0
    assert main(["solve", "--zone", "ankle", "--perimeter", "230", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["pressure_max_over_min"] == pytest.approx(1.0, abs=1e-6)  # a round leg: the same all round
    assert main(["solve", "--zone", "ankle", "--perimeter", "230"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "max / min round the leg 1.000"
    assert main(["solve", "--zone", "ankle", "--perimeter", "140"]) == 0  # no contact: only the scene's lines
    assert "max / min" not in capsys.readouterr().out


def test_without_registration_nothing_changes(ankle):
    assert "pressure_max_over_min" not in ankle.summary()
    assert list(ankle.summary())[-1] == "n_dofs"


def test_a_custom_observable_is_a_sweep_column(ratio):
    sw = cf.sweep(cf.Fabric.paper("ankle"), [140.0, 230.0], progress=False)
    assert list(sw.rows[1])[-2:] == ["warnings", "pressure_max_over_min"]
    assert sw.rows[0]["pressure_max_over_min"] is None and sw.rows[1]["pressure_max_over_min"] == pytest.approx(1.0, abs=1e-6)
    assert sw.to_csv().splitlines()[0].endswith(",warnings,pressure_max_over_min")


def test_a_custom_observable_is_a_batch_column_and_none_in_failed_rows(ratio, ankle):
    pd = pytest.importorskip("pandas")
    distributed = pytest.importorskip("distributed")
    # worker threads in this process: they see this module's observable (worker processes get the client's
    # observables with each task and import their module, which must then be importable there)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None,
                                  silence_logs=50) as cluster, distributed.Client(cluster) as client:
        scenes = [cf.Scene(cf.Fabric.paper("ankle"), cf.EllipticCylinder(230.0, 1.2)),
                  cf.Scene(cf.Fabric.paper("calf"), cf.Cylinder(480.0))]  # past the yarn's data: input_error
        table = cf.batch(scenes, client, progress=False)
    columns = list(table.columns)
    assert columns[columns.index("warnings") + 1:] == ["pressure_max_over_min", "status", "error", "wall_time_s", "worker"]
    assert list(table["status"]) == ["ok", "input_error"]
    assert table.loc[0, "pressure_max_over_min"] == pytest.approx(max_over_min(ankle)["pressure_max_over_min"], rel=1e-6)
    assert pd.isna(table.loc[1, "pressure_max_over_min"])


def test_batch_columns_are_known_before_any_solve(ratio):
    from compfem.batch import output_columns

    cylinder = cf.Scene(cf.Fabric.paper("ankle"), cf.Cylinder(230.0))
    stocking = cf.Scene(gallery.paper_stocking(), gallery.paper_size_leg())
    points = [f"{p}.{c}" for p in ("B", "C") for c in ("height_mm", "girth_mm", "pressure_kpa", "pressure_mmhg",
                                                        "ratio_to_B")]  # B and C found on the leg's girth
    assert output_columns([stocking]) == ["mean_pressure_kpa", "std_pressure_kpa", "mean_pressure_mmhg", *points,
                                          "class_at_B.fr", "class_at_B.ral", "class_at_B.uk", "graduation.fr",
                                          "graduation.ral", "graduation.uk",
                                          "laplace_pressure_kpa", "band_min_pressure_kpa", "band_max_pressure_kpa",
                                          "max_yarn_strain", "probe_reading_kpa", "contact", "extrapolated", "model",
                                          "n_dofs", "newton_iterations", "warnings"]  # the ratio skips stockings
    both = output_columns([stocking, cylinder])
    assert both[-1] == "pressure_max_over_min"
    assert both[3:6] == ["compression_class.fr", "compression_class.ral", "compression_class.uk"]


def test_the_decorator_registers_and_the_text_is_optional(ankle):
    @cf.observable(names=("band_mean_over_laplace",))
    def band_mean_over_laplace(res):
        return {"band_mean_over_laplace": res.mean_pressure_kpa / res.laplace_pressure_kpa}

    try:
        assert ankle.summary()["band_mean_over_laplace"] == pytest.approx(1.0, rel=2e-3)
        assert observables.render_text(ankle, ankle.summary()).count("\n") == 6  # no line of its own
    finally:
        cf.unregister_observable("band_mean_over_laplace")


@pytest.mark.parametrize("make", ["cylinder", "stocking"])
def test_every_built_in_observable_gives_the_names_it_declares(make):
    res = (cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0)) if make == "cylinder"
           else cf.solve(gallery.paper_stocking(), gallery.paper_size_leg()))
    kind = observables.scene_kind(res)
    assert kind.stocking == (make == "stocking") and not (kind.soft or kind.probe or kind.explicit)
    for obs in observables.BUILT_IN:
        if obs.applies(kind):
            assert list(obs.evaluate(res)) == obs.names_for(kind), obs.name
        else:
            assert obs.names_for(kind) == []
    assert set(observables.LAYOUT["summary"]) >= set(res.summary(include=("explicit", "rigid_leg")))


def test_bad_registrations_and_requests_are_one_input_error(ankle):
    with pytest.raises(InputError, match="'band' is registered already"):
        cf.register_observable(cf.Observable("band", max_over_min, ("x",)))
    with pytest.raises(InputError, match="name 'mean_pressure_kpa' is given by observable 'band'"):
        cf.register_observable(cf.Observable("mine", max_over_min, ("mean_pressure_kpa",)))
    with pytest.raises(InputError, match="must be a Python identifier"):
        cf.register_observable(cf.Observable("max/min", max_over_min, ("x",)))
    with pytest.raises(InputError, match="tables are batch, sweep, got 'plot'"):
        cf.register_observable(cf.Observable("mine", max_over_min, ("x",), tables={"plot": ("x",)}))
    with pytest.raises(InputError, match="takes an Observable"):
        cf.register_observable(max_over_min)
    with pytest.raises(InputError, match="no observable 'mine'"):
        cf.unregister_observable("mine")
    with pytest.raises(InputError, match="'band' is not an observable given on request"):
        ankle.summary(include=("band",))
    clash = cf.Observable("clash", lambda res: {"contact": 1}, lambda kind: ("contact",))  # names known only per kind
    cf.register_observable(clash)
    try:
        with pytest.raises(InputError, match="'status' and 'clash' both give 'contact'"):
            ankle.summary()
    finally:
        cf.unregister_observable("clash")


def test_an_observable_that_gives_a_name_it_did_not_declare_is_refused():
    """Its batch column would be laid out empty and the value land in no column: an InputError naming both."""
    name = "undeclared_ratio"
    cf.register_observable(cf.Observable(name=name, names=("declared_ratio",), evaluate=lambda res: {name: 1.0}))
    try:
        res = cf.solve(cf.Fabric(cf.Zone(60.0, 1.0, length_mm=20.0, name="small")), cf.Cylinder(70.0))
        with pytest.raises(cf.InputError, match="'undeclared_ratio', which is not among the names it declares"):
            res.summary()
    finally:
        cf.unregister_observable(name)
