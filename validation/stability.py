"""Stability at the extremes of the model's range: each case converges to the exact hoop balance
or stops with a clear message; never NaN, never a plausible wrong number.

Base case: the paper's ankle zone at the hoop stretch of its average perimeter (230/148). Each row
varies one input, and runs on the model the scene gets (the screw-periodic sector) and on the whole
tube. Errors are against the continuum hoop balance (Laplace) and against the exact uniform state of
the discretised tube (hoop.polygon_pressure_kpa; the difference between the two is the FE's chord and
helix geometry, O((pi/n)^2)).

Run:  python validation/stability.py     (writes validation/out/stability.md; about 5 minutes)
"""

import math
import sys
import time
from pathlib import Path

import compfem as cf
from compfem.atomic import atomic_write
from compfem.hoop import polygon_pressure_kpa
from compfem.paper import machine_label

OUT = Path(__file__).resolve().parent / "out" / "stability.md"
ANKLE = cf.ANKLE
STRETCH = 230.0 / 148.0


def case(label, model, *, zone=ANKLE, E=0.02, nu=0.1, stretch=STRETCH, refine=1, extrapolate=None, shell=None,
         **solver):
    """One solve; a row dict with what happened."""
    row = {"case": label, "model": model, "status": "", "p_kpa": None, "laplace_kpa": None, "err_laplace": None,
           "err_polygon": None, "newton": None, "time_s": None, "dofs": None}
    t = time.perf_counter()
    try:
        shell = shell or cf.membrane_law("hencky", E, nu, zone.thickness_mm)
        fabric = cf.Fabric(zone, shell=shell, refine=refine)
        C = stretch * zone.initial_perimeter_mm
        res = cf.solve(fabric, cf.Cylinder(C), extrapolate=extrapolate, model=model, **solver)
        p = res.mean_pressure_kpa
        if not math.isfinite(p):
            raise RuntimeError(f"non-finite pressure {p!r}")  # must never happen: reported loudly
        lap = res.laplace_pressure_kpa
        poly = polygon_pressure_kpa(fabric, C, extrapolate="linear")
        row.update(status="ok" + (" (extrapolated)" if res.extrapolated else ""), p_kpa=p, laplace_kpa=lap,
                   err_laplace=(p - lap) / lap if lap > 0 else abs(p), err_polygon=(p - poly) / poly if poly > 0 else abs(p),
                   newton=res.report["newton_iterations"], dofs=res.report["n_dofs"], model=res.report["model"]["kind"])
    except (cf.InputError, cf.ConvergenceError) as exc:
        row["status"] = f"{type(exc).__name__}: {exc}"
    row["time_s"] = time.perf_counter() - t
    return row


def grid():
    P0 = ANKLE.initial_perimeter_mm
    eps_max = cf.Fabric(ANKLE).yarn.max_strain
    cases = []
    for C in (149.0, 150.0, 160.0, 230.0, 300.0, P0 * (1 + eps_max) - 0.5, 312.0):
        cases.append((f"leg perimeter {C:g} mm (strain {C / P0 - 1:.4f})", dict(stretch=C / P0)))
    cases.append(("leg perimeter 312 mm, extrapolate linear", dict(stretch=312.0 / P0, extrapolate="linear")))
    for E in (1e-5, 1e-3, 0.02, 1.0, 10.0):
        cases.append((f"membrane E {E:g} MPa", dict(E=E)))
    for nu in (0.0, 0.3, 0.45, 0.49):
        cases.append((f"membrane nu {nu:g}", dict(nu=nu)))
    for cd in (0.3, 1.0, 3.0):
        cases.append((f"course density {cd:g} /mm", dict(zone=cf.Zone(P0, cd, name="ankle-Cd"))))
    for p0 in (50.0, 100.0, 250.0, 400.0):
        cases.append((f"P0 {p0:g} mm", dict(zone=cf.Zone(p0, ANKLE.course_density_per_mm, name="ankle-P0"))))
    for refine in (1, 2):  # refine 4 of the ankle: validation/speed_accuracy.py; 1-4 on small tubes: tests
        cases.append((f"refine {refine}", dict(refine=refine)))
    for pf in (1e-2, 1e-1, 1.0, 10.0, 1e2, 1e3, 1e4):
        cases.append((f"penalty factor {pf:g}", dict(penalty_factor=pf)))
    for label, bad in (("E = -1 MPa", dict(E=-1.0)), ("nu = 0.5", dict(nu=0.5)), ("nu = NaN", dict(nu=float("nan")))):
        cases.append((f"invalid: {label}", bad))
    return cases


def fmt(v, spec):
    return "-" if v is None else format(v, spec)


def main():
    rows = []
    cases = grid()
    for k, (label, kw) in enumerate(cases, 1):
        for model in ("auto", "full"):
            row = case(label, model, **kw)
            rows.append(row)
            print(f"[{k}/{len(cases)}] {label} ({row['model']}): {row['status'][:90]} "
                  f"{fmt(row['err_laplace'], '+.2e')} {row['time_s']:.1f} s", file=sys.stderr, flush=True)
    lines = [
        "# Stability at the extremes", "",
        f"Machine: {machine_label()}. Written by `python validation/stability.py` on {time.strftime('%Y-%m-%d')}.", "",
        "Base: the paper's ankle zone (P0 148 mm, Cd 1.467 /mm, Hencky E 0.02 MPa, nu 0.1, identified yarn) at the",
        "hoop stretch of its average perimeter (230 mm); each row changes one input. `err Laplace` is against the",
        "continuum hoop balance, `err polygon` against the exact uniform state of the discretised tube (chords",
        "and helix pitch); both are relative errors of the band mean pressure. Each case runs on the model the",
        "scene gets (`auto`: the sector) and on the whole tube (`full`).", "",
        "| case | model | status | p (kPa) | Laplace (kPa) | err Laplace | err polygon | Newton | DOFs | time (s) |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(f"| {r['case']} | {r['model']} | {r['status']} | {fmt(r['p_kpa'], '.5g')} | {fmt(r['laplace_kpa'], '.5g')} | "
                     f"{fmt(r['err_laplace'], '+.1e')} | {fmt(r['err_polygon'], '+.1e')} | {fmt(r['newton'], 'd')} | "
                     f"{fmt(r['dofs'], 'd')} | {r['time_s']:.1f} |")
    bad = [r for r in rows if r["status"].startswith("ok") and abs(r["err_polygon"]) > 1e-3]
    lines += ["", f"{sum(r['status'].startswith('ok') for r in rows)} of {len(rows)} cases converged; "
              f"{len(bad)} converged cases are more than 0.1 % from the discretised tube's exact state."]
    OUT.parent.mkdir(exist_ok=True)
    atomic_write(OUT, "\n".join(lines) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
