"""Sweeps of leg perimeter: one equilibrium per perimeter, each continued from the previous one."""

import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import observables, plausibility
from .errors import ConvergenceError, InputError, WallTimeExceeded, check_positive
from .hoop import hoop_tangent_n_per_mm, uniform_state
from .legs import Cylinder
from .solvers.options import solver_options
from .contact import RigidContact, contact_penalties, contact_smoothing_n
from .solvers.arclength import arclength
from .solvers.result import build_result
from .solvers.static import EquilibriumPath
from .system import System
from . import standards
from .standards import DEFAULT_STANDARD, standard as standard_of
from .execution import show_progress
from .solvers.progress import terminal_bar

#: a sweep row's own columns, besides the observables' (compfem.observables)
OWN_COLUMNS = ("hoop_tangent_n_per_mm", "uniform_state_stable", "negative_eigenvalues", "compression_class", "message")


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


@dataclass
class SweepResult:
    """What `sweep` returns: one row per perimeter, in sweep order, and the Results.

    Parameters
    ----------
    fabric : Fabric
        The zone swept.
    rows : list of dict
        Per perimeter: the observables' sweep columns and OWN_COLUMNS (perimeter_mm in mm,
        mean_pressure_kpa in kPa, mean_pressure_mmhg in mmHg, converged, ...).
    results : list of Result, optional
        The converged points' Results (with keep_results).
    wall_time_s : float, optional
        Wall time of the sweep (s).
    standard : str, optional
        The key of the standard whose class each row carries.
    columns : tuple of str, optional
        The rows' keys, in order (default: the first row's).
    """

    fabric: object
    rows: list
    results: list = field(default_factory=list)
    wall_time_s: float = 0.0
    standard: str = DEFAULT_STANDARD  # the key of the standard whose class each row carries
    columns: tuple = ()  # the rows' keys, in order (default: the first row's)

    def to_json(self):
        """Return the sweep as a JSON-ready dict (what ``compfem sweep --json`` prints).

        Returns
        -------
        dict
            zone, standard, wall_time_s (s), results (the rows).
        """
        return {"zone": self.fabric.zone.name, "standard": standard_of(self.standard).name,
                "wall_time_s": self.wall_time_s, "results": self.rows}

    def to_csv(self):
        """Return the rows as CSV text (the columns in order, warnings joined by "; ").

        Returns
        -------
        str
            The CSV (perimeter_mm in mm, pressures in kPa and mmHg, ...).
        """
        import csv
        import io

        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(self.columns or (self.rows[0] if self.rows else ())))
        w.writeheader()
        w.writerows({**r, "warnings": "; ".join(r["warnings"] or [])} for r in self.rows)
        return buf.getvalue()

    def text(self, *, inertia=False):
        """Format the rows as the text table ``compfem sweep`` prints.

        Parameters
        ----------
        inertia : bool, optional
            Add the negative eigenvalues' column.

        Returns
        -------
        str
            The table (perimeter mm, kPa, mmHg, std kPa, Laplace kPa, class, note).
        """
        neg = f" {'neg. eig.':>9s}" if inertia else ""
        lines = [f"{'perimeter mm':>12s} {'kPa':>8s} {'mmHg':>7s} {'std kPa':>9s} {'Laplace':>8s} {'class':>5s}{neg}  note"]
        for r in self.rows:
            if not r["converged"]:
                lines.append(f"{r['perimeter_mm']:12g} {'-':>8s} {'-':>7s} {'-':>9s} {'-':>8s} {'-':>5s}"
                             f"{f' {chr(45):>9s}' if inertia else ''}  NOT CONVERGED: {r['message']}")
                continue
            note = [] if r["contact"] else ["no contact"]
            note += ["extrapolated"] if r["extrapolated"] else []
            note += ["hoop tangent < 0: uniform state unstable"] if r["uniform_state_stable"] is False else []
            note += ["unstable (negative eigenvalues)"] if r["negative_eigenvalues"] else []
            count = r["negative_eigenvalues"]
            neg = (f" {'?' if count is None else count:>9}" if r["contact"] else f" {'-':>9s}") if inertia else ""
            lines.append(f"{r['perimeter_mm']:12g} {r['mean_pressure_kpa']:8.4f} {r['mean_pressure_mmhg']:7.2f} "
                         f"{r['std_pressure_kpa']:9.2e} {r['laplace_pressure_kpa'] if r['contact'] else 0.0:8.4f} "
                         f"{r['compression_class'] or '-':>5s}{neg}  {', '.join(note)}")
        lines.append(f"{len(self.rows)} points in {self.wall_time_s:.1f} s; class: {standard_of(self.standard).name}")
        return "\n".join(lines)

    def plot(self, path, *, standard=None, paper=False):
        """Write a PNG of pressure against perimeter with the class bands of a standard.

        Parameters
        ----------
        path : str or path-like
            The PNG file.
        standard : str, optional
            The standard's key (default the sweep's).
        paper : bool, optional
            Mark the paper's FE points beside the curve (a paper zone's sweep).
        """
        from .plots import sweep_plot

        sweep_plot(self, path, standard=standard or self.standard, paper=paper)


def _row(res, columns, fabric, axial, extrapolate, offset_mm, standard, fabric_warnings):
    row = observables.table_row("sweep", res, columns)
    tangent = hoop_tangent_n_per_mm(fabric, res.perimeter_mm, **axial, extrapolate=extrapolate,
                                    offset_mm=offset_mm) if res.contact else None
    row.update(hoop_tangent_n_per_mm=tangent, uniform_state_stable=None if tangent is None else bool(tangent > 0),
               compression_class=standard.compression_class(res.mean_pressure_mmhg) if res.contact else None,
               negative_eigenvalues=res.report.get("negative_eigenvalues"),
               wall_time_s=res.report["wall_time_s"], message=res.report.get("note", ""),
               warnings=[w for w in res.warnings if w not in fabric_warnings])  # those are said once, not per row
    return row


def sweep(fabric, perimeters_mm, *, leg=None, free_z=False, axial_stretch=1.0, extrapolate=None, contact_surface="midsurface",
          progress="auto", keep_results=True, inertia=False, model="auto", standard=None, items=(),
          **options):
    """Solve the equilibrium at each leg perimeter, in the order given.

    Each point continues from the previous converged state (secant predictor along the path, same
    model and preconditioner), so a sweep costs a fraction of independent solves. Perimeters that
    fit inside the relaxed tube give pressure 0 and contact False without any factorisation. A point
    that does not converge is reported with converged False and no pressure, and the next point
    continues from the last converged one.

    Parameters
    ----------
    fabric : Fabric
        One zone (a stocking is solved on a leg, or over a size chart).
    perimeters_mm : float or sequence of float
        Leg perimeters (mm), each in (0, 10000].
    leg : Leg, optional
        The leg's shape, scaled about its axis to each perimeter (default a circular cylinder); on a leg
        that varies along its height, the perimeter is the girth at the fabric's centre.
    free_z : bool or str, optional
        As for `solve`.
    axial_stretch : float, optional
        Stretch of the knitted length the axial DOFs are held at (dimensionless), as for `solve`.
    extrapolate : str, optional
        None (yarn strains past the curve's data are an error before any solve) or "linear".
    contact_surface : str, optional
        "midsurface" or "inner", as for `solve`.
    progress : str or bool or callable, optional
        "auto" (a tqdm bar when stderr is a terminal), True, False, or a callable(row).
    keep_results : bool, optional
        Keep each point's Result in ``results``.
    inertia : bool, optional
        Also count the negative eigenvalues of each converged tangent (one sparse LU per point; the
        whole tube is then modelled): more than zero marks an unstable point. Without it,
        ``uniform_state_stable`` gives the closed-form criterion.
    model : str or Model, optional
        "auto", "full", "sector" or a Model, as for `solve`.
    standard : str, optional
        Key of the standard whose class each row carries ("fr", "ral", "uk"; default
        standards.DEFAULT_STANDARD).
    items : tuple, optional
        More items of the System (ItemKind values), as for `solve`.
    **options
        Any SolverOptions field (rtol, gap_rtol, ...).

    Returns
    -------
    SweepResult
        ``rows`` (one dict per perimeter: perimeter_mm, mean_pressure_kpa, mean_pressure_mmhg,
        laplace_pressure_kpa, compression_class, converged, ...), ``results``, ``wall_time_s``;
        ``to_csv()``, ``to_json()``, ``text()`` and ``plot(path)``.

    Raises
    ------
    InputError
        A stocking, a perimeter outside its range, an unknown standard, or yarn strains past the curve's
        data without extrapolate="linear".
    WallTimeExceeded
        A wall-time limit (`execution`) ends the sweep.

    See Also
    --------
    solve : One equilibrium.
    arclength_sweep : Follow the path through its bifurcations.

    Examples
    --------
    >>> import compfem as cf
    >>> result = cf.sweep(cf.Fabric.paper("ankle"), [220, 230, 240], progress=False)
    >>> for row in result.rows:
    ...     print(f"{row['perimeter_mm']:g} mm: {row['mean_pressure_kpa']:.2f} kPa")
    220 mm: 2.08 kPa
    230 mm: 2.20 kPa
    240 mm: 2.29 kPa
    """
    if not fabric.zone.uniform:
        raise InputError("a perimeter sweep takes one zone; a stocking is solved on a leg (solve) or over a size "
                         "chart (compfem.sizes)")
    standard = standard_of(standard or standards.DEFAULT_STANDARD)
    t0 = time.perf_counter()
    perimeters = [check_positive("leg perimeter_mm", p, upper=1e4, unit="mm") for p in np.atleast_1d(perimeters_mm)]
    shape = Cylinder(perimeters[0]) if leg is None else leg
    legs = [shape.with_perimeter(p) for p in perimeters]
    path = EquilibriumPath(fabric, free_z=free_z, axial_stretch=axial_stretch, extrapolate=extrapolate,
                           contact_surface=contact_surface,
                           options=solver_options(**options), inertia=inertia, model=model, leg=legs[0],
                           items=items)
    offset = path.offset
    for p in perimeters:  # fail fast: the uniform state past the yarn data
        uniform_state(fabric, p, **path.axial, extrapolate=extrapolate, offset_mm=offset)
    columns = tuple(observables.table_columns("sweep", [observables.kind_of(fabric, legs[0])],
                                              own=OWN_COLUMNS))
    fabric_warnings = plausibility.fabric_warnings(fabric)
    plausibility.issue(fabric_warnings)
    show = show_progress(progress)
    rows, results = [], []
    with terminal_bar(total=len(perimeters), desc="sweep", unit="pt", disable=not show) as bar:
        for p, leg_p in zip(perimeters, legs):
            t_point = time.perf_counter()
            try:
                res = path.advance(leg_p)
                row = _row(res, columns, fabric, path.axial, extrapolate, offset, standard, fabric_warnings)
            except WallTimeExceeded:  # a limit ends the sweep, not one point
                raise
            except ConvergenceError as exc:
                res = None
                row = dict.fromkeys(columns)
                row.update(perimeter_mm=p, converged=False, wall_time_s=time.perf_counter() - t_point,
                           message=str(exc))
            rows.append(row)
            plausibility.issue(row["warnings"] or [])
            if keep_results and res is not None:
                results.append(res)
            bar.set_postfix_str(f"{p:g} mm: " + ("-" if row["mean_pressure_kpa"] is None
                                                 else f"{row['mean_pressure_kpa']:.3f} kPa"))
            bar.update()
            if callable(progress):
                progress(row)
    return SweepResult(fabric, rows, results, time.perf_counter() - t0, standard.key, columns)


@dataclass
class LegArcLength:
    """What `arclength_sweep` returns: the pseudo-arclength path in leg perimeter, its events and cost.

    Parameters
    ----------
    perimeter_mm : numpy.ndarray
        Leg perimeter at each point (mm).
    mean_pressure_kpa : numpy.ndarray
        Band mean pressure (kPa).
    gap_error_mm : numpy.ndarray
        The contact gap error (mm), of the penalty's order along the path.
    negative_eigenvalues : list
        Negative eigenvalues of the tangent per point (count; None where pivoting hid it).
    events : list of dict
        Bifurcations (perimeter_mm, negative eigenvalues).
    stopped : str
        Why it stopped.
    newton_iterations : int
        Newton iterations (count).
    factorisations : int
        Factorisations (count).
    wall_time_s : float
        Wall time (s).
    """

    perimeter_mm: np.ndarray
    mean_pressure_kpa: np.ndarray
    gap_error_mm: np.ndarray
    negative_eigenvalues: list
    events: list
    stopped: str
    newton_iterations: int
    factorisations: int
    wall_time_s: float


def arclength_sweep(fabric, start_mm, end_mm, *, ds=0.05, max_steps=200, stop_at_bifurcation=True,
                    extrapolate=None, progress="auto"):
    """Follow the equilibrium in leg perimeter by pseudo-arclength continuation, with the inertia of each tangent.

    The start point is converged with the augmented Lagrangian (as `solve`); along the path the
    multipliers follow the uniform hoop balance, multipliers(r) = multipliers(r0) p(r)/p(r0) (r the leg
    radius), and the penalty carries the rest, so each point's contact gap error is of the penalty's order
    (reported per point). The leg prescribes the hoop stretch, so this path has no limit points; what it
    can meet are bifurcations (the tangent turns indefinite where the hoop force softens), reported in
    ``events``. The whole tube is modelled (bifurcation modes are not screw-invariant).

    Parameters
    ----------
    fabric : Fabric
        One zone.
    start_mm : float
        Leg perimeter to start at (mm); the leg must touch the relaxed tube there.
    end_mm : float
        Leg perimeter to end at (mm).
    ds : float, optional
        Step in scaled arc length (dimensionless); adapted along the path.
    max_steps : int, optional
        Most steps (count).
    stop_at_bifurcation : bool, optional
        End the path at the first bifurcation.
    extrapolate : str, optional
        None or "linear", as for `solve`.
    progress : str or bool, optional
        "auto" (a bar on a terminal), True or False.

    Returns
    -------
    LegArcLength
        Per point ``perimeter_mm``, ``mean_pressure_kpa``, ``gap_error_mm`` and ``negative_eigenvalues``;
        ``events`` (bifurcations), ``stopped`` (why), ``newton_iterations``, ``factorisations``,
        ``wall_time_s``.

    Raises
    ------
    InputError
        A perimeter outside (0, 10000] mm, a start where the leg does not touch the tube, or yarn strains
        past the curve's data.

    See Also
    --------
    sweep : Pressures at chosen perimeters.
    """
    t0 = time.perf_counter()
    start_mm = check_positive("start perimeter_mm", start_mm, upper=1e4, unit="mm")
    end_mm = check_positive("end perimeter_mm", end_mm, upper=1e4, unit="mm")
    uniform_state(fabric, end_mm, extrapolate=extrapolate)  # fail fast past the yarn data
    path = EquilibriumPath(fabric, extrapolate=extrapolate, model="full")  # bifurcation modes need the whole tube
    m = path.model
    first = path.advance(Cylinder(start_mm))
    if not first.contact:
        raise InputError(f"start perimeter {start_mm:g} mm: the leg does not touch the relaxed tube "
                         f"(P0 {fabric.zone.initial_perimeter_mm:g} mm); start above it")
    radius0, q0, multipliers0 = path.state
    penalty = contact_penalties(m, path.options, first.laplace.yarn_strain)
    smoothing = contact_smoothing_n(path.options, multipliers0)
    leg0 = Cylinder(start_mm)
    fabric_system = System.of_fabric(m)

    p0 = path.uniform_pressure_kpa(radius0)

    def ratio(radius_mm):
        return path.uniform_pressure_kpa(radius_mm) / p0

    def contact_at(radius_mm):
        return RigidContact(leg0.with_radius(radius_mm), multipliers0 * ratio(radius_mm), penalty, path.offset,
                            smoothing, m.contact_nodes)

    def evaluate(u, radius_mm):
        q = m.expand(q0, u)
        contact = contact_at(radius_mm)
        residual, K, scale, _ = fabric_system.with_items([contact]).evaluate(q)
        dt = contact.force_slope(m.positions(q))
        h = 1e-6 * radius_mm
        dratio = (ratio(radius_mm + h) - ratio(radius_mm - h)) / (2 * h)
        g = np.zeros((m.mesh.n_nodes, 3))
        # minus d(residual)/d(leg radius): the contact force ramp(multiplier(r) - penalty (rho - r)) grows with r
        g[:, 0] = dt * (contact.penalty_n_per_mm + multipliers0 * dratio)
        return residual, K, scale, m.scatter_free(g)

    direction = 1.0 if end_mm >= start_mm else -1.0
    show = show_progress(progress)
    points = [(start_mm, first.mean_pressure_kpa, first.report["gap_error_mm"], None)]
    with terminal_bar(total=abs(end_mm - start_mm), desc="arc-length", unit="mm", disable=not show) as bar:

        def record(point):
            radius_mm = point.load
            x = m.positions(m.expand(q0, point.state))
            contact = contact_at(radius_mm)
            res = build_result(m, contact.leg, x, contact, uniform_state(fabric, 2 * math.pi * radius_mm, extrapolate="linear"),
                          "linear", {})
            points.append((res.perimeter_mm, res.mean_pressure_kpa, contact.gap_error_mm(x), point.negative_eigenvalues))
            bar.update(max(0.0, abs(points[-1][0] - start_mm) - bar.n))

        weights = np.where(m.free % 3 == 1, radius0, 1.0)
        # a negative ds walks the path towards smaller legs
        result = arclength(evaluate, np.zeros(m.n_dofs), load0=radius0, weights=weights, u_ref=radius0, ds=ds,
                           max_steps=max_steps, stop_at_bifurcation=stop_at_bifurcation,
                           rtol=path.options.rtol, progress=record, direction=direction, load_end=end_mm / (2 * math.pi))
    P, p, gap = (np.array(v) for v in list(zip(*points))[:3])
    inertia = [point[3] for point in points]
    inertia[0] = result.points[0].negative_eigenvalues  # the start point's, from the path's first factor
    if result.stopped == "end load reached":
        result.stopped = "end perimeter reached"
    for e in result.events:
        e["perimeter_mm"] = 2 * math.pi * e.pop("load")
        e.pop("state", None)
    if result.stopped.startswith("bifurcation"):
        e = result.events[-1]
        result.stopped = (f"bifurcation at leg perimeter {e['perimeter_mm']:.4g} mm: the tangent has "
                          f"{e['negative_eigenvalues']} negative eigenvalues")
    return LegArcLength(P, p, gap, inertia, result.events, result.stopped, result.newton_iterations,
                        result.factorisations, time.perf_counter() - t0)
