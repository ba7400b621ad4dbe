"""Newton's method for a minimum of a potential, with an Armijo backtracking line search."""

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..execution import check_wall_time
from . import progress


#: the loosest relative residual of the linear solve (inexact Newton: 0.1 |R| / |f| below it); far from the
#: solution a rougher direction costs fewer PCG iterations than the extra Newton iteration it may take
LINEAR_RTOL_CAP = 1e-2
#: an iteration that leaves |R| above this fraction of the last one's counts as stalled (newton's max_stalled)
STALL_RATIO = 0.9


@dataclass
class NewtonInfo:
    converged: bool
    iterations: int
    residual_history: list = field(default_factory=list)
    reason: str = ""
    shifted_steps: int = 0


def newton(evaluate, expand, x, *, tolerance, linear, max_iterations=30, min_step=1.0 / 256, step_limit=None,
           max_stalled=None, roundoff=None):
    """Solve R(x) = grad Pi(x) = 0.

    evaluate(x, tangent=True) -> (R free vector, K sparse tangent or None, scale, Pi) where `scale` is
    the force norm the residual is measured against; converged when |R| <= tolerance * scale.
    expand(x, du) -> x + du. The line search asks for the Armijo decrease of the potential Pi along
    the Newton direction; where that decrease is lost in round-off it falls back to a decrease of |R|.
    Where no step along the Newton direction is acceptable (an indefinite tangent), the direction
    is recomputed with K + shift diag(K), shift growing from 1e-4 (Levenberg-Marquardt).
    step_limit(x, du) -> factor <= 1 caps a step (no node may jump further than a few elements).
    max_stalled: give up after this many iterations in a row that each cut |R| by less than STALL_RATIO
    (None: never): a crawl of capped or backtracked steps, which a smaller load step avoids.
    roundoff(x, K) -> the round-off level of |R| (System.residual_roundoff_n): |R| at or below it is converged
    too (where the reference force vanishes, tolerance * scale asks for less than round-off can give).
    Past the wall-time limit of the compfem.execution in force it raises WallTimeExceeded before an iteration.
    Returns (x, NewtonInfo).
    """
    R, K, scale, Pi = evaluate(x)
    info = NewtonInfo(False, 0)
    stalled = 0
    for it in range(max_iterations + 1):
        norm = float(np.linalg.norm(R))
        info.residual_history.append(norm / max(scale, 1e-300))
        history = info.residual_history
        stalled = stalled + 1 if len(history) > 1 and history[-1] > STALL_RATIO * history[-2] else 0
        if not np.isfinite(norm):
            info.reason = "residual is not finite"
            return x, info
        if norm <= tolerance * scale or (roundoff is not None and K is not None and norm <= roundoff(x, K)):
            info.converged = True
            return x, info
        if it == max_iterations:
            info.reason = f"no convergence in {max_iterations} Newton iterations (|R|/|f| = {norm / scale:.2e})"
            return x, info
        if max_stalled is not None and stalled >= max_stalled:
            info.reason = f"Newton stalled: {stalled} iterations without a {1 - STALL_RATIO:.0%} cut in |R| (|R|/|f| = {norm / scale:.2e})"
            return x, info
        check_wall_time()  # between iterations: a limit stops here with WallTimeExceeded
        info.iterations += 1
        progress.newton_iteration(norm / max(scale, 1e-300))
        limit = step_limit or (lambda x, du: 1.0)
        # inexact Newton: solve the linear system only as accurately as the current residual warrants
        du = -linear.solve(K, R, rtol=float(np.clip(0.1 * norm / scale, 1e-10, LINEAR_RTOL_CAP)))
        trial = _line_search(evaluate, expand, x, R, Pi, du * limit(x, du), min_step)
        shift = 1e-4
        while trial is None and shift <= 1e2:
            diag = sp.diags(np.abs(K.diagonal()) * shift)
            du = -linear.solve_once(K + diag, R)
            trial = _line_search(evaluate, expand, x, R, Pi, du * limit(x, du), min_step)
            info.shifted_steps += 1
            shift *= 10
        if trial is None:
            info.reason = f"line search failed (|R|/|f| = {norm / scale:.2e})"
            return x, info
        x, R, K, scale, Pi = trial
    return x, info


def _line_search(evaluate, expand, x, R, Pi, du, min_step):
    """Backtrack along du; the evaluated trial (x, R, K, scale, Pi), or None if no step is acceptable.
    The full step is evaluated with its tangent (it is usually taken); shorter trials without, and
    the accepted one is then evaluated again with its tangent."""
    norm = float(np.linalg.norm(R))
    slope = float(R @ du)  # dPi/dalpha at alpha = 0
    alpha = 1.0
    while alpha >= min_step:
        x_try = expand(x, alpha * du)
        R_try, K_try, scale_try, Pi_try = evaluate(x_try, tangent=alpha == 1.0)
        norm_try = float(np.linalg.norm(R_try))
        if np.isfinite(norm_try) and np.isfinite(Pi_try):
            roundoff = 1e-12 * (abs(Pi) + abs(Pi_try)) >= abs(alpha * slope)
            if slope < 0 and not roundoff:
                accept = Pi_try <= Pi + 1e-4 * alpha * slope
            else:
                accept = norm_try <= (1.0 - 1e-4 * alpha) * norm
            if accept:
                return (x_try, R_try, K_try, scale_try, Pi_try) if K_try is not None else (x_try, *evaluate(x_try))
        alpha *= 0.5
    return None
