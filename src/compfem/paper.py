"""The source paper's cases and reference values, and a runner that reproduces its Tables 3 and 4."""

import json
import platform
import time

from .atomic import atomic_figure, atomic_write
from .knit import PAPER_FE_KPA, PAPER_PERIMETERS_MM  # Table 3 stays importable from here
from .legs import Cylinder
from .model import Fabric
from .solvers.static import solve

LEVELS = ("minimal", "average", "maximal")
#: Table 4 references recovered as P_FE + AE (kPa); PicoPress only at the maximal perimeter.
PAPER_LAPLACE_KPA = {"ankle": (2.19, 2.32, 2.41), "calf": (1.43, 1.65, 1.96)}
PAPER_PICOPRESS_KPA = {"ankle": 2.53, "calf": 1.95}
#: The yarn curve was identified on these levels; "average" is held out.
CALIBRATION_LEVELS = ("minimal", "maximal")


def machine_label():
    """A short description of the machine, for labelling measured figures."""
    import os

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def interpolated_calibration_kpa(zone, perimeter_mm):
    """Table 3's FE pressure at `perimeter_mm` interpolated linearly between the zone's two calibration
    perimeters: the baseline a held-out prediction has to beat."""
    (lo, hi) = (PAPER_PERIMETERS_MM[zone][LEVELS.index(level)] for level in CALIBRATION_LEVELS)
    (p_lo, p_hi) = (PAPER_FE_KPA[zone][LEVELS.index(level)] for level in CALIBRATION_LEVELS)
    return p_lo + (p_hi - p_lo) * (perimeter_mm - lo) / (hi - lo)


def paper_row(zone, k, res):
    """One row of Tables 3-4: our Result for `zone` at perimeter level k against the paper's values."""
    C = PAPER_PERIMETERS_MM[zone][k]
    level = LEVELS[k]
    ours = res.mean_pressure_kpa
    fe = PAPER_FE_KPA[zone][k]
    lap = PAPER_LAPLACE_KPA[zone][k]
    pico = PAPER_PICOPRESS_KPA[zone] if level == "maximal" else None
    return {
        "zone": zone,
        "level": level,
        "perimeter_mm": C,
        "role": "calibration" if level in CALIBRATION_LEVELS else "held-out",
        "ours_kpa": ours,
        "ours_std_kpa": res.std_pressure_kpa,
        "ours_mmhg": res.mean_pressure_mmhg,
        "ours_laplace_kpa": res.laplace_pressure_kpa,
        "paper_fe_kpa": fe,
        "diff_vs_paper_fe_pct": 100 * (ours - fe) / fe,
        "interpolated_kpa": interpolated_calibration_kpa(zone, C),
        "interpolated_diff_vs_paper_fe_pct": 100 * (interpolated_calibration_kpa(zone, C) - fe) / fe,
        "paper_laplace_kpa": lap,
        "ae_laplace_kpa": abs(ours - lap),
        "pre_laplace_pct": 100 * abs(ours - lap) / lap,
        "paper_fe_pre_laplace_pct": 100 * abs(fe - lap) / lap,
        "paper_picopress_kpa": pico,
        "ae_picopress_kpa": None if pico is None else abs(ours - pico),
        "pre_picopress_pct": None if pico is None else 100 * abs(ours - pico) / pico,
        "paper_fe_pre_picopress_pct": None if pico is None else 100 * abs(fe - pico) / pico,
        "max_yarn_strain": float(res.yarn_strain.max()),
        "extrapolated": res.extrapolated,
        "newton_iterations": res.report["newton_iterations"],
        "wall_time_s": res.report["wall_time_s"],
        "n_dofs": res.report["n_dofs"],
    }


def run_paper_cases(*, progress=None, keep_results=None):
    """Solve the six paper cases; a list of row dicts with ours, the paper's values, AE and PRE.

    keep_results: a list to which each case's Result is appended (for figures).
    """
    rows = []
    for zone in ("ankle", "calf"):
        fabric = Fabric.paper(zone)
        for k, C in enumerate(PAPER_PERIMETERS_MM[zone]):
            # the free edge cells of the calf at 410 mm stretch a few yarns 2 % past the data end:
            # extrapolate linearly and flag it rather than fail (the band's yarns stay inside the data)
            res = solve(fabric, Cylinder(C), extrapolate="linear")
            row = paper_row(zone, k, res)
            rows.append(row)
            if keep_results is not None:
                keep_results.append(res)
            if progress:
                progress(row)
    return rows


def format_tables(rows):
    """Plain-text Table 3 and Table 4 side by side with the paper."""
    out = ["Table 3 - average interface pressure on the central 30 mm band (kPa)",
           f"{'zone':6s} {'level':8s} {'C mm':>5s} {'role':11s} {'ours':>6s} {'(mmHg)':>7s} {'paper FE':>8s} {'diff %':>7s} "
           f"{'Laplace(ours)':>13s} {'interp. diff %':>14s}"]
    for r in rows:
        interp = f"{r['interpolated_diff_vs_paper_fe_pct']:+14.2f}" if r["role"] == "held-out" else f"{'':14s}"
        out.append(f"{r['zone']:6s} {r['level']:8s} {r['perimeter_mm']:5.0f} {r['role']:11s} {r['ours_kpa']:6.3f} "
                   f"{r['ours_mmhg']:7.2f} {r['paper_fe_kpa']:8.2f} {r['diff_vs_paper_fe_pct']:+7.2f} "
                   f"{r['ours_laplace_kpa']:13.3f} {interp}"
                   + ("  (yarn curve extrapolated at the edges)" if r["extrapolated"] else ""))
    out += ["", "Table 4 - against the paper's Laplace (tubular tensile tests) and PicoPress references (kPa)",
            f"{'zone':6s} {'level':8s} {'ref':9s} {'value':>6s} {'AE ours':>8s} {'PRE ours %':>10s} {'PRE paper FE %':>14s}"]
    for r in rows:
        out.append(f"{r['zone']:6s} {r['level']:8s} {'Laplace':9s} {r['paper_laplace_kpa']:6.2f} {r['ae_laplace_kpa']:8.3f} "
                   f"{r['pre_laplace_pct']:10.2f} {r['paper_fe_pre_laplace_pct']:14.2f}")
        if r["paper_picopress_kpa"] is not None:
            out.append(f"{r['zone']:6s} {r['level']:8s} {'PicoPress':9s} {r['paper_picopress_kpa']:6.2f} {r['ae_picopress_kpa']:8.3f} "
                       f"{r['pre_picopress_pct']:10.2f} {r['paper_fe_pre_picopress_pct']:14.2f}")
    out += ["", "role: 'calibration' levels fixed the identified yarn curve (validation/identify_yarn.py);",
            "'held-out' levels are predictions. Laplace(ours) = exact hoop balance N/r from the same inputs.",
            "interp. diff % = Table 3 interpolated linearly between the two calibration levels, against the",
            "paper's FE: on a uniform cylinder the band mean is the hoop balance, so a held-out point tests the",
            "identified yarn curve's interpolation, and a straight line through Table 3 does about as well."]
    return "\n".join(out)


def write_outputs(rows, directory):
    """Write paper_tables.csv and paper_tables.json into `directory` (atomically)."""
    import csv
    import io
    from pathlib import Path

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    atomic_write(directory / "paper_tables.csv", buf.getvalue())
    meta = {"machine": machine_label(), "date": time.strftime("%Y-%m-%d"), "rows": rows}
    atomic_write(directory / "paper_tables.json", json.dumps(meta, indent=2))
    atomic_write(directory / "paper_tables.txt", format_tables(rows) + f"\n\nmachine: {meta['machine']}\n")


def write_figures(rows, results, directory):
    """Fig. 8-like pressure maps (2 zones x 3 perimeters, one colour scale) and Figs. 9-10-like
    comparisons with the paper's FE, Laplace and PicoPress values, as PNG files in `directory`."""
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    import pyvista as pv

    from .export import add_pressure_leg, band_colour_range, offscreen_plotter
    from .units import kpa_to_mmhg, mmhg_to_kpa

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    ranges = [band_colour_range(r)[0] for r in results]
    clim = (min(low for low, _ in ranges), max(high for _, high in ranges))  # one scale for the six maps

    def draw_maps(path):
        plotter = offscreen_plotter(shape=(2, 3), window_size=(1500, 1000))
        for k, res in enumerate(results):
            plotter.subplot(k // 3, k % 3)
            plotter.add_text(f"{res.fabric.zone.name} {res.perimeter_mm:g} mm: {res.mean_pressure_kpa:.2f} kPa = "
                             f"{res.mean_pressure_mmhg:.1f} mmHg", font_size=10)
            add_pressure_leg(plotter, res, clim_kpa=clim, scalar_bar=k == 5, bar_title="kPa")
        with pv.vtk_verbosity("off"):
            plotter.screenshot(str(path))
        plotter.close()

    atomic_figure(directory / "fig8_pressure_maps.png", draw_maps)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, zone in zip(axes, ("ankle", "calf")):
        zr = [r for r in rows if r["zone"] == zone]
        x = np.arange(len(zr))
        ax.bar(x - 0.3, [r["ours_kpa"] for r in zr], 0.2, label="compfem")
        ax.bar(x - 0.1, [r["paper_fe_kpa"] for r in zr], 0.2, label="paper FE")
        ax.bar(x + 0.1, [r["paper_laplace_kpa"] for r in zr], 0.2, label="paper Laplace")
        ax.bar(x + 0.3, [r["paper_picopress_kpa"] or 0.0 for r in zr], 0.2, label="PicoPress (max only)")
        ax.set_xticks(x, [f"{r['perimeter_mm']:.0f} mm\n({r['role']})" for r in zr])
        ax.set_ylabel("interface pressure (kPa)")
        ax.set_title(zone)
        secondary = ax.secondary_yaxis("right", functions=(kpa_to_mmhg, mmhg_to_kpa))
        secondary.set_ylabel("mmHg")
    axes[0].legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    atomic_figure(directory / "fig9_10_validation.png", lambda path: fig.savefig(path, dpi=120))
    plt.close(fig)
