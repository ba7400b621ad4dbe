"""compfem against CalculiX (a peer where no closed form exists), through the decks of compfem.deck.

Cases (issue 33's targets):
  0. cylinder-driven: the paper ankle (SVK, linear yarn) on a 230 mm cylinder, the deck's leg_model="driven"
     (no contact: the fabric's radial DOFs prescribed to the leg's radius, their reactions the contact forces):
     band mean within 0.5 %; checks the fabric, the yarns and the reading, not CalculiX's contact;
  1. the paper ankle (SVK, linear yarn) on a 230 mm cylinder, the growing leg and contact: band mean within 0.5 %
     (`cylinder`: the paper's 50 mm tube; `cylinder-14mm`: the same knit 14 mm long, both codes, for ccx's time);
  2. the same on a 1.3 ellipse of perimeter 230 mm: band mean within 2 %, local pressure at the section's
     ends (x axis) and flats (y axis) within 5 % (`ellipse`, `ellipse-14mm`);
  3. the two-zone paper stocking (SVK) on its profile: points B and C within 2 %.
Rows are kept in validation/out/peer_calculix.json, so a run of one case (--only) keeps the others' rows.
Each case: the scene's deck written, `ccx deck` run in its folder (OMP_NUM_THREADS=1, a wall-time limit per
case), its results read back (cf.read_deck_result) beside compfem's own solve of the same scene, both run
times on this machine, the difference maps exported. A case ccx does not finish is reported as such, with
its last converged load fraction: never a number that was not measured.

Run:  python validation/peer_calculix.py [--limit-s 3600] [--only cylinder-driven|cylinder|ellipse|stocking]
      (writes validation/out/peer_calculix.md and validation/out/peer_calculix/<case>/)
"""

import argparse
import json
from dataclasses import replace
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import compfem as cf
from compfem import gallery
from compfem.atomic import atomic_write
from compfem.paper import machine_label
from compfem.knit import paper_zone
from compfem.scene import Scene

OUT = Path(__file__).resolve().parent / "out"
SVK = cf.SaintVenantKirchhoff(0.02, 0.1)
LINEAR_YARN = cf.YarnCurve.linear(0.08, max_strain=2.0)


def scenes():
    ankle = cf.Fabric.paper("ankle", shell=SVK, yarn=LINEAR_YARN)
    short = cf.Fabric(replace(paper_zone("ankle"), length_mm=14.0), shell=SVK, yarn=LINEAR_YARN)
    stocking = gallery.paper_stocking()
    stocking = cf.Stocking([cf.StockingZone(z.name, z.start_height_mm, z.end_height_mm, z.initial_perimeter_mm,
                                            z.course_density_per_mm, shell=SVK) for z in stocking.zones])
    profile = cf.LegProfile((60, 120, 330, 450), (240, 230, 370, 360))
    small = gallery.small_tube(shell=SVK, yarn=LINEAR_YARN)
    return {"small-tube": (Scene(small, cf.Cylinder(50.0)), None),
            "cylinder-driven": (Scene(ankle, cf.Cylinder(230.0)), 0.5),
            "cylinder": (Scene(ankle, cf.Cylinder(230.0)), 0.5),
            "cylinder-14mm": (Scene(short, cf.Cylinder(230.0)), 0.5),
            "ellipse": (Scene(ankle, cf.EllipticCylinder(230.0, 1.3)), 2.0),
            "ellipse-14mm": (Scene(short, cf.EllipticCylinder(230.0, 1.3)), 2.0),
            "stocking": (Scene(stocking, profile, points_mm={"B": 120.0, "C": 330.0}), 2.0)}


def ccx_version():
    found = subprocess.run(["ccx", "-v"], capture_output=True, text=True)
    return " ".join(found.stdout.split()) or "unknown"


def history(folder):
    """(increments, Newton iterations) of the converged increments in deck.sta."""
    rows = [line.split() for line in (folder / "deck.sta").read_text().splitlines()[2:]] if (folder / "deck.sta").exists() else []
    done = [r for r in rows if len(r) >= 7 and not r[2].endswith("U")]
    return len(done), sum(int(r[3]) for r in done)


def last_fraction(folder):
    """The last converged load fraction in deck.sta (0 if none)."""
    rows = [line.split() for line in (folder / "deck.sta").read_text().splitlines()[2:]] if (folder / "deck.sta").exists() else []
    done = [float(r[4]) for r in rows if len(r) >= 7 and not r[2].endswith("U")]
    return max(done, default=0.0)


def local_at(result, angles_deg):
    """The band's local pressure (kPa) nearest each angle round the leg (deg from its x axis)."""
    band = np.flatnonzero(result.band_mask)
    x = result.positions_mm[band]
    angle = np.degrees(np.arctan2(x[:, 1], x[:, 0])) % 360
    out = {}
    for a in angles_deg:
        near = np.abs((angle - a + 180) % 360 - 180) < 3.0
        out[a] = float(np.average(result.local_pressure[band][near], weights=result.nodal_area_mm2[band][near]))
    return out


def _deck_text(folder):
    """deck.inp without its comment lines (the header's time stamps)."""
    return "".join(line for line in (folder / "deck.inp").read_text().splitlines(True) if not line.startswith("**"))


def run_ccx(name, scene, folder, limit_s, reuse):
    """The case's deck written and run by ccx in `folder`: {ccx_s, status, load}, kept in folder/ccx_run.json. With
    reuse, a folder whose deck is the one this scene writes now and whose ccx run this script recorded is read
    again, not rerun (its time is that run's)."""
    record = folder / "ccx_run.json"
    if reuse and record.is_file():
        fresh = Path(tempfile.mkdtemp(prefix="deck-")) / "d"
        cf.write_deck(scene, fresh, leg_model="driven" if name.endswith("-driven") else "contact")
        same = _deck_text(fresh) == _deck_text(folder)
        shutil.rmtree(fresh.parent)
        if same:
            return json.loads(record.read_text())
    shutil.rmtree(folder, ignore_errors=True)
    folder.parent.mkdir(parents=True, exist_ok=True)
    cf.write_deck(scene, folder, leg_model="driven" if name.endswith("-driven") else "contact")
    load = os.getloadavg()[0]
    t = time.perf_counter()
    try:
        subprocess.run(["ccx", "deck"], cwd=folder, capture_output=True, timeout=limit_s,
                       env={**os.environ, "OMP_NUM_THREADS": "1"})
        status = "finished" if (folder / "deck.frd").is_file() else "ccx stopped without results"
    except subprocess.TimeoutExpired:
        status = f"stopped at the {limit_s:.0f} s limit"
    run = {"ccx_s": time.perf_counter() - t, "status": status, "load": load}
    atomic_write(record, json.dumps(run))
    return run


def run_case(name, scene, tolerance, limit_s, reuse=False):
    folder = OUT / "peer_calculix" / name
    run = run_ccx(name, scene, folder, limit_s, reuse)
    fraction = last_fraction(folder)
    increments, iterations = history(folder)
    row = {"case": name, **run, "fraction": fraction, "tolerance": tolerance, "increments": increments,
           "iterations": iterations, "nodes": json.loads((folder / "deck.json").read_text())["nodes"]}
    t = time.perf_counter()
    own = cf.solve(scene)
    row["compfem_s"] = time.perf_counter() - t
    row["compfem_kpa"] = own.mean_pressure_kpa
    if fraction < 1.0 - 1e-9:
        row["status"] += f"; ccx reached load fraction {fraction:.3g} of 1 (not converged to the leg)"
        return row
    read = cf.read_deck_result(folder, compare=False)
    peer = read["result"]
    row["cpress_kpa"] = peer.mean_pressure_kpa  # CalculiX's CPRESS on the inner face, as a force on compfem's area
    row["cpress_diff_percent"] = 100 * (peer.mean_pressure_kpa / own.mean_pressure_kpa - 1)
    if read.get("reaction_total_force_n") is not None:
        # the leg nodes' reactions: CalculiX's own equilibrium (CPRESS only samples it)
        own_total = float(np.sum(own.contact_pressure_kpa * own.nodal_area_mm2)) * 1e-3
        row["total_force_n"] = (read["reaction_total_force_n"], own_total,
                                100 * (read["reaction_total_force_n"] / own_total - 1))
    reaction = read.get("reaction_mean_pressure_kpa")
    row["ccx_kpa"] = reaction if reaction is not None and not name.startswith("small") else peer.mean_pressure_kpa
    row["band_from"] = "CPRESS" if row["ccx_kpa"] == peer.mean_pressure_kpa else "reactions"
    row["diff_percent"] = 100 * (row["ccx_kpa"] / own.mean_pressure_kpa - 1)
    if name.startswith("ellipse"):
        ends, flats = local_at(peer, (0, 180)), local_at(peer, (90, 270))
        own_ends, own_flats = local_at(own, (0, 180)), local_at(own, (90, 270))
        row["local"] = {f"{a} deg": (v, o, 100 * (v / o - 1)) for d, od in ((ends, own_ends), (flats, own_flats))
                        for (a, v), o in zip(d.items(), od.values())}
    if name == "stocking":
        peer_points, own_points = peer.points(), own.points()
        row["points"] = {k: (peer_points[k]["mean_pressure_kpa"], own_points[k]["mean_pressure_kpa"],
                             100 * (peer_points[k]["mean_pressure_kpa"] / own_points[k]["mean_pressure_kpa"] - 1))
                         for k in ("B", "C")}
    from compfem.deck import difference_result

    compared = {**read, "compfem": own, "local_difference_kpa": peer.local_pressure - own.local_pressure}
    difference_result(compared).export(folder / "difference", overwrite=True)
    maps = OUT / "peer_calculix_maps"  # kept in the repository (the run folders are not)
    maps.mkdir(exist_ok=True)
    row["maps"] = []
    for png in sorted((folder / "difference").glob("*.png")):
        shutil.copyfile(png, maps / f"{name}_difference_{png.name}")
        row["maps"].append(f"peer_calculix_maps/{name}_difference_{png.name}")
    return row


NOTES = """
## How each CalculiX band mean is read

- "reactions" (the cylinder and ellipse rows): the leg layer's nodes are all prescribed, so their reactions are
  the contact forces of CalculiX's own equilibrium; the band mean is their normal part over the outer face's
  area, each leg row weighted by the share of its height interval within the band's heights (compfem's
  trapezoid ends, averaged over the columns; `compfem.deck.leg_reactions`). The whole tube's normal force is
  their sum, beside compfem's sum of pressure x area. On the 14 mm knit the band (10 mm of material Z along the
  helix) holds every node of the tube: the band mean is then the whole tube's reaction force over the band's
  area on CalculiX's positions. (Weighting the leg rows by their share of the band's heights there read -1.46 %
  on the cylinder: the tube's edge courses' force, which CalculiX's contact spreads onto leg rows past the
  band's heights, was left out.)
- "CPRESS" (the small tube's row, and the extra line of the others): CalculiX's contact pressure on the expanded
  shell's inner face (OUTPUT=3D), each node the mean of its copies, as a force on compfem's area on the leg. It
  samples the equilibrium: the small tube's two runs of one state (yarn forces equal to 6 digits, the same
  midsurface radius) read +1.40 % (increments of 0.1) and -3.00 % (0.2-0.25), their whole-tube force 1.365 and
  1.306 N against the reactions' 1.349 and compfem's 1.346 N.

## What CalculiX 2.20 does with these decks (measured while making the contact converge)

- With the contact open at the start (the leg at 0.97 of the relaxed tube's radius, as the first deck had it),
  the contact deck did not converge (the paper ankle reached load fraction 0.02 in 600 s). With the leg's
  outer face starting 0.3 x the penalty's design penetration past the relaxed fabric's inner face (contact
  closed all round from the first iteration; the ellipse's leg starts as that circle and goes to its section on
  straight lines), the small tube converges in 5 increments (35 Newton iterations).
- The membrane's thickness: CalculiX expands M3D4 into a brick of the 3D law, and the contact pressure squeezes
  it (p/E: 17 % at 3.4 kPa on E 20 kPa). With the isotropic *ELASTIC card the small tube's midsurface ended at
  radius 7.65-8.07 mm (the leg's 7.958) and its CPRESS band mean read -6.98 %; with the orthotropic card in a
  cylindrical orientation (radial modulus 1000 E, uncoupled: the in-plane plane-stress law unchanged) at
  7.957-7.976 mm. Abaqus's M3D4 is a plane-stress membrane and keeps the isotropic card.
- Node-to-surface contact (the same deck, TYPE=NODE TO SURFACE) stalled at load fraction 0.876 (increments
  cut to 2e-4) within 200 s on the small tube. *CONTROLS, PARAMETERS=FIELD with 1e-4, 1e-4 changed neither the
  iterations nor the result.
- The cost: the 14 mm ankle knit (4776 fabric nodes, 16926 leg nodes) spent 124 s before its first iteration
  and 50-80 s per Newton iteration under a load average of 8-10 on the 2 cores (the rows' times: 32 iterations
  in 20-22 min); the paper's 50 mm ankle (16277 nodes) and the two-zone stocking (81594 nodes) were not run.
- A spring's force is missing from a shell node's reaction: M3D4/S4 are expanded into bricks, and the reaction
  CalculiX reports at a shell node (RF) leaves out a SPRINGA on that node (a one-element M3D4 with a SPRINGA on
  one edge, that edge's nodes displaced: RF the membrane's alone). The driven deck therefore puts the springs on
  their own nodes (tied round and axially by *EQUATION, radially prescribed alike) and reads both reactions;
  the contact deck reads the leg's reactions instead, which carry the springs' share through the contact.
- The driven small tube (`gallery.small_tube`, SVK, linear yarn, 50 mm cylinder): 6 increments of 2 Newton
  iterations, band mean 3.3779 against compfem's 3.3720 kPa (+0.18 %), under 1 s
  (`tests/test_deck.py::test_calculix_driven_small_tube`, slow).
"""


def markdown(rows):
    lines = ["# compfem against CalculiX (validation/peer_calculix.py)", "",
             "Each row: the scene's deck run by `ccx deck` (OMP_NUM_THREADS=1) and compfem's `solve` of the same scene, "
             "one after the other on the machine named, whose 1-minute load average at the ccx run's start is given "
             "(2 cores shared: the times are wall times under that load).", "",
             "| case | fabric nodes | target | compfem band mean kPa | CalculiX band mean kPa | difference % | compfem s "
             "| CalculiX s | ccx increments / iterations | load | status |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ccx = f"{r['ccx_kpa']:.4f}" if "ccx_kpa" in r else "-"
        diff = f"{r['diff_percent']:+.3f}" if "diff_percent" in r else "-"
        met = "" if "diff_percent" not in r or r["tolerance"] is None else (" (met)" if abs(r["diff_percent"]) <= r["tolerance"] else " (missed)")
        target = "-" if r["tolerance"] is None else f"{r['tolerance']:g} %"
        lines.append(f"| {r['case']} | {r.get('nodes', '-')} | {target} | {r['compfem_kpa']:.4f} | {ccx} | "
                     f"{diff}{met} | {r['compfem_s']:.1f} | {r['ccx_s']:.0f} | {r.get('increments', '-')} / "
                     f"{r.get('iterations', '-')} | {r.get('load', float('nan')):.1f} | {r['status']} |")
        extra = dict(r.get("local", {}), **r.get("points", {}))
        if "cpress_kpa" in r and r.get("band_from") == "reactions":
            extra["band mean from CPRESS"] = (r["cpress_kpa"], r["compfem_kpa"], r["cpress_diff_percent"])
        if "total_force_n" in r:
            extra["whole tube's normal force, N (reactions)"] = tuple(r["total_force_n"])
        for label, (v, o, d) in extra.items():
            lines.append(f"|   {label} | | | {o:.4f} | {v:.4f} | {d:+.3f} | | | | | |")
    maps = [m for r in rows for m in r.get("maps", [])]
    if maps:
        lines += ["", "Difference maps (local pressure, CalculiX - compfem, kPa, on CalculiX's positions): "
                  + ", ".join(f"[{Path(m).name}]({m})" for m in maps)]
    machines = sorted({(r.get("machine", "?"), r.get("versions", "?")) for r in rows})
    lines += [""] + [f"machine: {m}; {v}" for m, v in machines]
    return "\n".join(lines) + "\n" + NOTES


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit-s", type=float, default=3600.0, help="wall-time limit of each ccx run (s)")
    parser.add_argument("--only", choices=list(scenes()), action="append")
    parser.add_argument("--reuse", action="store_true",
                        help="read a case's finished ccx run again (same deck, recorded by this script) instead of rerunning")
    args = parser.parse_args(argv)
    if shutil.which("ccx") is None:
        sys.exit("ccx is not on PATH: apt-get install calculix-ccx")
    store = OUT / "peer_calculix.json"
    versions = f"CalculiX: {ccx_version()}; compfem {cf.__version__}"
    done = {name: {**run_case(name, scene, tol, args.limit_s, args.reuse), "machine": machine_label(), "versions": versions}
            for name, (scene, tol) in scenes().items() if not args.only or name in args.only}
    kept = {r["case"]: r for r in json.loads(store.read_text())} if store.is_file() else {}  # read late: runs in parallel
    kept.update(done)
    rows = [kept[name] for name in scenes() if name in kept]
    atomic_write(store, json.dumps(rows, indent=1))
    text = markdown(rows)
    atomic_write(OUT / "peer_calculix.md", text)
    print(text)


if __name__ == "__main__":
    main()
