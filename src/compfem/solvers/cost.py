"""What a static solve will cost, before it starts: time and peak memory from a cost model measured on a
machine (benchmarks/bench_cost_model.py writes data/cost_model.toml: CPU seconds per Newton iteration and peak
resident memory against DOFs, and the Newton iterations solves of each kind took there).

    seconds per Newton iteration = floor_s + seconds_at_1e4_dofs * (DOFs / 1e4) ** exponent   (build included)
    peak resident memory (GB)    = memory_factor of the kind x (base_gb + per_dof_kb * DOFs / 1e6)
    time (s)                     = iteration equivalents of the kind (median; the most measured) x the above

DOFs are the fabric's; a kind's "iteration equivalents" are its measured solves' time over one Newton
iteration on a round leg at their DOFs (its Newton count times what its iterations cost more: the coupled
preconditioner off a circle, the tissue of a soft leg).

The time is the CPU time measured, which is about the wall time on a quiet machine of that kind (a solve keeps
1.0-1.4 cores busy); where other jobs share the cores the wall time is longer (on the 2 shared cores the model
was measured on, up to 4 x).

A whole-tube scene whose estimated memory beyond what the process holds now exceeds the memory available
(MemAvailable) is refused before anything large is built (`check_memory`).
"""

import os
import tomllib
from importlib import resources

from ..errors import InputError

#: the kinds of solve the cost model was measured on ([kinds] in the data file)
KINDS = {
    "sector": "screw-periodic sector",
    "whole tube, round leg": "whole tube on a leg round about its axis (seeded from its sector)",
    "whole tube, not round": "whole tube on a leg that is not round (from rest)",
    "soft plane-strain": "whole tube on a soft leg, the tissue a plane-strain section",
    "soft 3d": "whole tube on a soft leg, the tissue a 3-D body",
}
_MODEL = None
#: what is known of the solves the estimate of a stocking on a leg that is not round would be for
RECORDED_FAILURES = ("the recorded multi-zone stockings on the MakeHuman leg and on a 1.3-elliptic profile, from rest, "
                     "gave no result in 142 s to 15 min (validation/out/bench_stocking.txt, issue 32): the estimate is "
                     "of a solve that converges like the measured ones")


def cost_model():
    """The measured cost model (data/cost_model.toml) as a dict, read once."""
    global _MODEL
    if _MODEL is None:
        _MODEL = tomllib.loads(resources.files("compfem").joinpath("data/cost_model.toml").read_text())
    return _MODEL


def scene_kind(model, leg, procedure="rigid", fabric=None):
    """The cost-model kind of a static solve of `model` on `leg` (a key of KINDS)."""
    if procedure == "soft" and fabric is not None:
        tissue = leg.tissue_model(fabric)[0]
        if tissue != "axisymmetric":  # the axisymmetric reduction: a few solves of the fabric's sector
            return f"soft {tissue}"
    if model.sector:
        return "sector"
    return "whole tube, round leg" if "rotation" in leg.symmetry() else "whole tube, not round"


def seconds_per_newton_iteration(n_dofs):
    """Wall seconds one Newton iteration of a rigid-leg solve of n_dofs DOFs takes on the cost model's machine."""
    t = cost_model()["time"]
    return t["floor_s"] + t["seconds_at_1e4_dofs"] * (max(n_dofs, 1) / 1e4) ** t["exponent"]


def peak_memory_gb(n_dofs, kind="whole tube, round leg"):
    """Peak resident memory (GB) of a process solving n_dofs fabric DOFs of the kind (the interpreter's own
    included)."""
    m = cost_model()["memory"]
    return cost_model()["kinds"][kind]["memory_factor"] * (m["base_gb"] + m["per_dof_kb"] * n_dofs / 1e6)


def estimate(model, leg, procedure="rigid", fabric=None):
    """The estimate of a static solve of `model` on `leg` (a dict for the report): kind, DOFs, Newton iterations
    (typical and most measured for the kind), wall time (s) and peak memory (GB) and the machine measured on.
    procedure: the leg's ("rigid", "soft" or "bladder"); fabric: the fabric (a soft leg's tissue model)."""
    data = cost_model()
    kind = scene_kind(model, leg, procedure, fabric)
    typical, most = data["kinds"][kind]["iterations"]
    per_iteration = seconds_per_newton_iteration(model.n_dofs)
    factor, note = 1.0, ""
    if procedure == "bladder":
        factor = data["bladder"]["solves"]
        note = f"bladder probe: about {factor:g} continued solves of the gas law (validation/out/probe.md)"
    if kind == "whole tube, not round" and fabric is not None and not fabric.zone.uniform:
        note = (note + "; " if note else "") + RECORDED_FAILURES
    out = {
        "kind": kind,
        "n_dofs": int(model.n_dofs),
        "iteration_equivalents": typical,
        "most_iteration_equivalents": most,
        "seconds_per_newton_iteration": per_iteration,
        "wall_time_s": factor * typical * per_iteration,
        "most_wall_time_s": factor * most * per_iteration,
        "peak_memory_gb": peak_memory_gb(model.n_dofs, kind),
        "machine": data["machine"],
        "source": "benchmarks/bench_cost_model.py -> compfem/data/cost_model.toml",
    }
    if note:
        out["note"] = note
    return out


def describe(est):
    """One line: 'whole tube, not round, 32550 DOFs: about 4 s (up to 15 s) and 0.3 GB peak on a quiet <machine>
    (cost model)' (and the estimate's note)."""
    return (f"{est['kind']}, {est['n_dofs']} DOFs: about {_seconds(est['wall_time_s'])} (up to "
            f"{_seconds(est['most_wall_time_s'])}) and {est['peak_memory_gb']:.2g} GB peak on a quiet {est['machine']} "
            "(cost model)" + (f"; {est['note']}" if est.get("note") else ""))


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
    needed = est["peak_memory_gb"] - min(resident_memory_gb(), cost_model()["memory"]["base_gb"])  # GB
    if needed > available:
        raise InputError(
            f"{what}: {est['kind']}, {est['n_dofs']} DOFs needs about {est['peak_memory_gb']:.3g} GB at its peak "
            f"({needed:.3g} GB more than this process holds) but {available:.3g} GB is available: refused before "
            f"solving; use a shorter fabric, a smaller refine, or a scene the sector is exact for")
    return available


