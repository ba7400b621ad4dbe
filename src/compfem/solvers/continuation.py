"""Newton inside augmented-Lagrangian multiplier updates: the one loop every contact item is converged by.

At one point of a load path, Newton converges the System on the current multipliers; while the contact
gap is still open the residual is only converged to `AL_INNER_RTOL` (the update moves the equilibrium
anyway, so converging to rtol first only costs iterations), then the multipliers are updated (Uzawa)
until the largest constraint violation is below the gap tolerance, and the last solve goes to rtol.
"""

from dataclasses import dataclass, field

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
                                         max_iterations=max_newton, step_limit=step_limit, max_stalled=max_stalled)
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
