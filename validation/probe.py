"""What a pressure sensor reads (issue 16): a probe 50 mm across (the PicoPress probe's footprint) at the
middle of a 100 mm section of the paper's zone, the shipped yarn curve, in both models:

- rigid: a lens (its sensing face 50 mm across on a dome a quarter of its radius wider), its free parameter
  the centre thickness;
- bladder: a sealed pouch, its free parameter the air volume at atmospheric pressure (the instrument is
  described as a flat bladder about 5 cm across holding about 2 ml of air).

Each free parameter is identified on the paper's ankle reading at 240 mm (2.53 kPa): readings over a
scan of values, then regula falsi inside the first bracket of the target. The calf reading at
410 mm (1.95 kPa) is then predicted with nothing changed. Also: the reading's sensitivity to the
parameter (the last two readings) and to the probe's position, on the 1.3-elliptic ankle of the same
girth (the flat side against the curved end) and on the shipped MakeHuman leg's calf (the shin against
the back of the calf). The calf at 410 mm takes the yarn just past its data (strain 1.118 against 1.092):
every solve here continues the curve linearly (extrapolate="linear"). Writes validation/out/probe.md,
probe.json and probe.png.

Run:  python validation/probe.py      (about 80 minutes here: the MakeHuman bladder readings are slow)
      python validation/probe.py --kind rigid    (that kind's rows again; the other kind's kept from probe.json)
      python validation/probe.py --kind rigid --ankle-only   (only its identification on the ankle)
      python validation/probe.py --report-only   (probe.md and probe.png again from probe.json)
"""

import json
import math

import numpy as np

import compfem as cf
from compfem.atomic import atomic_write
from compfem.errors import ConvergenceError
from compfem.execution import avoid_huge_page_stalls
from compfem.paper import machine_label
from compfem.legs import MAKEHUMAN_LEFT_LEG
from compfem.warmup import load_kernels
from study import OUT, write_study

DIAMETER_MM = 50.0
ANKLE = ("ankle", 240.0, 2.53)  # zone, leg perimeter mm, the paper's PicoPress reading kPa
CALF = ("calf", 410.0, 1.95)
KINDS = {  # kind: (its free parameter's scene key, unit, the scan it is identified from)
    "rigid": ("thickness_mm", "mm", (0.0, 0.5, 1.0, 2.0, 4.0)),
    "bladder": ("air_volume_ml", "ml", (1.0, 2.0)),
}
MAKEHUMAN_CALF_MM = 380.0  # point C of the shipped leg (its README)


def scene(zone_name, perimeter_mm):
    """The paper's zone as a 100 mm section (room for the probe with a margin) and its leg."""
    paper = cf.Fabric.paper(zone_name)
    z = paper.zone
    zone = cf.Zone(z.initial_perimeter_mm, z.course_density_per_mm, length_mm=100.0, thickness_mm=z.thickness_mm,
                   helices=z.helices, name=zone_name)
    return cf.Fabric(zone, shell=paper.shell, yarn=paper.yarn), cf.Cylinder(perimeter_mm)


def probe(kind, value, angle_deg=0.0):
    return cf.Probe(kind=kind, diameter_mm=DIAMETER_MM, angle_deg=angle_deg, **{KINDS[kind][0]: value})


def reading_kpa(fabric, leg, kind, value, angle_deg=0.0):
    """The probe's reading (kPa) and the result; rtol 1e-6 (validation/out/tolerances.md: tolerances
    from 1e-5 to 1e-10 change the band mean by less than 1e-8; on the calf with a lens Newton stalled at
    1.2e-7 against the default 1e-8)."""
    res = cf.solve(fabric, probe(kind, value, angle_deg).on(leg, fabric), extrapolate="linear", rtol=1e-6)
    print(f"{kind} {fabric.zone.name} {KINDS[kind][0]} = {value:.3f} at {angle_deg:.0f} deg: reading "
          f"{res.probe_reading_kpa:.4f} kPa", flush=True)
    return res.probe_reading_kpa, res


def pressure_over_footprint_kpa(result, probed_leg):
    """The pressure without a probe over the nodes a probe's footprint would cover (kPa)."""
    over = probed_leg.footprint(result.positions_mm)
    return float(np.sum((result.contact_pressure_kpa * result.nodal_area_mm2)[over]) / np.sum(result.nodal_area_mm2[over]))


def identify(kind, fabric, leg, target_kpa):
    """(the parameter that reads target_kpa on `leg`, all (parameter, reading) points) or (None, points)."""
    points = [(v, reading_kpa(fabric, leg, kind, v)[0]) for v in KINDS[kind][2]]
    bracket = next(((a, b) for a, b in zip(points, points[1:]) if (a[1] - target_kpa) * (b[1] - target_kpa) <= 0), None)
    if bracket is None:
        return None, points
    (v0, f0), (v1, f1) = ((v, r - target_kpa) for v, r in bracket)
    side = 0
    for _ in range(8):  # Illinois regula falsi inside the bracket
        v = v1 - f1 * (v1 - v0) / (f1 - f0)
        r = reading_kpa(fabric, leg, kind, v)[0]
        points.append((v, r))
        f = r - target_kpa
        if abs(f / target_kpa) < 1e-3:
            break
        if f * f1 > 0:
            v1, f1, f0 = v, f, f0 * (0.5 if side == 1 else 1.0)
            side = 1
        else:
            v0, f0, f1 = v, f, f1 * (0.5 if side == -1 else 1.0)
            side = -1
    return points[-1][0], points


def facing_deg(scan, direction):
    """The angle (deg) in a scanned leg's own frame that faces `direction` of the frame it was given in
    (the shipped leg: the shin faces -y, the toes' way)."""
    local = scan.rotation.T @ np.asarray(direction, float)
    return math.degrees(math.atan2(local[1], local[0]))


def position_legs():
    """(name, fabric, leg, [(place, angle deg)]) of the position study."""
    ankle, _ = scene(*ANKLE[:2])
    calf, _ = scene(*CALF[:2])
    scan = cf.ScannedLeg.from_file(MAKEHUMAN_LEFT_LEG, fabric_centre_height_mm=MAKEHUMAN_CALF_MM)
    return [("ellipse 1.3, ankle 240 mm", ankle, cf.EllipticCylinder(ANKLE[1], 1.3),
             [("curved end", 0.0), ("flat side", 90.0)]),
            (f"MakeHuman calf at z = {MAKEHUMAN_CALF_MM:g} mm", calf, scan,
             [("shin", facing_deg(scan, (0, -1, 0))), ("back of the calf", facing_deg(scan, (0, 1, 0)))])]


def section_curvature_per_mm(leg, angle_deg, height_mm):
    """The leg section's curvature (1/mm) at an angle (deg) and height (mm on the leg)."""
    return float(leg.curvature_per_mm(np.array([math.radians(angle_deg)]), np.array([height_mm]))[0])


def position_study(kind, value):
    """The reading with the identified probe at two places of different curvature: the 1.3-elliptic
    ankle of 240 mm girth (the flat side, 90 deg, against the curved end, 0 deg) and the MakeHuman calf
    at point C (the shin against the back of the calf); each against the pressure without the probe over
    the same nodes. A list of rows (a solve that does not converge is a row saying so)."""
    rows = []
    for leg_name, fabric, leg, places in position_legs():
        try:
            plain = cf.solve(fabric, leg, model="full", extrapolate="linear", rtol=1e-6)
        except ConvergenceError as exc:
            rows += [{"kind": kind, "leg": leg_name, "place": p, "failure": str(exc)} for p, _ in places]
            continue
        for place, angle in places:
            probed = probe(kind, value, angle).on(leg, fabric)
            row = {"kind": kind, "leg": leg_name, "place": place, "angle_deg": angle,
                   "curvature_per_mm": section_curvature_per_mm(leg, angle, probed.probe.height_mm),
                   "without_probe_kpa": pressure_over_footprint_kpa(plain, probed),
                   "band_mean_without_kpa": plain.mean_pressure_kpa}
            try:
                row["reading_kpa"] = reading_kpa(fabric, leg, kind, value, angle)[0]
            except ConvergenceError as exc:
                row["failure"] = str(exc)
            rows.append(row)
    return rows


def main(kinds=tuple(KINDS), ankle_only=False):
    """Solve the study for `kinds` (the other kinds' rows kept from probe.json) and write its report;
    ankle_only: only the identification on the ankle (no calf prediction, no position study)."""
    avoid_huge_page_stalls()
    load_kernels()
    ankle, ankle_leg = scene(*ANKLE[:2])
    calf, calf_leg = scene(*CALF[:2])
    without = {name: cf.solve(f, leg, model="full", extrapolate="linear", rtol=1e-6).mean_pressure_kpa
               for name, f, leg in (("ankle", ankle, ankle_leg), ("calf", calf, calf_leg))
               if name == "ankle" or not ankle_only}
    stored = json.loads((OUT / "probe.json").read_text()) if set(kinds) != set(KINDS) else None
    summary, rows, positions = {"machine": machine_label()}, [], []
    for kind, (key, unit, _) in KINDS.items():
        if kind not in kinds:  # kept as stored, with the machine it ran on
            summary[kind] = {**stored[kind], "machine": stored[kind].get("machine", stored["machine"])}
            rows += [r for r in stored["rows"] if r["kind"] == kind]
            positions += [p for p in stored["positions"] if p["kind"] == kind]
            continue
        value, points = identify(kind, ankle, ankle_leg, ANKLE[2])
        row = {"kind": kind, key: value, "ankle_without_probe_kpa": without["ankle"], "calf_without_probe_kpa":
               without.get("calf"), "calf_measured_kpa": CALF[2], "readings": sorted(points),
               "identification_solves": len(points)}
        if value is None:
            row["failure"] = f"no {key} in the scan {KINDS[kind][2]} reads the ankle's {ANKLE[2]} kPa"
        else:
            (va, ra), (vb, rb) = sorted(points[-2:])
            row.update(ankle_reading_kpa=points[-1][1], reading_per_unit_kpa=(rb - ra) / (vb - va))
            if ankle_only:
                row["not_run"] = "the calf prediction and the position study (run with --ankle-only)"
                rows.append(row)
                summary[kind] = {key: value, "calf_prediction_kpa": None, "calf_error": None,
                                 "machine": summary["machine"]}
                continue
            try:
                row["calf_prediction_kpa"] = reading_kpa(calf, calf_leg, kind, value)[0]
                row["calf_error"] = row["calf_prediction_kpa"] / CALF[2] - 1
            except ConvergenceError as exc:  # reported as such: never a number
                row["failure"] = f"calf: {exc}"
            positions += position_study(kind, value)
        rows.append(row)
        summary[kind] = {key: value, "calf_prediction_kpa": row.get("calf_prediction_kpa"),
                         "calf_error": row.get("calf_error"), "machine": summary["machine"]}
    atomic_write(OUT / "probe.json", json.dumps({**summary, "rows": rows, "positions": positions}, indent=2))
    report()


def report():
    """validation/out/probe.md and probe.png from probe.json (the stored rows: no solve)."""
    stored = json.loads((OUT / "probe.json").read_text())
    rows, positions = stored["rows"], stored["positions"]
    source = {place: next(r for r in rows if r.get(f"{place}_without_probe_kpa")) for place in ("ankle", "calf")}
    without = {place: r[f"{place}_without_probe_kpa"] for place, r in source.items()}
    calf_from = "" if source["calf"] is rows[0] else f" (the calf's with the {source['calf']['kind']} rows)"
    legs = {name: (leg, fabric) for name, fabric, leg, _ in position_legs()}
    for p in positions:  # the section's curvature where the probe sits (cheap: no solve)
        if "angle_deg" in p:
            leg, fabric = legs[p["leg"]]
            height = probe(p["kind"], stored[p["kind"]][KINDS[p["kind"]][0]], p["angle_deg"]).on(leg, fabric).probe.height_mm
            p["curvature_per_mm"] = section_curvature_per_mm(leg, p["angle_deg"], height)
    lines = [f"Probe {DIAMETER_MM:g} mm across at the middle of a 100 mm section of the paper's zone, shipped yarn "
             f"curve; its free parameter identified on the ankle at {ANKLE[1]:g} mm ({ANKLE[2]} kPa), the calf at "
             f"{CALF[1]:g} mm predicted ({CALF[2]} kPa measured). Without a probe the FE reads the ankle "
             f"{without['ankle']:.4f} kPa and the calf {without['calf']:.4f} kPa ({without['calf'] / CALF[2] - 1:+.1%})"
             f"{calf_from}.", "",
             "| kind | identified | ankle reading kPa | calf prediction kPa | calf measured | prediction error | "
             "reading per unit kPa | solves |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        key, unit, _ = KINDS[r["kind"]]
        ident = "-" if r[key] is None else f"{key} {r[key]:.3f} {unit}"
        calf_text = (f"{r['calf_prediction_kpa']:.4f} | {CALF[2]} | {r['calf_error']:+.1%}" if "calf_error" in r
                     else f"not run | {CALF[2]} | -" if "not_run" in r else f"did not converge | {CALF[2]} | -")
        lines.append(f"| {r['kind']} | {ident} | {r.get('ankle_reading_kpa', float('nan')):.4f} | {calf_text} | "
                     f"{r.get('reading_per_unit_kpa', float('nan')):.4f} per {unit} | {r['identification_solves']} |")
    for r in rows:
        lines += ["", f"{r['kind']}: ankle readings ({KINDS[r['kind']][1]}, kPa): "
                  + ", ".join(f"({v:.3f}, {p:.4f})" for v, p in r["readings"])]
        if "failure" in r:
            lines.append(f"{r['kind']}: {r['failure']}")
        if "not_run" in r:
            lines.append(f"{r['kind']}: not run: {r['not_run']}")
    lines += ["", "Position (the identified probe; without: the pressure without the probe over the same nodes):", "",
              "| kind | leg | place | curvature 1/mm | reading kPa | without probe kPa | reading / without |",
              "|---|---|---|---|---|---|---|"]
    for p in positions:
        if "reading_kpa" in p:
            lines.append(f"| {p['kind']} | {p['leg']} | {p['place']} | {p['curvature_per_mm']:.4f} | {p['reading_kpa']:.4f} | "
                         f"{p['without_probe_kpa']:.4f} | {p['reading_kpa'] / p['without_probe_kpa']:.3f} |")
        else:
            curvature = f"{p['curvature_per_mm']:.4f}" if "curvature_per_mm" in p else "-"
            without_text = f"{p['without_probe_kpa']:.4f}" if "without_probe_kpa" in p else "-"
            lines.append(f"| {p['kind']} | {p['leg']} | {p['place']} | {curvature} | did not converge | {without_text} | - |")
    failures = [p for p in positions if "failure" in p]
    if failures:
        lines += ["", "Not converged (reported as such, no reading):"]
        lines += [f"- {p['kind']} probe, {p['leg']}, {p['place']}: {p['failure']}" for p in failures]
    machines = {kind: stored[kind].get("machine", stored["machine"]) for kind in KINDS if kind in stored}
    machine = (stored["machine"] if len(set(machines.values())) <= 1
               else "; ".join(f"{kind} rows on {m}" for kind, m in machines.items()))
    write_study("probe", lines, rows + positions, machine=machine)
    atomic_write(OUT / "probe.json", json.dumps({**stored, "positions": positions}, indent=2))
    plot(rows, stored)


def plot(rows, stored):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(rows), figsize=(5 * len(rows), 4))
    for ax, r in zip(np.atleast_1d(axes), rows):
        key, unit, _ = KINDS[r["kind"]]
        v, p = np.array(r["readings"]).T
        ax.plot(v, p, "o-", label=f"ankle {ANKLE[1]:g} mm: reading")
        ax.axhline(ANKLE[2], ls="--", color="C0", lw=0.8, label=f"ankle PicoPress {ANKLE[2]} kPa")
        ax.axhline(r["ankle_without_probe_kpa"], ls=":", color="C0", lw=0.8, label="ankle without probe")
        if "calf_prediction_kpa" in r:
            ax.plot([r[key]], [r["calf_prediction_kpa"]], "s", color="C1",
                    label=f"calf {CALF[1]:g} mm predicted ({r['calf_prediction_kpa']:.3f} kPa)")
        ax.axhline(CALF[2], ls="--", color="C1", lw=0.8, label=f"calf PicoPress {CALF[2]} kPa")
        ax.set_xlabel(f"{key.rsplit('_', 1)[0].replace('_', ' ')} ({unit})")
        ax.set_ylabel("probe reading (kPa)")
        ax.set_title(f"{r['kind']} probe {DIAMETER_MM:g} mm ({stored[r['kind']].get('machine', stored['machine'])})",
                     fontsize=8)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "probe.png", dpi=120)


if __name__ == "__main__":
    import sys

    if "--report-only" in sys.argv:
        report()
    else:
        main(tuple(sys.argv[sys.argv.index("--kind") + 1].split(",")) if "--kind" in sys.argv else tuple(KINDS),
             ankle_only="--ankle-only" in sys.argv)
