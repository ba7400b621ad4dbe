"""Matplotlib figures of sweeps and continuation paths (PNG, headless)."""

import numpy as np

from .knit import PAPER_FE_KPA, PAPER_PERIMETERS_MM, PAPER_ZONES
from . import standards
from .standards import standard as standard_of
from .units import kpa_to_mmhg, mmhg_to_kpa


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _class_bands(ax, standard):
    """Shade the compression-class bands of the standard with key `standard` (kPa) behind the curves."""
    colours = ("#e8f4e8", "#fff4dc", "#fde6e6", "#ece6f6")
    top = ax.get_ylim()[1]
    for (name, (lo, hi)), c in zip(standard_of(standard).classes_mmhg.items(), colours):
        lo_k, hi_k = mmhg_to_kpa(lo), mmhg_to_kpa(hi) if hi is not None else max(top, mmhg_to_kpa(lo) * 1.2)
        if lo_k < top:
            ax.axhspan(lo_k, min(hi_k, top), color=c, zorder=0)
            ax.text(ax.get_xlim()[0], min(0.5 * (lo_k + hi_k), top), f" class {name}", va="center", fontsize=7,
                    color="0.4")
    ax.set_ylim(top=top)


def sweep_plot(sweep_result, path, *, standard=None):
    """Pressure (kPa, mmHg axis) against leg perimeter: FE band mean with its std, the exact hoop
    balance from the same inputs, the paper's FE points for a paper zone, and the class bands of `standard`
    (default standards.DEFAULT_STANDARD)."""
    plt = _pyplot()
    standard = standard or standards.DEFAULT_STANDARD
    rows = [r for r in sweep_result.rows if r["converged"]]
    order = np.argsort([r["perimeter_mm"] for r in rows])
    rows = [rows[k] for k in order]
    P = np.array([r["perimeter_mm"] for r in rows])
    fe = np.array([r["mean_pressure_kpa"] for r in rows])
    std = np.array([r["std_pressure_kpa"] for r in rows])
    lap = np.array([r["laplace_pressure_kpa"] if r["contact"] else 0.0 for r in rows])
    fig, ax = plt.subplots(figsize=(8, 5))
    ax.errorbar(P, fe, yerr=std, fmt="o", ms=5, mfc="none", capsize=2, color="C0", zorder=3,
                label="compfem FE (band mean ± std)")
    # the hoop balance is drawn over the FE points: on a cylinder the two coincide
    ax.plot(P, lap, "-", color="k", lw=1, zorder=4, label="Laplace (exact hoop balance)")
    unstable = [r["perimeter_mm"] for r in rows if r["uniform_state_stable"] is False]
    if unstable:
        ax.axvspan(min(unstable), max(unstable), color="r", alpha=0.1, label="hoop tangent < 0 (bifurcation)")
    zone = sweep_result.fabric.zone
    if PAPER_ZONES.get(zone.name) == zone:
        ax.plot(PAPER_PERIMETERS_MM[zone.name], PAPER_FE_KPA[zone.name], "s", color="C3", label="paper FE (Table 3)")
    ax.set_xlabel("leg perimeter (mm)")
    ax.set_ylabel("interface pressure (kPa)")
    ax.set_ylim(0, 1.25 * max(float(np.max(lap, initial=0)), float(np.max(fe, initial=0)), 0.5))
    _class_bands(ax, standard)
    secondary = ax.secondary_yaxis("right", functions=(kpa_to_mmhg, mmhg_to_kpa))
    secondary.set_ylabel("mmHg")
    ax.set_title(f"{zone.name}: P0 {zone.initial_perimeter_mm:g} mm, Cd {zone.course_density_per_mm:g} /mm"
                 f" (bands: {standard_of(standard).name})", fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def slide_plot(history, path, *, static_pressure_kpa=None):
    """Explicit slide: energies (log), band-mean pressure and pull position / force against time."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    t = history.time_s
    ax = axes[0]
    ax.semilogy(t, np.maximum(history.internal_energy_nmm, 1e-30), label="strain energy")
    ax.semilogy(t, np.maximum(history.kinetic_energy_nmm, 1e-30), label="kinetic energy")
    ax.set_ylabel("energy (N mm)")
    ax.legend(fontsize=8)
    ax = axes[1]
    ax.plot(t, history.band_pressure_kpa, label="explicit, central band")
    if static_pressure_kpa is not None:
        ax.axhline(static_pressure_kpa, color="k", ls="--", lw=0.8, label="static equilibrium")
    ax.set_ylabel("band mean pressure (kPa)")
    ax.legend(fontsize=8)
    ax = axes[2]
    ax.plot(t, history.pull_mm, color="C2")
    ax.set_ylabel("pull (mm)", color="C2")
    twin = ax.twinx()
    twin.plot(t, history.pull_force_n, color="C3", lw=0.8)
    twin.set_ylabel("pull force (N)", color="C3")
    ax.set_xlabel("time (s)")
    for ax in axes:
        ax.axvline(history.pull_end_s, color="0.6", lw=0.8, ls=":")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
