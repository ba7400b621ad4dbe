"""Sweeps of leg perimeter: one equilibrium per perimeter, each continued from the previous one."""

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from .errors import ConvergenceError, InputError, check_positive
from .laplace import uniform_state
from .legs import Cylinder
from .solvers.options import solver_options
from .solvers.static import EquilibriumPath
from .standards import DEFAULT_STANDARD, compression_class

ROW_KEYS = ("perimeter_mm", "mean_pressure_kpa", "mean_pressure_mmhg", "std_pressure_kpa", "laplace_pressure_kpa",
            "contact", "converged", "extrapolated", "hoop_strain", "max_yarn_strain", "hoop_tangent_n_per_mm",
            "uniform_state_stable", "negative_eigenvalues", "compression_class", "newton_iterations", "wall_time_s", "message")


def parse_perimeters(text):
    """Leg perimeters (mm) from a comma list whose items are values or start:stop:step ranges
    (stop included): '200:300:5', '220,230,240', '140,150,160:200:10'."""
    values = []
    for item in str(text).split(","):
        item = item.strip()
        if not item:
            continue
        try:
            parts = [float(p) for p in item.split(":")]
        except ValueError:
            raise InputError(f"--perimeters {text!r}: {item!r} is neither a value nor start:stop:step (mm)") from None
        if len(parts) == 1:
            values += parts
            continue
        if len(parts) != 3:
            raise InputError(f"--perimeters {text!r}: a range is start:stop:step, got {item!r}")
        start, stop, step = parts
        if not all(math.isfinite(v) for v in parts) or step == 0 or (stop - start) * step < 0:
            raise InputError(f"--perimeters {item}: step must be finite, non-zero and point from start to stop")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if len(values) + n > 10000:
            raise InputError(f"--perimeters {text}: more than 10000 points")
        values += [start + k * step for k in range(n)]
    if not values:
        raise InputError("--perimeters: no perimeter given")
    return [check_positive("leg perimeter_mm", v, upper=1e4, unit="mm") for v in values]


def hoop_tangent_n_per_mm(fabric, perimeter_mm, *, free_z=False, extrapolate=None, offset_mm=0.0):
    """dN/dlambda of the exact uniform state (N/mm). Negative: under a prescribed leg the uniform
    hoop strain is unstable (it can localise round the frictionless leg), a bifurcation."""
    lam_step = 1e-4
    C = perimeter_mm
    dC = lam_step * fabric.zone.initial_perimeter_mm
    lo, hi = (uniform_state(fabric, c, free_z=free_z, extrapolate=extrapolate or "linear", offset_mm=offset_mm)
              for c in (C - dC, C + dC))
    return (hi.hoop_tension_n_per_mm - lo.hoop_tension_n_per_mm) / (hi.hoop_stretch - lo.hoop_stretch)


@dataclass
class SweepResult:
    """Rows (dicts with ROW_KEYS) and the Results of a perimeter sweep, in sweep order."""

    fabric: object
    rows: list
    results: list = field(default_factory=list)
    wall_time_s: float = 0.0

    def to_json(self):
        return {"zone": self.fabric.zone.name, "wall_time_s": self.wall_time_s, "results": self.rows}

    def to_csv(self):
        import csv
        import io

        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(ROW_KEYS))
        w.writeheader()
        w.writerows(self.rows)
        return buf.getvalue()

    def plot(self, path, *, standard=DEFAULT_STANDARD):
        """PNG of pressure against perimeter; see plots.sweep_plot."""
        from .plots import sweep_plot

        sweep_plot(self, path, standard=standard)


def _row(res, fabric, free_z, extrapolate, offset_mm):
    s = res.summary()
    row = {k: s.get(k) for k in ROW_KEYS}
    tangent = hoop_tangent_n_per_mm(fabric, res.perimeter_mm, free_z=free_z, extrapolate=extrapolate,
                                    offset_mm=offset_mm) if res.contact else None
    row.update(hoop_tangent_n_per_mm=tangent, uniform_state_stable=None if tangent is None else bool(tangent > 0),
               compression_class=compression_class(res.mean_pressure_mmhg) if res.contact else None,
               negative_eigenvalues=res.report.get("negative_eigenvalues"),
               wall_time_s=res.report["wall_time_s"], message=res.report.get("note", ""))
    return row


def sweep(fabric, perimeters_mm, *, free_z=False, extrapolate=None, contact_surface="midsurface",
          quality="default", progress="auto", keep_results=True, inertia=False, **options):
    """Equilibrium at each leg perimeter (mm), in the order given; a SweepResult.

    Each point continues from the previous converged state (secant predictor along the path, same
    model and preconditioner), so a sweep costs a fraction of independent solves. Perimeters that
    fit inside the relaxed tube give pressure 0 and contact False without any factorisation. A point
    that does not converge is reported with converged False and no pressure, and the next point
    continues from the last converged one. Yarn strains past the curve's data are an error before
    any solve unless extrapolate="linear".

    progress: "auto" (a tqdm bar when stderr is a terminal), True, False, or a callable(row).
    inertia: also count the negative eigenvalues of each converged tangent (one sparse LU per point);
    more than zero marks an unstable point (a bifurcation of the uniform state), see the row's
    `negative_eigenvalues`. Without it, `uniform_state_stable` gives the closed-form criterion.
    """
    t0 = time.perf_counter()
    perimeters = [check_positive("leg perimeter_mm", p, upper=1e4, unit="mm") for p in np.atleast_1d(perimeters_mm)]
    offset = 0.5 * fabric.zone.thickness_mm if contact_surface == "inner" else 0.0
    for p in perimeters:  # fail fast: the uniform state past the yarn data
        uniform_state(fabric, p, free_z=free_z, extrapolate=extrapolate, offset_mm=offset)
    path = EquilibriumPath(fabric, free_z=free_z, extrapolate=extrapolate, contact_surface=contact_surface,
                           options=solver_options(quality, **options), inertia=inertia)
    from tqdm import tqdm

    show = sys.stderr.isatty() if progress == "auto" else progress is True
    rows, results = [], []
    with tqdm(total=len(perimeters), desc="sweep", unit="pt", disable=not show) as bar:
        for p in perimeters:
            t_point = time.perf_counter()
            try:
                res = path.advance(Cylinder(p))
                row = _row(res, fabric, free_z, extrapolate, offset)
            except ConvergenceError as exc:
                res = None
                row = {k: None for k in ROW_KEYS}
                row.update(perimeter_mm=p, converged=False, wall_time_s=time.perf_counter() - t_point,
                           message=str(exc))
            rows.append(row)
            if keep_results and res is not None:
                results.append(res)
            bar.set_postfix_str(f"{p:g} mm: " + ("-" if row["mean_pressure_kpa"] is None
                                                 else f"{row['mean_pressure_kpa']:.3f} kPa"))
            bar.update()
            if callable(progress):
                progress(row)
    return SweepResult(fabric, rows, results, time.perf_counter() - t0)
