"""Long work shows life: the estimate before a solve (cost model), the bar of its load path on a terminal and
nothing elsewhere, a whole tube too large for the memory refused, and a clean stop at a wall-time limit."""

import contextlib
import io
import json
import subprocess
import sys
import textwrap

import pytest

import compfem as cf
from compfem.cli import main

try:
    from compfem.solvers import cost
except ImportError:  # main before the cost model: each test then fails on its own
    cost = None

EXAMPLE = "examples/scenes/paper_stocking.toml"


def run_cli(*args, terminal=False):
    """main() in this process: (returncode, stdout, stderr); terminal: stderr claims to be a terminal."""
    out, err = io.StringIO(), io.StringIO()
    if terminal:
        err.isatty = lambda: True
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def ankle_sector():
    return cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0))


# item 8: the estimate, the bar, quiet elsewhere

def test_the_report_and_the_json_carry_the_estimate(ankle_sector):
    est = ankle_sector.report["estimate"]
    assert est["kind"] == "sector" and est["n_dofs"] == ankle_sector.report["n_dofs"]
    assert 0 < est["wall_time_s"] <= est["most_wall_time_s"] and est["peak_memory_gb"] > 0
    assert est["machine"] == cost.cost_model()["machine"]
    assert ankle_sector.summary()["estimate"]["n_dofs"] == est["n_dofs"]
    code, out, err = run_cli("solve", "--zone", "ankle", "--perimeter", "230", "--json")
    assert code == 0 and json.loads(out)["estimate"]["kind"] == "sector"


def test_a_bar_and_the_estimate_on_a_terminal_nothing_elsewhere():
    code, out, err = run_cli("solve", "--zone", "ankle", "--perimeter", "230", terminal=True)
    assert code == 0
    first = err.splitlines()[0]
    assert first.startswith("compfem: solve: sector, 149 DOFs: about") and "GB peak" in first
    assert "%|" in err and "load steps" in err and "Newton its" in err  # tqdm's bar, its postfix
    assert "(estimated " in out  # the run line
    code, out, err = run_cli("solve", "--zone", "ankle", "--perimeter", "230")  # not a terminal
    assert code == 0 and err == ""
    code, out, err = run_cli("solve", "--zone", "ankle", "--perimeter", "230", "--quiet", terminal=True)
    assert code == 0 and err == ""


def test_execution_progress_true_shows_the_bar_in_python(capsys):
    with cf.execution(progress=True):
        cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0))
    err = capsys.readouterr().err
    assert "compfem: solve: sector" in err and "%|" in err
    cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0))  # stderr is no terminal here: quiet
    assert capsys.readouterr().err == ""


def test_design_draws_one_bar_and_says_the_estimate_once():
    code, out, err = run_cli("design", EXAMPLE, "--target", "B=18mmHg", "--target", "C=11mmHg", terminal=True)
    assert code == 0, err
    assert err.count("compfem: design: sector") == 1 and "%|" in err


def test_a_whole_tube_beyond_the_memory_available_is_refused(monkeypatch):
    monkeypatch.setattr(cost, "available_memory_gb", lambda: 0.01)
    with pytest.raises(cf.InputError, match=r"32550 DOFs needs about .* GB .* 0.01 GB is available: refused"):
        cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0), model="full")
    code, out, err = run_cli("solve", "--zone", "ankle", "--perimeter", "230", "--full")
    assert code == 2 and err.count("\n") == 1 and "refused before solving" in err and out == ""
    monkeypatch.setattr(cost, "available_memory_gb", lambda: None)  # unknown: no refusal
    assert cost.check_memory(cost.estimate(cf.EquilibriumPath(cf.Fabric.paper("ankle"), model="sector").model,
                                           cf.Cylinder(230.0))) is None


#: the stated factors of the cost model against a measured run of the same machine kind (CPU seconds: the
#: wall seconds of a shared machine vary by more, bench_cost_model.py); memory is the process's peak RSS
TIME_FACTOR = 3.0
MEMORY_FACTOR = 1.5


def test_the_estimate_is_within_its_stated_factor_of_a_measured_small_run():
    """A 23k-DOF whole tube on a round leg in a fresh process: CPU time and peak RSS against the estimate."""
    script = textwrap.dedent("""
        import json, time
        from dataclasses import replace
        import compfem as cf
        from compfem.warmup import load_kernels
        load_kernels()
        calf = cf.Fabric.paper("calf")
        fabric = cf.Fabric(replace(calf.zone, length_mm=50.0), shell=calf.shell, yarn=calf.yarn)
        cpu = time.process_time()
        res = cf.solve(fabric, cf.Cylinder(370.0), model="full", extrapolate="linear")
        with open("/proc/self/status") as fh:  # VmHWM: exec resets it (ru_maxrss keeps the forking parent's)
            peak_gb = next(int(line.split()[1]) for line in fh if line.startswith("VmHWM:")) / 1e6
        print(json.dumps({"cpu_s": time.process_time() - cpu, "peak_gb": peak_gb, "estimate": res.report["estimate"]}))
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    run = json.loads(out.stdout.splitlines()[-1])
    est = run["estimate"]
    assert est["kind"] == "whole tube, round leg" and est["n_dofs"] > 20000
    assert 1 / TIME_FACTOR <= est["wall_time_s"] / run["cpu_s"] <= TIME_FACTOR, run
    assert 1 / MEMORY_FACTOR <= est["peak_memory_gb"] / run["peak_gb"] <= MEMORY_FACTOR, run


# item 9: a clean stop at a wall-time limit

def test_a_wall_time_limit_stops_a_real_solve_with_wall_time_exceeded():
    with pytest.raises(cf.WallTimeExceeded, match="wall-time limit of 0.001 s"):
        cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0), max_wall_time_s=1e-3)
    assert issubclass(cf.WallTimeExceeded, cf.ConvergenceError)
    with cf.execution(max_wall_time_s=1e-3):
        with cf.execution(threads=1):  # an inner context keeps the limit
            with pytest.raises(cf.WallTimeExceeded):
                cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0))
    with pytest.raises(cf.InputError, match="max_wall_time_s"):
        cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0), max_wall_time_s=-1)
    assert cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(230.0), max_wall_time_s=600).converged


def test_max_wall_time_exits_3_and_writes_nothing(tmp_path):
    export, designed, plot = tmp_path / "out", tmp_path / "designed.toml", tmp_path / "sizes.png"
    runs = [("solve", EXAMPLE, "--export", str(export)),
            ("design", EXAMPLE, "--target", "B=18mmHg", "--target", "C=11mmHg", "--write", str(designed)),
            ("sizes", EXAMPLE, "--chart", "examples/scenes/paper_size_chart.csv", "--plot", str(plot))]
    for args in runs:
        code, out, err = run_cli(*args, "--max-wall-time", "0.001")
        assert code == 3, (args, err)
        assert err.startswith("compfem: stopped: ") and err.count("\n") == 1 and "wall-time limit of 0.001 s" in err
    assert list(tmp_path.iterdir()) == []
    code, out, err = run_cli("solve", EXAMPLE, "--max-wall-time", "-2")
    assert code == 2 and "--max-wall-time" in err and err.count("\n") == 1


# a terminal that reports no size (the pty of `script`, some CI runners): the bar still draws

class ZeroSizedTerminal(io.StringIO):
    """stderr on a pty that reports 0 columns and 0 rows: a terminal, with a file descriptor."""

    def isatty(self):
        return True

    def fileno(self):
        return 2


@pytest.fixture
def zero_sized_terminal(monkeypatch):
    import os
    import shutil

    monkeypatch.setattr(os, "get_terminal_size", lambda *fd: os.terminal_size((0, 0)))
    monkeypatch.setattr(shutil, "get_terminal_size", lambda *fallback: os.terminal_size((0, 0)))


def run_on_zero_sized_terminal(*args):
    out, err = io.StringIO(), ZeroSizedTerminal()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


def test_the_bar_draws_on_a_terminal_of_0_by_0(zero_sized_terminal):
    code, out, err = run_on_zero_sized_terminal("solve", "--zone", "ankle", "--perimeter", "230")
    assert code == 0, err
    assert err.startswith("compfem: solve: sector, 149 DOFs: about")
    assert "%|" in err and "load steps" in err and "Newton its" in err  # the bar's text (its postfix whole), not only the estimate
    from compfem.solvers.progress import bar_size

    assert bar_size() == {"ncols": 79, "nrows": 24}


def test_sizes_draws_one_bar_over_its_solves_with_one_estimate_line(zero_sized_terminal, tmp_path):
    chart = tmp_path / "chart.csv"  # one size: three solves
    chart.write_text("size,point,min_girth_mm,max_girth_mm,height_mm\nS,B,200,220,120\nS,C,300,330,330\n")
    code, out, err = run_on_zero_sized_terminal("sizes", EXAMPLE, "--chart", str(chart))
    assert code == 0, err
    lines = [line for line in err.replace("\r", "\n").splitlines() if line.startswith("compfem: ")]
    assert len(lines) == 1 and lines[0].startswith("compfem: sizes: sector"), lines  # one estimate, for the first solve
    assert "%|" in err and "Newton its" in err and "sizes, solve 3" in err  # one bar, counting the solves
