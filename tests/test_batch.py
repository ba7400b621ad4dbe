"""Batches on Dask: plans (TOML product and zip, CSV) and their bad input, rows that carry a scene's own
failure, streaming and resume, a real LocalCluster on loopback that loses a worker in the middle of a
task and still returns every row equal to a serial run, and an unreachable scheduler (the install hint
without dask is in test_cli)."""

import contextlib
import importlib
import io
import os
import signal
import textwrap
import threading
import time

import pytest

pd = pytest.importorskip("pandas", reason="compfem batch needs the distributed extra: pip install 'compfem[distributed]'")
pytest.importorskip("distributed", reason="compfem batch needs the distributed extra: pip install 'compfem[distributed]'")

import compfem as cf  # noqa: E402 - after the skips: this module needs pandas and dask
from compfem.batch import Plan, connect, read_table  # noqa: E402
from compfem.cli import main  # noqa: E402

PLAN = """
mode = "{mode}"
[base.zone]
preset = "ankle"
[base.leg]
perimeter_mm = 230
[vary]
"leg.perimeter_mm" = [{perimeters}]
"zone.course_density_per_mm" = [{densities}]
"""


def write_plan(tmp_path, mode="product", perimeters="220, 230, 240", densities="1.2, 1.467", name="plan.toml"):
    path = tmp_path / name
    path.write_text(PLAN.format(mode=mode, perimeters=perimeters, densities=densities))
    return path


def test_a_plan_is_the_product_or_the_zip_of_its_lists_and_a_csv_plan_its_rows(tmp_path):
    product = Plan.read(write_plan(tmp_path))
    assert [c.inputs for c in product.cases()][:2] == [
        {"leg.perimeter_mm": 220, "zone.course_density_per_mm": 1.2},
        {"leg.perimeter_mm": 220, "zone.course_density_per_mm": 1.467}]
    assert len(product.cases()) == 6
    zipped = Plan.read(write_plan(tmp_path, mode="zip", perimeters="220, 230", densities="1.2, 1.467"))
    assert [c.inputs["leg.perimeter_mm"] for c in zipped.cases()] == [220, 230]
    case = zipped.cases()[1]
    assert case.data["zone"] == {"preset": "ankle", "course_density_per_mm": 1.467}
    assert case.data["leg"] == {"perimeter_mm": 230}
    csv = tmp_path / "scenes.csv"
    csv.write_text("zone.preset,leg.perimeter_mm,leg.shape,leg.aspect_ratio\nankle,230,cylinder,\ncalf,380,ellipse,1.3\n")
    rows = Plan.read(csv).cases()
    assert rows[1].inputs == {"zone.preset": "calf", "leg.perimeter_mm": 380, "leg.shape": "ellipse", "leg.aspect_ratio": 1.3}
    assert rows[0].inputs == {"zone.preset": "ankle", "leg.perimeter_mm": 230, "leg.shape": "cylinder"}


@pytest.mark.parametrize("text, needle", [
    (PLAN.format(mode="product", perimeters="220", densities="1.2").replace("zone.course", "zone.curse"),
     "unknown scene key 'zone.curse_density_per_mm'"),
    (PLAN.format(mode="product", perimeters="", densities="1.2"), "'leg.perimeter_mm' must be a non-empty list"),
    (PLAN.format(mode="product", perimeters='"230"', densities="1.2"), "leg.perimeter_mm must be a number"),
    (PLAN.format(mode="zip", perimeters="220, 230", densities="1.2"), "lists of one length"),
    (PLAN.format(mode="both", perimeters="220", densities="1.2"), "mode must be one of"),
    ("[base.zone]\npreset = 'ankle'\n[vary]\n'leg.perimeter_mm' = 230\n", "must be a non-empty list"),
    ("[bass.zone]\npreset = 'ankle'\n", "unknown key 'bass'"),
    ("[base.zone]\npreset = 'knee'\n", "preset must be one of"),
    ("[base.zone\n", "not valid TOML"),
])
def test_a_bad_plan_is_one_line_and_status_2_before_any_work(tmp_path, capsys, text, needle):
    plan = tmp_path / "plan.toml"
    plan.write_text(text)
    out = tmp_path / "r.parquet"
    assert main(["batch", str(plan), "--out", str(out), "--serial"]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


def test_a_scenes_own_failure_is_its_row_and_rows_match_single_solves(tmp_path):
    scenes = [cf.Scene(cf.Fabric.paper("ankle"), cf.Cylinder(p)) for p in (240.0, 220.0, 140.0)]
    scenes.append(cf.Scene(cf.Fabric.paper("calf"), cf.Cylinder(480.0)))  # past the yarn's data
    scenes.append(cf.Scene(cf.Fabric.paper("ankle"), cf.Cylinder(230.0), options={"max_newton": 1}))
    table = cf.batch(scenes, "serial", out=tmp_path / "r.csv")
    assert list(table["scene"]) == [0, 1, 2, 3, 4]
    assert list(table["status"]) == ["ok", "ok", "ok", "input_error", "not_converged"]
    assert "yarn" in table.loc[3, "error"] and table.loc[3, "mean_pressure_kpa"] != table.loc[3, "mean_pressure_kpa"]
    for k in (0, 1):  # solved along one path (220 then 240): each as a single solve gives, to the tolerance
        assert table.loc[k, "mean_pressure_kpa"] == pytest.approx(cf.solve(scenes[k]).mean_pressure_kpa, rel=1e-7)
    assert table.loc[2, "mean_pressure_kpa"] == 0.0
    assert {"leg.perimeter_mm", "zone.initial_perimeter_mm", "solver.max_newton"} <= set(table.columns)  # what varies
    assert read_table(tmp_path / "r.csv")["status"].tolist() == table["status"].tolist()


def test_resume_runs_only_the_missing_scenes_and_an_existing_output_needs_a_flag(tmp_path, capsys, monkeypatch):
    plan = write_plan(tmp_path, densities="1.2")
    out = tmp_path / "r.parquet"
    full = cf.batch(Plan.read(plan), "serial", out=out)
    kept = full[full["leg.perimeter_mm"] != 230]
    kept.to_parquet(out, index=False)
    solved = []
    batch_module = importlib.import_module("compfem.batch")  # the module (compfem.batch is the function)
    real = batch_module.run_task
    monkeypatch.setattr(batch_module, "run_task", lambda members, threads=1: solved.append(len(members)) or real(members))
    assert main(["batch", str(plan), "--out", str(out)]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["batch", str(plan), "--out", str(out), "--resume", "--serial", "--quiet"]) == 0
    assert solved == [1]  # one scene missing: one task of one scene
    again = read_table(out)
    # the resumed scene was solved from rest, not continued from 220 mm as in the whole batch: equal to the
    # solver's tolerance (its yarn strain to 4e-7), its pressure as a single solve's (see the test above)
    pd.testing.assert_frame_equal(again.drop(columns=["wall_time_s", "worker", "newton_iterations"]),
                                  full.drop(columns=["wall_time_s", "worker", "newton_iterations"]), check_dtype=False, rtol=1e-5)
    assert again["mean_pressure_kpa"].tolist() == pytest.approx(full["mean_pressure_kpa"].tolist(), rel=1e-7)


@pytest.mark.slow  # about 10 s: in make test-slow (CI runs both)
def test_a_local_cluster_listens_on_loopback_and_a_killed_worker_loses_no_row(tmp_path):
    pytest.importorskip("distributed")
    import psutil

    # whole tubes (a second or two each) so that the kill lands in the middle of a task
    plan = tmp_path / "plan.toml"
    plan.write_text(textwrap.dedent("""
        [base.zone]
        preset = "ankle"
        [base.leg]
        perimeter_mm = 230
        [base.solver]
        model = "full"
        [vary]
        "zone.course_density_per_mm" = [1.2, 1.3, 1.4, 1.467]
    """))
    serial = cf.batch(Plan.read(plan), "serial")
    client, close = connect(None, workers=2)  # the local cluster cf.batch starts by default
    try:
        listening = [c.laddr.ip for p in psutil.Process().children(recursive=True) + [psutil.Process()]
                     for c in p.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]
        assert listening and set(listening) == {"127.0.0.1"}
        pids = client.run(os.getpid)
        killed = {}

        def kill_one_busy_worker():
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and not killed:
                busy = [w for w, tasks in client.processing().items() if tasks]
                if busy and time.monotonic() > start + 1.0:
                    killed["worker"] = busy[0]
                    os.kill(pids[busy[0]], signal.SIGKILL)
                time.sleep(0.05)

        start = time.monotonic()
        killer = threading.Thread(target=kill_one_busy_worker)
        killer.start()
        table = cf.batch(Plan.read(plan), client, out=tmp_path / "r.parquet", progress=False)
        killer.join()
    finally:
        close()
    assert killed, "no worker was busy to kill"
    assert set(table["status"]) == {"ok"} and len(table) == len(serial)
    assert table["mean_pressure_kpa"].tolist() == pytest.approx(serial["mean_pressure_kpa"].tolist(), rel=1e-10)
    assert killed["worker"] not in set(table["worker"]) or len(set(table["worker"])) >= 2


def test_an_unreachable_scheduler_is_one_line_within_seconds(tmp_path, capsys):
    t = time.monotonic()
    assert main(["batch", str(write_plan(tmp_path)), "--out", str(tmp_path / "r.csv"), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert time.monotonic() - t < 15
    err = capsys.readouterr().err
    assert "no Dask scheduler answered" in err and err.count("\n") == 1
    assert not (tmp_path / "r.csv").exists()


class _Terminal(io.StringIO):
    def isatty(self):
        return True

    def fileno(self):
        return 2


def test_the_kernel_warm_up_is_silent_and_the_batch_bar_stays(tmp_path, monkeypatch):
    """The warm-up's small whole tube (720 DOFs, round leg) is none of the scenes: no estimate line, no bar of its
    own, even on a terminal (stderr here) or inside a command's bar; the batch's own bar over its scenes shows."""
    batch_module = importlib.import_module("compfem.batch")  # (compfem.batch is the function)
    from compfem.solvers import progress
    from compfem.warmup import load_kernels

    monkeypatch.setattr(batch_module, "_KERNELS_LOADED", False)  # this process warms up again
    err = _Terminal()
    with contextlib.redirect_stderr(err):
        cf.batch([cf.Scene(cf.Fabric.paper("ankle"), cf.Cylinder(230.0))], client="serial", out=tmp_path / "r.csv")
    assert "compfem:" not in err.getvalue() and "720 DOFs" not in err.getvalue(), err.getvalue()
    assert "batch" in err.getvalue() and "scene" in err.getvalue()  # its bar
    err = _Terminal()
    with contextlib.redirect_stderr(err), cf.execution(progress=True), progress.watching("design"):
        load_kernels()
    assert "compfem:" not in err.getvalue() and "whole tube" not in err.getvalue(), err.getvalue()
