"""The cost model of a static solve (compfem/solvers/cost.py), measured on this machine: wall seconds per Newton
iteration and peak resident memory against DOFs, and the Newton iterations solves of each kind take. Each scene
runs in its own process (its peak RSS, VmHWM, is then its own; the interpreter and compiled kernels included), its
time from the call of cf.solve (the model build included) to the Result. The time fitted is the process's CPU
time, not its wall time: on a machine shared with other jobs (this one's load average was 5-8 on 2 cores when
it was measured) the wall time of the same solve varied by a factor of 4, its CPU time much less; on a quiet
machine the wall time is about the CPU time (a static solve keeps 1.0-1.4 cores busy: scaling.md's phases).
Fits

    seconds per Newton iteration = floor_s + seconds_at_1e4_dofs * (DOFs / 1e4) ** exponent
        (floor_s: the sectors' median; the rest log-log least squares over the whole tubes on a round leg less
        the floor)
    peak memory (GB)             = base_gb + per_dof_kb * DOFs / 1e6     (linear least squares, the same runs)

and per kind of solve (sector, whole tube on a round leg, not round, soft leg by tissue model) the solve's CPU
time over the fitted time of one Newton iteration at its fabric DOFs ("iteration equivalents": its Newton count
times what an iteration of its kind costs more than one on a round leg), median and most of the kind's runs,
and the largest peak memory over the fitted one.

and writes the constants with the machine label and the splu yardstick of bench_static.py (measured in the same
run, for scaling to another machine by hand) into src/compfem/data/cost_model.toml, which the package reads, and
the runs into validation/out/bench_cost_model.txt.

Run alone:  python benchmarks/bench_cost_model.py   (about 4 minutes here)
"""

import json
import math
import os
import statistics
import subprocess
import sys
import time
from datetime import date
from pathlib import Path

HERE = Path(__file__).resolve().parent
DATA = HERE.parent / "src" / "compfem" / "data" / "cost_model.toml"
OUT = HERE.parent / "validation" / "out" / "bench_cost_model.txt"

#: name: (cost-model kind, what)
CASES = {
    "ankle sector": ("sector", "paper ankle on a 230 mm cylinder"),
    "calf sector": ("sector", "paper calf on a 370 mm cylinder"),
    "stocking sector": ("sector", "paper stocking (ankle + calf) on its size-M profile"),
    "calf 20 mm whole": ("whole tube, round leg", "paper calf 20 mm long, 370 mm cylinder, model full"),
    "calf 50 mm whole": ("whole tube, round leg", "paper calf 50 mm long, 370 mm cylinder, model full"),
    "calf 100 mm whole": ("whole tube, round leg", "paper calf 100 mm long, 370 mm cylinder, model full"),
    "calf 200 mm whole": ("whole tube, round leg", "paper calf 200 mm long, 370 mm cylinder, model full"),
    "calf 100 mm refine 2": ("whole tube, round leg", "paper calf 100 mm long at refine 2, 370 mm cylinder"),
    "ellipse 1.3": ("whole tube, not round", "paper ankle on a 230 mm ellipse of aspect 1.3, from rest"),
    "ellipse 2": ("whole tube, not round", "paper ankle on a 230 mm ellipse of aspect 2, from rest"),
    "makehuman B": ("whole tube, not round", "paper ankle on the shipped MakeHuman leg at 160 mm, from rest"),
    "soft plane-strain": ("soft plane-strain", "paper ankle on a soft 230 mm leg, plane-strain section 64 x 6"),
    "soft 3d": ("soft 3d", "paper ankle on a soft 230 mm leg, 3-D body 32 x 3 x 10 mm"),
}


def scene(name):
    """(fabric, leg, solve keywords) of a case."""
    import compfem as cf

    ankle, calf = cf.Fabric.paper("ankle"), cf.Fabric.paper("calf")
    if name == "ankle sector":
        return ankle, cf.Cylinder(230.0), {}
    if name == "calf sector":
        return calf, cf.Cylinder(370.0), {}
    if name == "stocking sector":
        from compfem import gallery

        return gallery.paper_stocking(), gallery.paper_size_leg(), {"points_mm": {"B": 120.0, "C": 330.0}}
    if name.startswith("calf") and "whole" in name:
        return (cf.Fabric(_zone(calf, float(name.split()[1])), shell=calf.shell, yarn=calf.yarn), cf.Cylinder(370.0),
                {"model": "full", "extrapolate": "linear"})
    if name == "calf 100 mm refine 2":
        return (cf.Fabric(_zone(calf, 100.0), shell=calf.shell, yarn=calf.yarn, refine=2), cf.Cylinder(370.0),
                {"model": "full", "extrapolate": "linear"})
    if name.startswith("ellipse"):
        return ankle, cf.EllipticCylinder(230.0, float(name.split()[1])), {}
    if name == "makehuman B":
        return ankle, cf.ScannedLeg.from_file(cf.legs.MAKEHUMAN_LEFT_LEG, fabric_centre_height_mm=160.0), {}
    if name.startswith("soft"):
        model, grid = ("plane-strain", cf.TissueGrid(64, (6,), 5.0)) if "plane" in name else ("3d", cf.TissueGrid(32, (3,), 10.0))
        return ankle, cf.SoftLeg(cf.Cylinder(230.0), cf.NeoHookeanTissue(20.0, 0.49), (cf.Bone(0.0, 0.0, 12.0),),
                                 model=model, grid=grid), {}
    raise KeyError(name)


def _zone(fabric, length_mm):
    from dataclasses import replace

    return replace(fabric.zone, length_mm=length_mm)


def peak_resident_gb():
    """This process's peak resident memory (GB): VmHWM, which exec resets (ru_maxrss keeps the forking parent's)."""
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) for line in fh if line.startswith("VmHWM:")) / 1e6  # kB -> GB


def run_case(name):
    """In this process: solve the case, print one JSON line of its figures."""
    import compfem as cf
    from compfem.execution import avoid_huge_page_stalls
    from compfem.warmup import load_kernels

    avoid_huge_page_stalls()
    load_kernels()
    fabric, leg, keywords = scene(name)
    load = os.getloadavg()[0]
    t, cpu = time.perf_counter(), time.process_time()
    res = cf.solve(fabric, leg, **keywords)
    wall, cpu = time.perf_counter() - t, time.process_time() - cpu
    report = res.report
    newton = report["newton_iterations"]
    print(json.dumps({
        "name": name, "n_dofs": report["estimate"]["n_dofs"], "total_dofs": report["n_dofs"],
        "newton_iterations": newton, "wall_time_s": wall, "cpu_time_s": cpu, "load_average": load,
        "seconds_per_newton_iteration": cpu / max(newton, 1),
        "peak_memory_gb": peak_resident_gb(),
        "estimated_wall_time_s": report["estimate"]["wall_time_s"],
        "estimated_peak_memory_gb": report["estimate"]["peak_memory_gb"],
    }))


def measure(name):
    out = subprocess.run([sys.executable, __file__, "--case", name], capture_output=True, text=True, check=False)
    if out.returncode:
        return {"name": name, "error": (out.stderr.strip().splitlines() or ["?"])[-1]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def fit(runs):
    """The constants of the cost model from the runs (see the module doc)."""
    import numpy as np

    sectors = [r for r in runs if CASES[r["name"]][0] == "sector"]
    whole = [r for r in runs if CASES[r["name"]][0] == "whole tube, round leg"]
    floor = statistics.median(r["seconds_per_newton_iteration"] for r in sectors)
    n = np.array([r["n_dofs"] for r in whole], float)
    t = np.array([r["seconds_per_newton_iteration"] for r in whole], float) - floor
    exponent, log_a = np.polyfit(np.log(n / 1e4), np.log(np.maximum(t, 1e-6)), 1)
    per_dof, base = np.polyfit(n / 1e6, np.array([r["peak_memory_gb"] for r in whole]), 1)
    a = float(math.exp(log_a))
    kinds = {}
    for kind in dict.fromkeys(k for k, _ in CASES.values()):
        mine = [r for r in runs if CASES[r["name"]][0] == kind]
        if not mine:
            continue
        per = [floor + a * (r["n_dofs"] / 1e4) ** exponent for r in mine]
        equivalents = [r["cpu_time_s"] / p for r, p in zip(mine, per)]
        memory = [r["peak_memory_gb"] / (base + per_dof * r["n_dofs"] / 1e6) for r in mine]
        kinds[kind] = {"iterations": [statistics.median(equivalents), max(equivalents)], "memory_factor": max(1.0, *memory),
                       "newton_iterations": [r["newton_iterations"] for r in mine]}
    return {"time": {"floor_s": floor, "seconds_at_1e4_dofs": a, "exponent": float(exponent)},
            "memory": {"base_gb": float(base), "per_dof_kb": float(per_dof)}, "kinds": kinds}


def toml_text(constants, machine, yardstick_s, n_yardstick):
    t, m = constants["time"], constants["memory"]
    lines = [
        "# The cost model of a static solve (compfem/solvers/cost.py), written by benchmarks/bench_cost_model.py",
        f"# on {date.today().isoformat()}; rerun it on another machine to refit (the runs: validation/out/bench_cost_model.txt).",
        f'machine = "{machine}"',
        f"yardstick_splu_s = {yardstick_s:.4f}  # splu of the {n_yardstick}-DOF Q1 Laplacian of bench_static.py, same run",
        "",
        "[time]  # CPU s (about the wall s on a quiet machine) per Newton iteration = floor_s + seconds_at_1e4_dofs * (DOFs / 1e4) ** exponent",
        f"floor_s = {t['floor_s']:.4g}",
        f"seconds_at_1e4_dofs = {t['seconds_at_1e4_dofs']:.4g}",
        f"exponent = {t['exponent']:.4g}",
        "",
        "[memory]  # peak resident memory (GB) = base_gb + per_dof_kb * DOFs / 1e6",
        f"base_gb = {m['base_gb']:.4g}",
        f"per_dof_kb = {m['per_dof_kb']:.4g}",
        "",
        "# per kind: a solve's CPU time over the time above at its fabric DOFs, [median, most] of the runs",
        "# (iteration equivalents), the largest peak memory over the line above, the runs' Newton iterations",
        *(f'[kinds."{kind}"]\niterations = [{v["iterations"][0]:.4g}, {v["iterations"][1]:.4g}]\n'
          f'memory_factor = {v["memory_factor"]:.4g}\nnewton_iterations = {v["newton_iterations"]}\n'
          for kind, v in constants["kinds"].items()),
        "[bladder]  # a bladder probe: continued solves of the gas law (validation/out/probe.md: 4; not run here)",
        "solves = 4",
        "",
    ]
    return "\n".join(lines)


def main():
    sys.path.insert(0, str(HERE))
    from bench_static import splu_reference_s

    from compfem.atomic import atomic_write
    from compfem.paper import machine_label

    yardstick, n_yardstick = splu_reference_s()
    runs = []
    for name in CASES:
        t = time.perf_counter()
        runs.append(measure(name))
        print(f"{name}: {time.perf_counter() - t:.1f} s", file=sys.stderr)
    good = [r for r in runs if "error" not in r]
    constants = fit(good)
    machine = machine_label()
    atomic_write(DATA, toml_text(constants, machine, yardstick, n_yardstick))
    lines = [f"machine: {machine}", f"yardstick: splu of the {n_yardstick}-DOF Q1 Laplacian, {yardstick:.3f} s", "",
             "| case | kind | fabric DOFs | Newton | wall s | CPU s | load average | CPU s per Newton | peak RSS GB | "
             "estimate before this fit s / GB |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        kind, what = CASES[r["name"]]
        if "error" in r:
            lines.append(f"| {r['name']} ({what}) | {kind} | - | - | failed: {r['error']} | - | - | - | - | - |")
            continue
        lines.append(f"| {r['name']} ({what}) | {kind} | {r['n_dofs']} | {r['newton_iterations']} | {r['wall_time_s']:.2f} | "
                     f"{r['cpu_time_s']:.2f} | {r['load_average']:.1f} | "
                     f"{r['seconds_per_newton_iteration']:.3f} | {r['peak_memory_gb']:.2f} | "
                     f"{r['estimated_wall_time_s']:.2g} / {r['estimated_peak_memory_gb']:.2f} |")
    t, m = constants["time"], constants["memory"]
    lines += ["", f"fit: s per Newton iteration = {t['floor_s']:.3g} + {t['seconds_at_1e4_dofs']:.3g} (DOFs / 1e4)^"
              f"{t['exponent']:.3f} = {(t['floor_s'] + t['seconds_at_1e4_dofs']) / yardstick:.2f} splu-equivalents at 1e4 DOFs; "
              f"peak memory = {m['base_gb']:.3f} GB + {m['per_dof_kb']:.3g} kB per DOF",
              "iteration equivalents [median, most] and memory factor per kind: " + "; ".join(
                  f"{k} [{v['iterations'][0]:.3g}, {v['iterations'][1]:.3g}] x{v['memory_factor']:.2f}"
                  for k, v in constants["kinds"].items()),
              f"written: {DATA.relative_to(HERE.parent)}"]
    atomic_write(OUT, "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--case":
        run_case(sys.argv[2])
    else:
        main()
