"""A tube inflated by an internal pressure, followed past its limit point by arc-length continuation.

The axial DOFs are held and the pressure p (kPa) acts on the enclosed volume (loads.TubePressure).
The uniform state of the discretised tube (n element columns) obeys exactly

    p rho cos(pi/n) = N(lambda),   lambda = rho / R0,

so p ~ N(lambda)/lambda has a maximum, a limit point: at lambda = sqrt(e) for a Hencky shell alone
(its hoop force N itself falls past lambda = e), where a softening yarn peaks, and at the start of a
yarn plateau. Load control (natural-parameter continuation in p) cannot pass such a point; the
pseudo-arclength path does, and reports the limit points and bifurcations it crosses.
"""

import time
from dataclasses import dataclass

import numpy as np

from .errors import ConvergenceError, InputError, check_positive
from .hoop import discrete_hoop_tension_n_per_mm
from .model import Model
from .solvers.arclength import arclength
from .solvers.linear import BlockSolver
from .solvers.continuation import StepControl, follow
from .solvers.newton import newton
from .system import System
from .loadpath import InternalPressure
from .loads import TubePressure
from .units import KPA_PER_PA, kpa_to_mpa, mpa_to_kpa
from .execution import show_progress

METHODS = ("arclength", "natural")


@dataclass
class InflationPath:
    """The path `inflate` followed: pressure, band hoop stretch, the exact pressure at that stretch, events and cost.

    Parameters
    ----------
    method : str
        "arclength" or "natural".
    load_kpa : numpy.ndarray
        The internal pressure at each point (kPa).
    hoop_stretch : numpy.ndarray
        The band's hoop stretch at each point (dimensionless).
    exact_load_kpa : numpy.ndarray
        The uniform state's pressure at that stretch (kPa).
    events : list of dict
        Limit points and bifurcations (load kPa, hoop stretch, negative eigenvalues).
    stopped : str
        Why the path ended.
    newton_iterations : int
        Newton iterations (count).
    factorisations : int
        Factorisations of the tangent (count).
    wall_time_s : float
        Wall time (s).
    """

    method: str
    load_kpa: np.ndarray
    hoop_stretch: np.ndarray
    exact_load_kpa: np.ndarray
    events: list
    stopped: str
    newton_iterations: int
    factorisations: int
    wall_time_s: float

    @property
    def largest_stretch_jump(self):
        """Largest change of hoop stretch between consecutive points (dimensionless): where a snap shows."""
        return float(np.max(np.diff(self.hoop_stretch))) if len(self.hoop_stretch) > 1 else 0.0

    @property
    def max_error_kpa(self):
        """Largest difference between the path's pressure and the exact one at the same stretch (kPa)."""
        return float(np.max(np.abs(self.load_kpa - self.exact_load_kpa))) if len(self.load_kpa) else 0.0


class _Inflation:
    def __init__(self, fabric):
        self.fabric = fabric
        self.model = Model(fabric, free_z=False, pin_translation=True)
        m = self.model
        self.pressure = TubePressure(m)
        self.fabric_system = System.of_fabric(m)
        self.rest_radius_mm = float(np.hypot(m.X[:, 0], m.X[:, 1]).mean())
        self.cos = np.cos(np.pi / m.mesh.columns)
        self.band = m.mesh.band_nodes(min(30.0, 0.6 * fabric.zone.length_mm))

    def q(self, u):
        return self.model.expand(self.model.Q, u)

    def system(self, p_kpa):
        """The System of the tube under the internal pressure p_kpa (kPa)."""
        return self.fabric_system.with_items([self.pressure.at(kpa_to_mpa(p_kpa))])

    def evaluate(self, u, p_kpa):
        """(R, K, scale, -dR/dp per kPa) at free displacements u and pressure p_kpa."""
        q = self.q(u)
        R, K, scale, _ = self.system(p_kpa).evaluate(q)
        g = kpa_to_mpa(self.model.scatter_free(self.pressure.volume(q, tangent=False)[1]))  # -dR/dp per kPa
        floor = KPA_PER_PA * float(np.linalg.norm(g))  # the force of a 1 Pa pressure
        return R, K, max(scale, floor), g

    def stretch(self, u):
        return float(self.q(u)[self.band, 0].mean() / self.rest_radius_mm)

    def exact_kpa(self, stretch):
        N = discrete_hoop_tension_n_per_mm(self.fabric, stretch, extrapolate="linear")
        return mpa_to_kpa(N / (stretch * self.rest_radius_mm * self.cos))


def inflate(fabric, *, method="arclength", max_stretch=3.5, max_load_kpa=None, load_steps=50, ds=0.05,
            max_steps=400, rtol=1e-8, stop_at_bifurcation=True, progress="auto"):
    """Inflate a fabric tube by an internal pressure from rest, following the path through its limit points.

    The tube's hoop force softens (Hencky: N = K ln(lambda) / lambda peaks at lambda = e), so under a
    prescribed pressure the path has a limit point; this shows it, against the exact pressure of the
    uniform state at each stretch.

    Parameters
    ----------
    fabric : Fabric
        One zone.
    method : str, optional
        "arclength" (default): pseudo-arclength continuation; limit points and bifurcations are listed
        in ``events`` (with the hoop stretch of the point after them). "natural": load control in
        `load_steps` equal increments up to max_load_kpa, halving an increment where Newton fails.
    max_stretch : float, optional
        Stop where the band hoop stretch reaches this (dimensionless), in (1, 21].
    max_load_kpa : float, optional
        The largest pressure of method "natural" (kPa; needed there).
    load_steps : int, optional
        Increments of method "natural" (count).
    ds : float, optional
        Initial step of method "arclength" in scaled arc length (dimensionless; adapted).
    max_steps : int, optional
        Most arc-length steps (count).
    rtol : float, optional
        Newton tolerance, relative to the load (dimensionless).
    stop_at_bifurcation : bool, optional
        End the arc-length path at the first bifurcation.
    progress : str or bool, optional
        "auto" (a bar on a terminal), True or False.

    Returns
    -------
    InflationPath
        ``load_kpa`` (kPa), ``hoop_stretch`` (dimensionless), ``exact_load_kpa`` (kPa, the uniform
        state's), ``events``, ``stopped`` (why), ``newton_iterations``, ``factorisations``,
        ``wall_time_s`` (s).

    Raises
    ------
    InputError
        An unknown method, a max_stretch outside its range, or method "natural" without max_load_kpa.
    ConvergenceError
        Method "natural" past a limit point (no nearby equilibrium), which is what it is here to show.
    """
    from .solvers.progress import terminal_bar

    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    check_positive("max_stretch", max_stretch - 1.0, upper=20.0)
    t0 = time.perf_counter()
    infl = _Inflation(fabric)
    m = infl.model
    show = show_progress(progress)
    loads, stretches = [0.0], [1.0]
    with terminal_bar(total=round(100 * (max_stretch - 1)), desc=f"inflate ({method})", unit="%", disable=not show) as bar:

        def record(p, u):
            loads.append(p)
            stretches.append(infl.stretch(u))
            bar.update(max(0, round(100 * (stretches[-1] - 1)) - bar.n))

        if method == "arclength":
            weights = np.where(m.free % 3 == 1, infl.rest_radius_mm, 1.0)  # angles to mm
            stop = lambda p, u: (f"hoop stretch {max_stretch:g} reached" if infl.stretch(u) >= max_stretch  # noqa: E731
                                 else "load returned to zero" if p <= 0 else "")
            path = arclength(infl.evaluate, np.zeros(m.n_dofs), weights=weights,
                             u_ref=infl.rest_radius_mm, ds=ds, max_steps=max_steps, rtol=rtol,
                             progress=lambda pt: record(pt.load, pt.state), stop=stop,
                             stop_at_bifurcation=stop_at_bifurcation)
            events, stopped, its, facts = path.events, path.stopped, path.newton_iterations, path.factorisations
            for e in events:
                # a limit point carries its located state; a bifurcation is reported at the step after it
                e["hoop_stretch"] = infl.stretch(e.pop("state")) if "state" in e else stretches[e["step"]]
            if stopped.startswith("bifurcation"):
                e = events[-1]
                stopped = (f"bifurcation at p {e['load']:.4g} kPa (hoop stretch {e['hoop_stretch']:.3f}): the tangent "
                           f"has {e['negative_eigenvalues']} negative eigenvalues")
        else:
            if max_load_kpa is None:
                raise InputError("method='natural' needs max_load_kpa (kPa > 0)")
            events, its, stopped = [], 0, f"load {max_load_kpa:g} kPa reached"
            linear = BlockSolver.for_model(m)
            load = InternalPressure(max_load_kpa)
            u = np.zeros(m.n_dofs)

            def solve_at(s):
                nonlocal u, its
                p_try = load.at(s)
                q, info = newton(infl.system(p_try).evaluate, m.expand, infl.q(u), tolerance=rtol, linear=linear)
                its += info.iterations
                u_try = (q - m.Q).ravel()[m.free]
                if info.converged and infl.stretch(u_try) >= stretches[-1]:  # a jump back would be another branch
                    u = u_try
                    record(p_try, u)
                    return True, info.iterations
                linear.forget()
                return False, info.iterations

            def give_up(s, cuts):
                raise ConvergenceError(
                    f"load control found no equilibrium above p = {loads[-1]:.6g} kPa (hoop stretch "
                    f"{stretches[-1]:.4f}): a limit point; use method='arclength'")

            def stretched_enough(s):
                return stretches[-1] >= max_stretch

            # equal load steps, halved where Newton fails, never grown
            follow(solve_at, StepControl(1.0 / load_steps, easy_iterations=-1, min_step=1e-6), give_up=give_up,
                   stop=stretched_enough)
            if stretches[-1] >= max_stretch:
                stopped = f"hoop stretch {max_stretch:g} reached"
            facts = linear.preconditioner_setups + linear.full_factorisations
    loads, stretches = np.array(loads), np.array(stretches)
    exact = np.array([infl.exact_kpa(s) for s in stretches])
    return InflationPath(method, loads, stretches, exact, events, stopped, its, facts, time.perf_counter() - t0)
