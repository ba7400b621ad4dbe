"""What a static solve will cost, before it starts: wall time and peak memory from a cost model measured on a
machine (benchmarks/bench_cost_model.py writes data/cost_model.toml: seconds per Newton iteration and peak
resident memory against DOFs, and the Newton iterations solves of each kind took there).

    seconds per Newton iteration = floor_s + seconds_at_1e4_dofs * (DOFs / 1e4) ** exponent   (build included)
    peak resident memory (GB)    = base_gb + per_dof_kb * DOFs / 1e6
    wall time (s)                = Newton iterations of the kind (typical; the most measured) x the above

A whole-tube scene whose estimated memory beyond what the process holds now exceeds the memory available
(MemAvailable) is refused before anything large is built (`check_memory`).
"""

import os
import tomllib
from importlib import resources

from ..errors import InputError
from ..observables import Observable, register_observable

#: the Newton iterations a solve of each kind took in the cost-model runs (typical, most): see KINDS
KINDS = {
    "sector": "screw-periodic sector",
    "whole tube, round leg": "whole tube on a leg round about its axis (seeded from its sector)",
    "whole tube, not round": "whole tube on a leg that is not round (from rest)",
}
_MODEL = None


def cost_model():
    """The measured cost model (data/cost_model.toml) as a dict, read once."""
    global _MODEL
    if _MODEL is None:
        _MODEL = tomllib.loads(resources.files("compfem").joinpath("data/cost_model.toml").read_text())
    return _MODEL


def scene_kind(model, leg):
    """The cost-model kind of a static solve of `model` on `leg` (a key of KINDS)."""
    if model.sector:
        return "sector"
    return "whole tube, round leg" if "rotation" in leg.symmetry() else "whole tube, not round"


def seconds_per_newton_iteration(n_dofs):
    """Wall seconds one Newton iteration of a rigid-leg solve of n_dofs DOFs takes on the cost model's machine."""
    t = cost_model()["time"]
    return t["floor_s"] + t["seconds_at_1e4_dofs"] * (max(n_dofs, 1) / 1e4) ** t["exponent"]


def peak_memory_gb(n_dofs):
    """Peak resident memory (GB) of a process solving n_dofs DOFs (the interpreter's own included)."""
    m = cost_model()["memory"]
    return m["base_gb"] + m["per_dof_kb"] * n_dofs / 1e6


def estimate(model, leg, procedure="rigid", fabric=None):
    """The estimate of a static solve of `model` on `leg` (a dict for the report): kind, DOFs, Newton iterations
    (typical and most measured for the kind), wall time (s) and peak memory (GB) and the machine measured on.
    procedure: the leg's ("rigid", "soft" or "bladder"); fabric: the fabric (a soft leg's tissue model)."""
    data = cost_model()
    kind = scene_kind(model, leg)
    typical, most = data["newton"][kind]
    per_iteration = seconds_per_newton_iteration(model.n_dofs)
    factor, note = 1.0, ""
    if procedure == "soft":
        tissue = leg.tissue_model(fabric)[0]
        factor = data["soft"][tissue]
        note = (f"soft leg ({tissue} tissue): {factor:.3g} x the rigid estimate of the fabric's {model.n_dofs} DOFs "
                "(measured on one scene)")
    elif procedure == "bladder":
        factor = data["bladder"]["solves"]
        note = f"bladder probe: about {factor:g} continued solves of the gas law (validation/out/probe.md)"
    out = {
        "kind": kind,
        "n_dofs": int(model.n_dofs),
        "newton_iterations": typical,
        "most_newton_iterations": most,
        "seconds_per_newton_iteration": per_iteration,
        "wall_time_s": factor * typical * per_iteration,
        "most_wall_time_s": factor * most * per_iteration,
        "peak_memory_gb": peak_memory_gb(model.n_dofs),
        "machine": data["machine"],
        "source": "benchmarks/bench_cost_model.py -> compfem/data/cost_model.toml",
    }
    if note:
        out["note"] = note
    return out


def describe(est):
    """One line: 'whole tube, not round, 32550 DOFs: about 4 s (up to 15 s) and 0.3 GB here'."""
    return (f"{est['kind']}, {est['n_dofs']} DOFs: about {_seconds(est['wall_time_s'])} (up to "
            f"{_seconds(est['most_wall_time_s'])}) and {est['peak_memory_gb']:.2g} GB peak, by the cost model of "
            f"{est['machine']}")


def _seconds(s):
    return f"{s:.2g} s" if s < 10 else f"{s:.0f} s" if s < 600 else f"{s / 60:.0f} min"


def available_memory_gb():
    """Memory available to a new allocation (GB): Linux's MemAvailable; None where it cannot be read."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) / 1e6  # kB -> GB
    except (OSError, ValueError, IndexError):
        pass
    return None


def resident_memory_gb():
    """This process's resident memory now (GB); 0 where it cannot be read."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e9
    except (OSError, ValueError, IndexError):
        return 0.0


def check_memory(est, what="the scene"):
    """InputError (one line, with the estimate and the reason) if the memory the solve needs beyond what this
    process holds now exceeds the memory available; the available GB (None: unknown) otherwise."""
    available = available_memory_gb()
    if available is None:
        return None
    needed = est["peak_memory_gb"] - min(resident_memory_gb(), cost_model()["memory"]["base_gb"])
    if needed > available:
        raise InputError(
            f"{what}: {est['kind']}, {est['n_dofs']} DOFs needs about {est['peak_memory_gb']:.3g} GB at its peak "
            f"({needed:.3g} GB more than this process holds) but {available:.3g} GB is available: refused before "
            f"solving; use a shorter fabric, a smaller refine, or a scene the sector is exact for")
    return available



def _estimate_values(res):
    found = res.report.get("estimate")
    return {"estimate": None if found is None else {k: found[k] for k in (
        "kind", "n_dofs", "wall_time_s", "most_wall_time_s", "peak_memory_gb", "machine")}}


def _estimate_text(res, summary_values):
    found = res.report.get("estimate")
    return [] if found is None else [f"estimated before solving: {describe(found)}"]


#: the estimate in the summary (solve --json, result.json) and the text, beside the run's own figures
register_observable(Observable("estimate", _estimate_values, ("estimate",), applies=lambda kind: not kind.explicit,
                               text=_estimate_text, tables={}))
