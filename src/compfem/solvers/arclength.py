"""Pseudo-arclength (Riks-type) continuation of R(u, p) = 0 past limit points, with stability.

The path is followed in scaled coordinates y = (u / u_ref, p / p_ref), with u_ref the model's
length scale and p_ref fixed by the first tangent so that both parts weigh equally. Each step
predicts along the unit tangent, then corrects with Newton on the bordered system

    [ K    dR/dp ] [du]     [R]
    [ c_u  c_p   ] [dp] = - [N],   N = tau . (y - y_k) - ds     (Keller's pseudo-arclength)

solved by block elimination with one sparse LU of K per iteration. The LU (symmetric mode, diagonal
pivots) also gives the inertia of K: the number of negative pivots is the number of negative
eigenvalues (Sylvester). A sign change of dp/ds is a limit point; a change of that count without
one is a bifurcation (the tangent turned indefinite while the load still rises). Both are
reported, and the path goes on along the branch it is on (the fundamental one) instead of wandering.
"""

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError
from .linear import SUPERLU_SYMMETRIC



def factor_with_inertia(K):
    """(SuperLU factor, number of negative eigenvalues or None if pivoting broke the symmetry)."""
    try:
        lu = spla.splu(K.tocsc(), **SUPERLU_SYMMETRIC)
    except RuntimeError:
        return None, None
    d = lu.U.diagonal()
    symmetric = np.array_equal(lu.perm_r, lu.perm_c)
    return lu, int(np.sum(d < 0)) if symmetric else None


def _hermite_extremum(p0, p1, slope0, slope1):
    """(t in [0, 1], p(t)) where the cubic Hermite p(t) with p(0) = p0, p(1) = p1 and slopes dp/dt slope0,
    slope1 (of opposite signs) has its stationary point."""
    # dp/dt = a t^2 + b t + c
    a = 6 * (p0 - p1) + 3 * slope0 + 3 * slope1
    b = -6 * (p0 - p1) - 4 * slope0 - 2 * slope1
    c = slope0
    roots = np.roots([a, b, c]) if abs(a) > 1e-300 else np.array([-c / b])
    roots = roots[np.isreal(roots)].real
    inside = roots[(roots >= -1e-12) & (roots <= 1 + 1e-12)]
    t = float(np.clip(inside[np.argmin(np.abs(inside - slope0 / (slope0 - slope1)))] if inside.size
                      else slope0 / (slope0 - slope1), 0.0, 1.0))
    h00, h10, h01, h11 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2
    return t, float(h00 * p0 + h10 * slope0 + h01 * p1 + h11 * slope1)


def _converge_at_load(evaluate, u, load, rtol, max_newton, path):
    """Newton at the fixed load from u; the converged PathPoint (with its inertia)."""
    for its in range(1, max_newton + 1):
        R, K, scale, g = evaluate(u, load)
        lu, neg = factor_with_inertia(K)
        path.factorisations += 1
        if np.linalg.norm(R) <= rtol * scale:
            path.newton_iterations += its - 1
            return PathPoint(load, u, neg, path.points[-1].load_slope, its - 1)
        if lu is None:
            break
        u = u + lu.solve(-R)
    raise ConvergenceError(f"arc-length: Newton at the end load {load:.6g} did not converge")


@dataclass
class PathPoint:
    """One converged point: load parameter p, the state u, its tangent, and K's inertia."""

    load: float
    state: np.ndarray
    negative_eigenvalues: int | None
    load_slope: float  # dp/ds along the unit tangent (sign change: limit point)
    iterations: int


@dataclass
class ArcLengthPath:
    points: list = field(default_factory=list)
    events: list = field(default_factory=list)  # dicts: kind, step, load, negative_eigenvalues
    steps: int = 0
    cuts: int = 0
    newton_iterations: int = 0
    factorisations: int = 0
    wall_time_s: float = 0.0
    stopped: str = ""


def arclength(evaluate, u0, *, load0=0.0, weights, u_ref, ds=0.05, ds_min=1e-5, ds_max=0.2,
              max_steps=200, stop=None, stop_at_bifurcation=True, rtol=1e-8, max_newton=12, target_iterations=4,
              progress=None, direction=1.0, load_end=None):
    """Follow R(u, p) = 0 from (u0, load0) on the free DOFs u.

    evaluate(u, p) -> (R, K, scale, g): residual, its tangent dR/du, the force norm for the test
    |R| <= rtol * scale, and g = -dR/dp (the load pattern; it may depend on u, e.g. a follower pressure).
    weights: per free DOF factor to length units (e.g. radius for an angle); u_ref: length scale (mm);
    the displacement part of the arc length is the RMS nodal move over u_ref.
    ds: first step in scaled arc length (adapted to about `target_iterations` Newton iterations).
    direction: +1 to start with a rising load, -1 falling.
    load_end: where the path passes this load, its last point is converged at exactly that load (a
    Newton solve at the fixed load from the interpolated state) and the path ends there.
    stop(p, u) -> str or "" ends the path when it returns a reason. stop_at_bifurcation: end the path
    at the first bifurcation (beyond it the fundamental branch is unstable and a perturbed path would
    leave it) rather than go on along it. Raises ConvergenceError when the step falls below ds_min.
    """
    t0 = time.perf_counter()
    w = np.asarray(weights, float) / (u_ref * np.sqrt(len(weights)))
    path = ArcLengthPath()
    u, p = np.asarray(u0, float), float(load0)
    R, K, scale, g = evaluate(u, p)
    lu, neg = factor_with_inertia(K)
    path.factorisations += 1
    if lu is None:
        raise ConvergenceError("arc-length: the tangent at the start point is singular")
    v = lu.solve(g)  # du/dp
    p_ref = 1.0 / max(float(np.linalg.norm(w * v)), 1e-300)  # both parts of the first tangent weigh equally

    def unit_tangent(v, sign):
        tau_u, tau_p = w * v, 1.0 / p_ref
        n = np.hypot(np.linalg.norm(tau_u), tau_p)
        return sign * tau_u / n, sign * tau_p / n

    tau_u, tau_p = unit_tangent(v, 1.0 if direction >= 0 else -1.0)
    path.points.append(PathPoint(p, u, neg, tau_p, 0))
    while path.steps < max_steps:
        # predictor along the tangent
        u_try = u + ds * tau_u / w
        p_try = p + ds * tau_p * p_ref
        converged, its = False, 0
        for its in range(1, max_newton + 1):
            R, K, scale, g = evaluate(u_try, p_try)
            N = float(tau_u @ (w * (u_try - u))) + tau_p * (p_try - p) / p_ref - ds
            if not np.all(np.isfinite(R)):
                break
            if np.linalg.norm(R) <= rtol * scale and abs(N) <= 1e-10:
                converged = True
                break
            lu, neg = factor_with_inertia(K)
            path.factorisations += 1
            if lu is None:
                break
            a, b = lu.solve(-R), lu.solve(g)
            c_u, c_p = tau_u * w, tau_p / p_ref
            dp = -(N + c_u @ a) / (c_u @ b + c_p)
            u_try, p_try = u_try + a + dp * b, p_try + dp
        path.newton_iterations += its
        if not converged:
            path.cuts += 1
            ds *= 0.5
            if ds < ds_min:
                raise ConvergenceError(f"arc-length: step fell below {ds_min:g} at load {p:.6g} "
                                       f"after {path.steps} steps")
            continue
        # new tangent from the converged state's factor; keep the direction of travel
        lu, neg = factor_with_inertia(K)
        path.factorisations += 1
        v = lu.solve(g)
        new_u, new_p = unit_tangent(v, 1.0)
        sign = 1.0 if new_u @ tau_u + new_p * tau_p >= 0 else -1.0
        new_u, new_p = sign * new_u, sign * new_p
        prev = path.points[-1]
        path.steps += 1
        point = PathPoint(p_try, u_try, neg, new_p, its)
        if load_end is not None and (p_try - load_end) * (p - load_end) <= 0 and p_try != p:
            point = _converge_at_load(evaluate, u + (load_end - p) / (p_try - p) * (u_try - u), load_end, rtol,
                                      max_newton, path)
            if progress:
                progress(point)
            path.points.append(point)
            path.stopped = "end load reached"
            break
        if np.sign(new_p) != np.sign(prev.load_slope) and prev.load_slope != 0:
            # dp/ds crosses zero between the two points: the load along the step as the cubic Hermite in
            # the arc length with the two end slopes, its maximum (or minimum) is the limit point
            fraction, load = _hermite_extremum(p, p_try, prev.load_slope * p_ref * ds, new_p * p_ref * ds)
            path.events.append({"kind": "limit point", "step": path.steps, "fraction": fraction, "load": load,
                                "state": u + fraction * (u_try - u), "negative_eigenvalues": neg})
        elif neg is not None and prev.negative_eigenvalues is not None and neg != prev.negative_eigenvalues:
            path.events.append({"kind": "bifurcation", "step": path.steps, "fraction": None, "load": p_try,
                                "negative_eigenvalues": neg, "previous": prev.negative_eigenvalues})
        path.points.append(point)
        u, p, tau_u, tau_p = u_try, p_try, new_u, new_p
        if progress:
            progress(point)
        ds = float(np.clip(ds * np.sqrt(target_iterations / max(its, 1)), ds_min, ds_max))
        reason = stop(p, u) if stop else ""
        if stop_at_bifurcation and path.events and path.events[-1]["kind"] == "bifurcation":
            reason = reason or f"bifurcation at load {p:.6g}: the tangent has {neg} negative eigenvalues"
        if reason:
            path.stopped = reason
            break
    else:
        path.stopped = f"{max_steps} steps"
    path.wall_time_s = time.perf_counter() - t0
    return path
