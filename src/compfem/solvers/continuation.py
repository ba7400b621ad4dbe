"""Newton inside augmented-Lagrangian multiplier updates: the one loop every contact item is converged by.

At one point of a load path, Newton converges the System on the current multipliers; while the contact
gap is still open the residual is only converged to `AL_INNER_RTOL` (the update moves the equilibrium
anyway, so converging to rtol first only costs iterations), then the multipliers are updated (Uzawa)
until the largest constraint violation is below the gap tolerance, and the last solve goes to rtol.
"""

from dataclasses import dataclass, field

from . import progress
from .newton import newton

#: Newton's relative residual between multiplier updates while the contact gap is still open
AL_INNER_RTOL = 1e-5


@dataclass
class Convergence:
    """What `converge` gives: converged or not (and why not), the state reached, the last NewtonInfo, the
    Newton iterations and multiplier updates it took and the residual histories of its Newton solves."""

    converged: bool
    reason: str
    state: object
    info: object
    newton_iterations: int = 0
    multiplier_updates: int = 0
    residual_histories: list = field(default_factory=list)


def converge(system, state, *, linear, rtol, gap_rtol, radius_mm, max_newton, max_updates, step_limit=None,
             max_stalled=None, after_update=None, constraint="contact"):
    """Converge `system` from `state`: Newton to rtol (AL_INNER_RTOL while the gap is open) inside at most
    `max_updates` multiplier updates, until the constraint violation is at most gap_rtol x radius_mm (mm).
    after_update(gap_mm) is called after each update (a penalty that stalls Uzawa can be raised there);
    `constraint` names the constraint in the reason given when the updates run out. A Convergence."""
    tolerance = max(rtol, AL_INNER_RTOL)
    gap_tolerance_mm = gap_rtol * radius_mm
    out = Convergence(False, "", state, None)
    for update in range(max_updates + 1):
        while True:
            out.state, out.info = newton(system.evaluate, system.expand, out.state, tolerance=tolerance, linear=linear,
                                         max_iterations=max_newton, step_limit=step_limit, max_stalled=max_stalled,
                                         roundoff=getattr(system, "residual_roundoff_n", None))
            out.newton_iterations += out.info.iterations
            out.residual_histories.append(out.info.residual_history)
            gap = system.constraint_error_mm(out.state)
            if not out.info.converged or gap > gap_tolerance_mm or tolerance == rtol:
                break
            tolerance = rtol  # the gap is closed: converge the residual fully on these multipliers
        if not out.info.converged:
            out.reason = out.info.reason
            return out
        if gap <= gap_tolerance_mm:
            out.converged = True
            return out
        if update == max_updates:
            break
        system.update_multipliers(out.state)
        out.multiplier_updates += 1
        if after_update is not None:
            after_update(gap)
    out.reason = f"{constraint} gap error above {gap_rtol:g} R after {max_updates} multiplier updates"
    return out


@dataclass(frozen=True)
class StepControl:
    """How `follow` steps a load path's parameter s.

    initial_step      the first increment of s
    max_step          the largest increment
    easy_iterations   a step that converged in at most this many Newton iterations doubles the next
    max_cuts          give up after this many cut steps (None: when the step falls below min_step)
    min_step          give up when a cut step falls below this
    grow_after_cut    False: the step after a cut one is not doubled (it only just converged)
    cut_taken_step    True: a cut halves the step that failed (s_try - s), False: the step size asked for
    """

    initial_step: float
    max_step: float = 1.0
    easy_iterations: int = 6
    max_cuts: int | None = None
    min_step: float = 0.0
    grow_after_cut: bool = True
    cut_taken_step: bool = False


def follow(solve, control, *, first=None, on_failure=None, give_up, stop=None):
    """Step a load path's parameter s from 0 (converged) to 1: the one step controller of the load paths.

    solve(s) -> (converged, Newton iterations) converges the system at s from the last converged state;
    first: an s to converge first, from 0's state, which must converge (None: the path starts converged
    at s = 0); on_failure(s) -> True when the failure was handled by starting over from s = 0 (then no cut is
    counted), else the step is cut; give_up(s, cuts) raises the ConvergenceError the caller words; stop(s) ->
    True ends the path early at a converged s. The (steps taken, cuts) are returned.
    """
    steps = cuts = 0
    s = 0.0 if first is None else None  # None: nothing converged yet
    ds = control.initial_step
    s_try = min(1.0, ds) if first is None else first
    cut_last = False
    while True:
        converged, iterations = solve(s_try)
        if converged:
            s, steps = s_try, steps + 1
            progress.load_step(s)
            if s >= 1.0 or (stop is not None and stop(s)):
                return steps, cuts
            if iterations <= control.easy_iterations and (control.grow_after_cut or not cut_last):
                ds = min(control.max_step, 2 * ds)
            cut_last = False
        elif on_failure is not None and on_failure(s_try):
            s, ds, cut_last = 0.0, control.initial_step, False
        else:
            cuts += 1
            if s is None or (control.max_cuts is not None and cuts > control.max_cuts):
                give_up(s_try, cuts)
            ds = 0.5 * (s_try - s) if control.cut_taken_step else 0.5 * ds
            if ds < control.min_step:
                give_up(s_try, cuts)
            cut_last = True
        s_try = min(1.0, s + ds)
