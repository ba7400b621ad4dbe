"""The same scenes solved by two versions of compfem in one run: the speed ratio and the figures side by side.

A change that should leave the numbers alone (a refactor) is held to it here: every scene below is solved by
the working tree and by a base revision (a temporary git worktree), in alternation, each in its own process
(kernels warmed first, then best of --repeats); the figures must agree to --rtol and the time may not grow by
more than --slower. The scenes are the fast cases of bench_static, bench_legs, bench_stocking, bench_soft_leg
and bench_probe, through the public API both versions have.

Run:  python benchmarks/bench_before_after.py --base cb000fc
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "validation" / "out" / "bench_before_after.txt"
CASES = ("static_whole", "static_sector", "ellipse_1.3", "makehuman_ankle_B", "thigh_stocking_sector",
         "soft_axisymmetric", "soft_plane_strain_32", "probe_rigid", "probe_bladder")


def scene(name):
    """(fabric, leg, solve keywords) of case `name`, built with the public API only."""
    import compfem as cf
    from compfem import gallery

    ankle = cf.Fabric.paper("ankle")
    if name == "static_whole":
        return ankle, cf.Cylinder(230.0), {"model": "full"}
    if name == "static_sector":
        return ankle, cf.Cylinder(230.0), {}
    if name == "ellipse_1.3":
        return ankle, cf.EllipticCylinder(230.0, 1.3), {}
    if name == "makehuman_ankle_B":
        s = cf.Scene.read(Path.cwd() / "examples" / "scenes" / "makehuman_ankle_B.toml")  # the tree run in
        return s.fabric, s.leg, s.solve_keywords()
    if name == "thigh_stocking_sector":
        return gallery.thigh_stocking(), gallery.thigh_leg(), {"points_mm": gallery.THIGH_POINTS_MM}
    if name.startswith("soft_"):
        model, around = ("axisymmetric", 128) if name == "soft_axisymmetric" else ("plane-strain", 32)
        leg = cf.SoftLeg(cf.Cylinder(230.0), cf.NeoHookeanTissue(20.0, 0.49), (cf.Bone(0.0, 0.0, 12.0),), model=model,
                         grid=cf.TissueGrid(around, (6,), 5.0))
        return ankle, leg, {}
    if name.startswith("probe_"):
        z = ankle.zone
        fabric = cf.Fabric(cf.Zone(z.initial_perimeter_mm, z.course_density_per_mm, length_mm=100.0, name="ankle"),
                           shell=ankle.shell, yarn=ankle.yarn)
        probe = cf.Probe(diameter_mm=50.0, thickness_mm=1.0) if name == "probe_rigid" else \
            cf.Probe(kind="bladder", diameter_mm=50.0, air_volume_ml=1.37)
        return fabric, probe.on(cf.Cylinder(240.0), fabric), {}
    raise ValueError(name)


def figures(res):
    """The numbers a user reads off the result, by name."""
    # a stocking's mean_pressure_kpa is its headline at B since issue 30; the band mean over the whole stocking
    # (what a revision before it reported) is stocking_band_mean_pressure_kpa: the same figure on both sides
    band_mean = getattr(res, "stocking_band_mean_pressure_kpa", res.mean_pressure_kpa)
    out = {"mean_pressure_kpa": band_mean, "max_pressure_kpa": float(res.contact_pressure_kpa.max()),
           "newton_iterations": res.report.get("newton_iterations")}
    for name in ("probe_reading_kpa", "rigid_leg_pressure_kpa"):
        value = getattr(res, name, None)
        if value is not None:
            out[name] = float(value)
    tissue = res.report.get("tissue", {})
    if "max_indentation_mm" in tissue:
        out["max_indentation_mm"] = tissue["max_indentation_mm"]
    points = getattr(res, "points", None)  # a stocking's measuring points: {name: {mean_pressure_kpa, ...}}
    for name, point in (points() if callable(points) else {}).items():
        if "mean_pressure_kpa" in point:
            out[f"point {name} kPa"] = point["mean_pressure_kpa"]
    return out


def run_case(name, repeats):
    """In this process: warm the kernels with one solve, then the best of `repeats` (JSON on stdout)."""
    import warnings

    import compfem as cf

    warnings.simplefilter("ignore")
    fabric, leg, keywords = scene(name)
    cf.solve(fabric, leg, **keywords)
    best, res = float("inf"), None
    for _ in range(repeats):
        fabric, leg, keywords = scene(name)  # a fresh scene: no cached mesh or path
        t = time.perf_counter()
        res = cf.solve(fabric, leg, **keywords)
        best = min(best, time.perf_counter() - t)
    print(json.dumps({"seconds": best, "figures": figures(res)}))


def in_tree(tree, name, repeats):
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "COMPFEM_THREADS": os.environ.get("COMPFEM_THREADS", "2")}
    done = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--case", name, "--repeats", str(repeats)],
                          env=env, capture_output=True, text=True, cwd=tree)
    if done.returncode != 0:
        return {"error": done.stderr.strip().splitlines()[-1] if done.stderr.strip() else f"exit {done.returncode}"}
    return json.loads(done.stdout.strip().splitlines()[-1])


def relative_difference(a, b):
    if a is None or b is None or isinstance(a, int) and isinstance(b, int):
        return 0.0 if a == b else float("inf")
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="HEAD~1", help="the git revision to compare the working tree with")
    parser.add_argument("--repeats", type=int, default=2, help="timed solves per process (best of them)")
    parser.add_argument("--rounds", type=int, default=2, help="processes per version and case, in alternation")
    parser.add_argument("--rtol", type=float, default=1e-8, help="largest relative difference of a figure")
    parser.add_argument("--slower", type=float, default=0.10, help="largest allowed slow-down (a fraction)")
    parser.add_argument("--case", help=argparse.SUPPRESS)
    parser.add_argument("--cases", nargs="*", default=list(CASES))
    args = parser.parse_args()
    if args.case:
        return run_case(args.case, args.repeats)

    from compfem.paper import machine_label

    base_rev = subprocess.run(["git", "rev-parse", "--short", args.base], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    lines = [f"machine: {machine_label()}", f"base {base_rev} against the working tree, {args.rounds} x best of "
             f"{args.repeats} solves each, in alternation; figures within {args.rtol:g}, at most {args.slower:.0%} slower",
             ""]
    failures = 0
    with tempfile.TemporaryDirectory() as folder:
        base = Path(folder) / "base"
        subprocess.run(["git", "worktree", "add", "--detach", "--quiet", str(base), base_rev], cwd=ROOT, check=True)
        try:
            for name in args.cases:
                runs = {"base": [], "new": []}
                for _ in range(args.rounds):
                    runs["base"].append(in_tree(base, name, args.repeats))
                    runs["new"].append(in_tree(ROOT, name, args.repeats))
                errors = [r["error"] for rs in runs.values() for r in rs if "error" in r]
                if errors:
                    lines.append(f"{name}: ERROR {errors[0]}")
                    print(lines[-1], flush=True)
                    failures += 1
                    continue
                t_base = min(r["seconds"] for r in runs["base"])
                t_new = min(r["seconds"] for r in runs["new"])
                f_base, f_new = runs["base"][-1]["figures"], runs["new"][-1]["figures"]
                worst = max((relative_difference(f_base.get(k), f_new.get(k)) for k in f_base | f_new), default=0.0)
                ok = worst <= args.rtol and t_new <= (1 + args.slower) * t_base
                failures += not ok
                lines.append(f"{name}: base {t_base:.3f} s, new {t_new:.3f} s, ratio {t_new / t_base:.3f}; "
                             f"largest figure difference {worst:.1e}{'' if ok else '  <-- OUTSIDE'}")
                lines.append("    " + ", ".join(f"{k} {v:.10g}" if isinstance(v, float) else f"{k} {v}"
                                                for k, v in f_new.items()))
                print(lines[-2], flush=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=ROOT, check=False)
    lines.append("")
    lines.append(f"{len(args.cases) - failures} of {len(args.cases)} within both bounds")
    from compfem.atomic import atomic_write

    atomic_write(OUT, "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
