"""Static equilibrium of the fabric tube on a rigid leg: continuation in leg radius, Newton,
augmented-Lagrangian contact."""

import math
import time
from dataclasses import asdict

import numpy as np

from .. import plausibility
from ..contact import RigidContact, contact_penalties, contact_smoothing_n
from ..errors import ConvergenceError, InputError, WallTimeExceeded
from ..execution import wall_time_limit
from ..friction import RigidFriction, friction_warnings
from ..graduation import EDGE_MARGIN_MM, boundary_point_warnings, check_point_heights, covered_mm, measuring_point_heights
from ..hoop import discrete_reference, reference_validity, uniform_state
from ..loadpath import LegScaling
from ..probe import solve_bladder
from ..results import BAND_LENGTH_MM
from ..reduction import choose_model, leg_placement_mm, symmetry_breakers
from ..stocking import hoop_pressure_kpa
from ..system import ItemKind, System
from ..units import force_n
from . import cost, progress
from .arclength import factor_with_inertia
from .linear import BlockSolver, one_blas_thread
from .result import build_result, nodal_area_on_leg
from .soft import solve_soft
from .continuation import StepControl, converge, follow
from .options import SolverOptions, solver_options

CONTACT_SURFACES = ("midsurface", "inner")
#: with friction, the largest load step (a fraction of the radius change): the anchors are returned once a step
FRICTION_LOAD_STEP = 0.1
DEFAULT_PENALTY_FACTOR = 10.0  # SolverOptions' default; a smaller penalty is raised towards it when Uzawa stalls


def solve(fabric, leg=None, **keywords):
    """Solve the static equilibrium of a fabric pulled onto a leg (frictionless unless ``friction`` > 0).

    The leg radius is raised from the fabric's own radius to its final value in adaptive load
    steps (radial predictor); each step runs Newton with line search inside augmented-Lagrangian
    multiplier updates until ``|R| <= rtol |f_contact|`` and the penetration ``<= gap_rtol * radius``.
    ``solve(scene)`` solves a `compfem.Scene` (keywords override the scene's). With the option
    ``friction`` (a Coulomb coefficient) the leg's growth is a history-dependent path in steps of at most
    0.1 of it (`compfem.friction`).

    Parameters
    ----------
    fabric : Fabric or Stocking or Scene
        The knitted tube, or a Scene holding fabric, leg and options.
    leg : Leg, optional
        The leg (any `compfem.Leg` kind, lengths in mm); None takes the scene's.
    **keywords
        Any of: ``free_z`` (False, default: axial DOFs held as in the paper; True: free;
        "interior": all but the cut edges'), ``axial_stretch`` (float, dimensionless stretch of the
        knitted length the axial DOFs are held at, default 1), ``extrapolate`` (None: a yarn strain
        past the curve's data is an error; "linear": continued, flagged), ``contact_surface``
        ("midsurface" or "inner", the fabric's inner face t/2 inside), ``model`` ("auto": the
        screw-periodic sector where the scene is screw-invariant, "full", "sector", or a prebuilt
        Model; ``res.report["model"]`` says which and why), ``items`` (ItemKind values loading the
        fabric besides the contact), ``max_wall_time_s`` (float, s: stop with WallTimeExceeded at the
        first Newton iteration past it), ``options`` (a SolverOptions) or any SolverOptions field by
        name (``rtol``, ``gap_rtol``, ``penalty_factor``, ``max_newton``, ``friction``, ...).

    Returns
    -------
    Result
        The converged state: nodal contact pressures (kPa), the band mean in kPa and mmHg, the exact
        hoop balance beside it, warnings, and ``report`` (model, load steps, the cost estimate).

    Raises
    ------
    InputError
        No leg, or an input outside its range (the message names it and the range).
    ConvergenceError
        Equilibrium was not reached; no unconverged state is returned (WallTimeExceeded past
        ``max_wall_time_s``).

    See Also
    --------
    sweep : Equilibria at many perimeters, each continued from the last.
    uniform_state : The exact hoop balance alone (no FE).
    slide : The explicit donning simulation.

    Examples
    --------
    >>> import compfem as cf
    >>> res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(perimeter_mm=230))
    >>> print(f"{res.mean_pressure_kpa:.2f} kPa, hoop balance {res.laplace_pressure_kpa:.2f} kPa")
    2.20 kPa, hoop balance 2.20 kPa
    >>> res.report["model"]["kind"]
    'sector'
    """
    if hasattr(fabric, "solve_keywords"):  # a Scene
        scene = fabric
        fabric, leg, keywords = scene.fabric, leg or scene.leg, {**scene.solve_keywords(), **keywords}
    if leg is None:
        raise InputError("solve needs a leg: solve(fabric, leg) or a Scene with a [leg]")
    max_wall_time_s = keywords.pop("max_wall_time_s", None)
    with wall_time_limit(max_wall_time_s):
        return _solve(fabric, leg, **keywords)


def _solve(fabric, leg, **keywords):
    path, points_mm = equilibrium_path(fabric, leg, **keywords)
    said = point_warnings(fabric, leg, points_mm)
    plausibility.issue(said)  # before the solve: its pressure at such a point is not what the user means
    estimate = path.estimate
    try:
        with progress.watching("solve", cost.describe(estimate)):
            return solve_on(path, leg, points_mm, said=said)
    except WallTimeExceeded as exc:
        raise WallTimeExceeded(f"{exc} (estimated {cost.describe(estimate)})") from None


def equilibrium_path(fabric, leg, *, free_z=False, axial_stretch=1.0, extrapolate=None, contact_surface="midsurface",
                     model="auto", points_mm=None, items=(), **options):
    """(the EquilibriumPath `solve` takes for this fabric on `leg` with these keywords, the checked
    measuring-point heights); a path serves every leg of the same family (Leg.family), in turn."""
    if points_mm and fabric.zone.uniform:
        raise InputError("points (measuring-point heights) belong to a stocking: give [[zone]] tables or a cf.Stocking")
    path = EquilibriumPath(fabric, free_z=free_z, axial_stretch=axial_stretch, extrapolate=extrapolate,
                           contact_surface=contact_surface, options=solver_options(**options), model=model, leg=leg,
                           items=items)
    points = check_point_heights(points_mm)
    if points and not fabric.zone.uniform:
        low, high = covered_mm(fabric)
        outside = [f"{name} = {h:g}" for name, h in points.items() if not low <= h <= high]
        if outside:  # no pressure there: a class or a graduation read at it would mean nothing
            raise InputError(f"points: {', '.join(outside)} mm lie outside the stocking's {low:g}-{high:g} mm (its "
                             f"zones less {EDGE_MARGIN_MM:g} mm at each cut edge): move the point or the zones")
    return path, points


def point_warnings(fabric, leg, points_mm=None):
    """A stocking's measuring points (given, and found on the leg's girth) whose band lies on a zone boundary
    (graduation.boundary_point_warnings): their messages; none for a single zone."""
    if fabric.zone.uniform:
        return []
    try:
        heights = measuring_point_heights(fabric, leg, points_mm)
    except (AttributeError, TypeError):  # a leg without a girth along its height: the given points only
        heights = check_point_heights(points_mm)
    return boundary_point_warnings(fabric, heights)


def solve_on(path, leg, points_mm=None, said=()):
    """The equilibrium on `leg` continued along `path` (see equilibrium_path): a Result, its
    plausibility warnings issued (but those in `said`, issued before the solve); a stocking's result also
    warns of a measuring point on a zone boundary (point_warnings)."""
    if path.options.friction > 0 and leg.procedure != "rigid":
        raise InputError(f"friction (mu = {path.options.friction:g}) is modelled on a rigid leg only; this leg's "
                         f"procedure is {leg.procedure!r}: drop friction or use a rigid leg")
    result = PROCEDURES[leg.procedure](path, leg)
    if not path.fabric.zone.uniform:
        result.point_heights_mm = points_mm
        result.warnings = result.warnings + [w for w in point_warnings(path.fabric, leg, points_mm)
                                             if w not in result.warnings]
    plausibility.issue([w for w in result.warnings if w not in said])
    return result


#: how the equilibrium on a leg is found, by its Leg.procedure
PROCEDURES = {"rigid": lambda path, leg: path.advance(leg), "soft": solve_soft, "bladder": solve_bladder}


class EquilibriumPath:
    """Natural-parameter continuation in leg radius for one fabric.

    Holds the last converged states (positions, contact multipliers) so that each call to
    `advance(leg)` starts from the previous equilibrium with a secant predictor along the path,
    never from rest; the model, its sparsity pattern and the linear solver's preconditioner are
    reused. A leg that fits inside the relaxed tube gives the zero-pressure result and resets the
    path to rest (nothing is factorised for it).

    Parameters
    ----------
    fabric : Fabric or Stocking
        The tube to pull onto the legs.
    free_z : bool or str, optional
        As for `solve`: False holds the axial DOFs, True frees them, "interior" all but the cut edges'.
    axial_stretch : float, optional
        Stretch of the knitted length the axial DOFs are held at (dimensionless, default 1).
    extrapolate : str, optional
        None (a yarn strain past the curve's data is an error) or "linear".
    contact_surface : str, optional
        "midsurface" (default) or "inner".
    options : SolverOptions, optional
        Tolerances and limits (default SolverOptions()).
    model : str or Model, optional
        "auto", "full", "sector" or a Model of the same fabric.
    inertia : bool, optional
        Count the negative eigenvalues of each converged tangent.
    leg : Leg, optional
        A leg the path will be advanced on, if known, for the model choice.
    items : tuple, optional
        ItemKind values whose items load the fabric besides the contact.

    Raises
    ------
    InputError
        An unknown contact_surface or model.
    """

    def __init__(self, fabric, *, free_z=False, axial_stretch=1.0, extrapolate=None, contact_surface="midsurface",
                 options=None, model="auto", inertia=False, leg=None, items=()):
        if contact_surface not in CONTACT_SURFACES:
            raise InputError(f"contact_surface must be one of {CONTACT_SURFACES}, got {contact_surface!r}")
        self.fabric, self.free_z, self.extrapolate = fabric, free_z, extrapolate
        self.contact_surface = contact_surface
        self.inertia = bool(inertia)  # count the tangent's negative eigenvalues at each converged point
        self.options = options or SolverOptions()
        self.offset = 0.5 * fabric.zone.thickness_mm if contact_surface == "inner" else 0.0
        if isinstance(items, ItemKind) or not isinstance(items, (list, tuple)):
            raise InputError(f"items must be a list of compfem.ItemKind values, got {items!r}")
        self.items = tuple(items)
        for item in self.items:
            if not isinstance(item, ItemKind):
                raise InputError(f"items must be compfem.ItemKind values (registered item kinds), got {item!r}")
        # the band the pressure is read on (shorter on a short tube, which the result warns of)
        self.band_length_mm = fabric.mesh.read_band_mm(BAND_LENGTH_MM) if fabric.zone.uniform else None
        self.model, self.model_report = choose_model(fabric, free_z=free_z, model=model, leg=leg, inertia=inertia,
                                                     axial_stretch=axial_stretch, items=self.items)
        self.axial_stretch = self.model.axial_stretch
        # the cost model's estimate for the leg given, and the memory it needs checked before the large parts
        # (the tangent's pattern, its factors) are built
        self.estimate = None if leg is None else cost.estimate(self.model, leg, leg.procedure, fabric)
        if self.estimate is not None:
            cost.check_memory(self.estimate, "the scene")
        # for the hoop balance: with the edges held at the knitted length a uniform tube keeps it
        self.axial = {"free_z": self.free_z is True, "axial_stretch": self.axial_stretch}
        self._sector_path = None  # the sector that seeds a whole-tube solve from rest (see advance)
        self._coarse_path = None  # the coarser whole tube that seeds a refined one from rest
        self._lastsector_state = None  # (leg radius mm, positions, pressure kPa) of the last sector_state
        m = self.model
        self.linear = BlockSolver.for_model(m)
        self.size_mm = float(np.min(np.minimum(m.mesh.node_width_mm, m.mesh.node_height_mm)))
        self._girths = None  # (leg family, leg girth (mm) at each node's height) for a stocking's hoop predictor
        self._family = None  # the leg family the converged points lie on (Leg.family)
        self.scene_items = tuple(item.build(m) for item in self.items)
        built = self.scene_items
        self.scene_loads = tuple(i for i in built if not getattr(i, "state_only", False))
        # the fabric's own items and the scene's state-only ones; the contact and loads are added per step
        self.system = System.of_fabric(m, [i for i in built if getattr(i, "state_only", False)], phases=self.linear.phases)
        self.reset()

    def touching_radius_mm(self, leg):
        """Give the equivalent radius (mm) at which the load path starts on `leg`.

        That is `leg` scaled about its axis until it just touches the relaxed tube (a circular leg), or
        until its perimeter (offset by the contact surface) is the fabric's P0 (any other section: the
        relaxed fabric mapped onto it by arc length is then stress-free and touches everywhere).

        Parameters
        ----------
        leg : Leg
            The leg the path will reach.

        Returns
        -------
        float
            The starting equivalent radius (mm).
        """
        m = self.model
        if not self.fabric.zone.uniform:  # a stocking: the smallest P0 / girth along it
            return float(np.min((m.mesh.node_width_mm * m.mesh.columns - 2 * math.pi * self.offset)
                                / self._node_girths_mm(leg))) * leg.equivalent_radius_mm
        if "rotation" not in leg.symmetry():
            return self.fabric.zone.initial_perimeter_mm / (2 * math.pi) - self.offset
        rho = np.hypot(m.X[:, 0], m.X[:, 1]) - self.offset
        r = leg.section_radius(np.arctan2(m.X[:, 1], m.X[:, 0]), m.X[:, 2])
        return float(np.min(rho / r)) * leg.equivalent_radius_mm

    def reset(self):
        """Back to the relaxed tube (no converged contact state)."""
        self._points = []  # up to two converged (leg radius mm, q, multipliers N), newest last
        self._anchors = None  # with friction: the anchors (theta rad, z mm, radius mm) the last converged state left

    @property
    def state(self):
        """The newest converged (leg radius mm, cylindrical positions (n, 3), multipliers N), or None."""
        return self._points[-1] if self._points else None

    def _report(self, leg=None):
        m = self.model
        band = None
        if leg is not None and self.fabric.zone.uniform:  # the band's heights on the leg (a taper's girths there)
            centre, half = m.height_offset_mm + 0.5 * self.fabric.mesh.height_mm, 0.5 * self.band_length_mm
            band = (centre - half, centre + half)
        applies, note = reference_validity(self.fabric, self.items, leg=leg, band_mm=band)
        return {
            "model": self.model_report,
            "reference": {"applies": applies, "note": note},
            "n_dofs": m.n_dofs,
            "counts": m.counts(),
            "free_z": self.free_z if self.free_z == "interior" else bool(self.free_z),
            "axial_stretch": self.axial_stretch,
            "contact_surface": self.contact_surface,
            "extrapolate": self.extrapolate,
            "options": asdict(self.options),
            **({"estimate": self.estimate} if self.estimate is not None else {}),
            **({"items": [item.table() for item in self.items]} if self.items else {}),
            "constraints": (
                "rigid rotation about the leg axis removed by pinning node 0's circumferential DOF"
                + ("; axial DOFs held on the two cut edges only" if self.free_z == "interior"
                   else "; rigid axial translation removed by pinning node 0's axial DOF" if self.free_z
                   else "; axial DOFs of all nodes held (as in the paper)" if self.axial_stretch == 1.0
                   else f"; axial DOFs of all nodes held at {self.axial_stretch:g} x the knitted length")
                + (f"; the {len(m.mesh.yarn_end_nodes)} inlay-yarn end nodes held circumferentially (yarn_ends='anchored')"
                   if self.fabric.yarn is not None and self.fabric.yarn_ends == "anchored" and len(m.mesh.yarn_end_nodes)
                   else "")
            ),
        }

    def step_limit(self, q, du):
        """Scale a Newton step so that its largest nodal move is at most ``step_cap`` elements.

        Parameters
        ----------
        q : numpy.ndarray
            (n_nodes, 3) cylindrical unknowns (rho mm, theta rad, z mm).
        du : numpy.ndarray
            (n_dofs,) the step on the free DOFs (mm, rad).

        Returns
        -------
        float
            The step's scale in (0, 1] (dimensionless).
        """
        d = self.model.expand(np.zeros_like(q), du)
        move = np.sqrt(d[:, 0] ** 2 + (q[:, 0] * d[:, 1]) ** 2 + d[:, 2] ** 2).max()
        return min(1.0, self.options.step_cap * self.size_mm / max(move, 1e-300))

    def _predict(self, leg, radius_mm):
        """Positions and multipliers (N) predicted on `leg` scaled to the given equivalent radius (mm) from
        the converged path."""
        m, offset = self.model, self.offset
        if len(self._points) >= 2 and self._points[-1][0] != self._points[-2][0]:
            # secant along the path (positions and multipliers), either direction in radius
            (r0, q0, mult0), (r1, q1, mult1) = self._points[-2:]
            w = (radius_mm - r1) / (r1 - r0)
            return q1 + w * (q1 - q0), np.maximum(mult1 + w * (mult1 - mult0), 0.0)
        r1, q1, mult1 = self._points[-1] if self._points else (self.touching_radius_mm(leg), m.Q, None)
        # radial predictor: scale the cross-section, then lift what the scaled leg would hold inside onto
        # its surface; multipliers scaled by the uniform hoop balance
        q_try = q1.copy()
        if self._points or self.fabric.zone.uniform:
            q_try[:, 0] *= (radius_mm + offset) / (r1 + offset)
        # else a stocking from rest: each zone reaches the leg at its own leg size, so a node stays at its
        # knitted radius until the leg lifts it (a common scaling would overstretch the zones that touch last)
        scaled = leg.with_radius(radius_mm)
        if not self._points and "rotation" not in leg.symmetry():
            # from rest on a non-circular section: the relaxed circle wrapped round the section's convex hull
            # by arc length, the uniform hoop stretch of frictionless contact (node 0's angle is held, so
            # it is the origin), bridging any concave part
            wrapped_angle, hull_radius = scaled.wrap(q1[0, 1], q1[:, 1], q1[:, 2])
            touches = slice(None)
            if not self.fabric.zone.uniform:  # along a stocking only where the leg is as wide as the knit
                girth = self._node_girths_mm(leg) * radius_mm / leg.equivalent_radius_mm
                touches = girth >= m.mesh.node_width_mm * m.mesh.columns - 2 * math.pi * offset
            q_try[touches, 1], q_try[touches, 0] = wrapped_angle[touches], hull_radius[touches] + offset
        q_try[:, 0] = np.maximum(q_try[:, 0], scaled.section_radius(q_try[:, 1], q_try[:, 2]) + offset)
        p_try = self._hoop_pressure_kpa(leg, radius_mm)
        if mult1 is not None:
            # scaled where the hoop balance at r1 presses; a node in contact where it does not (a knit wider than
            # the leg there, held on it by the tube's axial stress on a taper) keeps its multiplier: a ratio over
            # a zero pressure would blow it up (1e298 N, an overflowing residual)
            p1 = np.broadcast_to(self._hoop_pressure_kpa(leg, r1), np.shape(p_try))
            ratio = np.divide(p_try, p1, out=np.ones(np.shape(p_try)), where=p1 > 0)
            return q_try, mult1 * ratio
        area = m.current_nodal_area(m.positions(q_try))
        return q_try, force_n(p_try, area) * radius_mm / (radius_mm + offset)

    def sector_state(self, leg):
        """Seed the whole tube with the screw-periodic sector's equilibrium on a leg.

        On the leg's `underlying` leg for one with a probe, lifted onto the probe's lens; expanded onto
        this whole tube.

        Parameters
        ----------
        leg : Leg
            The leg.

        Returns
        -------
        tuple or None
            (cylindrical positions (n_nodes, 3) on the model's angle branch (rho mm, theta rad, z mm), nodal
            contact pressure (kPa)), or None if the scene is not screw-invariant or the sector does not
            converge.
        """
        m, base = self.model, leg.underlying
        if m.sector or symmetry_breakers(self.fabric, free_z=self.free_z, leg=base, items=self.items):
            return None
        cached = self._lastsector_state
        if cached is None or cached[0] != base.equivalent_radius_mm:
            # (a finer tube's seed asks its coarser tube again for the state that seeded it: cached)
            if self._sector_path is None:
                self._sector_path = EquilibriumPath(self.fabric, axial_stretch=self.axial_stretch,
                                                    extrapolate=self.extrapolate, contact_surface=self.contact_surface,
                                                    options=self.options, model="sector", leg=base, items=self.items)
            try:
                seed = self._sector_path.advance(base)
            except WallTimeExceeded:
                raise
            except ConvergenceError:
                return None
            q = m.coordinates(seed.positions_mm)
            turn = np.angle(np.exp(1j * (q[:, 1] - m.Q[:, 1])))
            # The sector identifies each image with its master one column over, but not a node with the
            # one a helix pitch above, so it admits a turn that grows row by row (the inlay's torque
            # drives it). On the closed tube that turn would jump at the seam, and its mean would tear
            # the nodes the whole tube holds (node 0, the yarn ends) from their neighbours: the seed
            # takes the fitted turn out, mean and slope (a rigid turn costs nothing on the leg).
            row = m.mesh.node_rows
            q[:, 1] = m.Q[:, 1] + turn - np.polyval(np.polyfit(row, turn, 1), row)
            cached = self._lastsector_state = (base.equivalent_radius_mm, q, seed.contact_pressure_kpa)
        q = cached[1].copy()
        if base is not leg:  # nodes the probe's lens would hold inside the leg sit on it
            q[:, 0] = np.maximum(q[:, 0], leg.section_radius(q[:, 1], q[:, 2]) + self.offset)
        return q, cached[2]

    def _seed(self, leg):
        """Start a whole tube from rest at a state near its equilibrium on `leg`; the name of the seed,
        or None (then the load steps start from rest).

        - "sector": a screw-invariant scene's sector equilibrium; only the cut edges are left to move
          (under a probe: the sector on the leg without it, "sector without the probe").
        - "whole tube at refine k (...)": a refined tube without a sector of its own scene, from the same
          tube meshed coarser (refine halved, or 1), solved first (grid sequencing): the coarse mesh
          carries the large motions cheaply. The coarse displacement is interpolated on top of this
          mesh's sector state without the probe (its mesoscale pattern) where there is one, on top of
          rest otherwise. Where the scene's own sector exists the coarse tube costs more than the Newton
          iterations it saves (the 359k and 1.0M-DOF calf tubes of bench_scaling.py: CHANGELOG).
        The contact multipliers start at the seed's pressure times this mesh's nodal areas."""
        m = self.model
        if m.sector:
            return None
        state = self.sector_state(leg)
        own_sector = state is not None and leg.underlying is leg
        name = "sector" if leg.underlying is leg else "sector without the probe"
        refine = self.fabric.refine
        if refine > 1 and not own_sector and self.fabric.zone.uniform:  # a coarse tube interpolates within one zone
            coarse_refine = max(d for d in range(1, refine // 2 + 1) if refine % d == 0)
            if self._coarse_path is None:
                self._coarse_path = EquilibriumPath(self.fabric.with_refine(coarse_refine), **self.axial,
                                                    extrapolate="linear", contact_surface=self.contact_surface,
                                                    options=self.options, model="full", leg=leg, items=self.items)
            coarse = self._coarse_path
            try:
                coarse_result = coarse.advance(leg)
            except WallTimeExceeded:
                raise
            except ConvergenceError:
                coarse_result = None
            if coarse_result is not None:
                base_coarse = coarse.sector_state(leg) if state is not None else None
                if base_coarse is None:
                    state, base_coarse = (m.Q, 0.0), (coarse.model.Q, 0.0)
                P = m.mesh.interpolation_from(coarse.model.mesh)
                state = (state[0] + P @ (coarse.state[1] - base_coarse[0]),
                         state[1] + P @ (coarse_result.contact_pressure_kpa - base_coarse[1]))
                name = f"whole tube at refine {coarse_refine} ({coarse_result.report['seed']})"
        if state is None:
            return None
        q, pressure_kpa = state
        q[m.fixed.reshape(-1, 3)] = m.Q[m.fixed.reshape(-1, 3)]  # held DOFs stay where the model holds them
        area_on_leg = nodal_area_on_leg(m, leg, m.positions(q))
        self._points = [(leg.equivalent_radius_mm, q, force_n(np.maximum(pressure_kpa, 0.0), area_on_leg))]
        return name

    def uniform_pressure_kpa(self, leg_radius_mm):
        """Exact hoop-balance pressure (kPa) of this fabric on a leg of the given radius.

        Parameters
        ----------
        leg_radius_mm : float
            Leg radius (mm).

        Returns
        -------
        float
            The uniform state's pressure (kPa), the yarn curve continued linearly past its data.
        """
        return uniform_state(self.fabric, 2 * math.pi * leg_radius_mm, **self.axial, extrapolate="linear",
                             offset_mm=self.offset).pressure_kpa

    def _node_girths_mm(self, leg):
        """The leg's tape girth (mm) at each node's height, at the leg's own scale (cached per leg family)."""
        if self._girths is None or self._girths[0] != (leg.family(), leg.equivalent_radius_mm):
            m = self.model
            heights, where = np.unique(np.round(m.X[:, 2], 6), return_inverse=True)
            girth = np.array([leg.girth_mm(z) for z in heights])  # one per course height, not per node
            self._girths = ((leg.family(), leg.equivalent_radius_mm), girth[where])
        return self._girths[1]

    def _hoop_pressure_kpa(self, leg, radius_mm):
        """The hoop balance (kPa) on `leg` scaled to the equivalent radius (mm): one number for a uniform
        zone (its exact uniform state), per node along a stocking (each node's own P0 and Cd on the leg's
        girth at its height, Laplace's law applied locally)."""
        if self.fabric.zone.uniform:
            return self.uniform_pressure_kpa(radius_mm)
        girth = self._node_girths_mm(leg) * radius_mm / leg.equivalent_radius_mm
        return hoop_pressure_kpa(self.fabric, self.model.mesh.node_courses, girth, offset_mm=self.offset)

    def reference(self, leg, extrapolate):
        """Give the reference of a solve on a leg: the exact uniform state, and the yarn strain that sizes the penalty.

        Parameters
        ----------
        leg : Leg
            The leg.
        extrapolate : str or None
            None (a yarn strain past the curve's data is an error naming the zone) or "linear".

        Returns
        -------
        state : UniformState or None
            The exact uniform state of a zone on the leg's perimeter; None along a stocking.
        yarn_strain : float
            The yarn strain that sizes the contact penalty (dimensionless).

        Raises
        ------
        YarnStrainOutOfRange
            The zone's yarn strain on the leg is past the curve's data without extrapolation.
        """
        if self.fabric.zone.uniform:
            if extrapolate is None and self.fabric.yarn is not None:  # past the data: an error naming the zone
                reached = uniform_state(self.fabric, leg.perimeter_mm, **self.axial, extrapolate="linear",
                                        offset_mm=self.offset).yarn_strain
                where = f"zone {self.fabric.zone.name!r} (leg perimeter {leg.perimeter_mm:g} mm)"
                self.fabric.yarn.check_strain(np.array([reached]), None, where=(where, False))
            target = uniform_state(self.fabric, leg.perimeter_mm, **self.axial, extrapolate=extrapolate,
                                   offset_mm=self.offset)
            return target, target.yarn_strain
        P0 = self.model.mesh.node_width_mm * self.model.mesh.columns
        return None, float(np.max(self._node_girths_mm(leg) / P0 - 1.0))

    def _discrete_reference(self, report, leg, target):
        """Put the discretised tube's exact balance beside the circle's in report["reference"] (hoop.discrete_reference)
        where it is a reference: a uniform zone the balance applies to, held at its knitted length, its midsurface on
        a circular rigid leg; near P0, where the two differ by more than the FE tolerance, its note says so."""
        ref = report["reference"]
        if (target is None or not ref["applies"] or self.free_z or self.axial_stretch != 1.0 or self.offset != 0.0
                or "rotation" not in leg.symmetry() or leg.procedure != "rigid"):
            return
        polygon, note = discrete_reference(self.fabric, leg.perimeter_mm, target.pressure_kpa,
                                           extrapolate=self.extrapolate or "linear")
        ref["discrete_pressure_kpa"] = polygon
        if note is not None:
            ref["note"] = f"{ref['note']}; {note}"

    def advance(self, leg, loads=()):
        """Converge the equilibrium on `leg`, continuing from the current state.

        Parameters
        ----------
        leg : Leg
            The leg to reach (lengths in mm).
        loads : tuple, optional
            More items of the System besides the contact (e.g. a bladder's pressure); an item with
            ``on_leg(leg)`` is placed on the leg as scaled along the path.

        Returns
        -------
        Result
            The converged equilibrium on `leg`.

        Raises
        ------
        ConvergenceError
            The load path did not converge.
        """
        with one_blas_thread():
            return self._advance(leg, tuple(loads))

    def _loads_on(self, loads, leg):
        """The scene's load items and `loads`, each on `leg` where it sits on the leg."""
        return [item.on_leg(leg) if hasattr(item, "on_leg") else item for item in (*self.scene_loads, *loads)]

    def _advance(self, leg, loads):
        from ..kernels import threads as kernel_threads

        t_start = time.perf_counter()
        opt, m, offset = self.options, self.model, self.offset
        target, strain_hint = self.reference(leg, self.extrapolate)
        report = self._report(leg)
        self._discrete_reference(report, leg, target)
        if leg_placement_mm(self.fabric, leg) != m.height_offset_mm:
            raise InputError(f"this equilibrium path holds the fabric at z = {m.height_offset_mm:g} mm on the leg; a leg "
                             f"placed at fabric_centre_height_mm {leg.fabric_centre_height_mm:g} needs a path of its own")
        if hasattr(leg, "report"):
            report["leg"] = leg.report(m.height_offset_mm, m.height_offset_mm + self.fabric.mesh.height_mm)
        if leg.equivalent_radius_mm <= self.touching_radius_mm(leg) or leg.gap(m.positions(m.Q), offset).min() >= 0.0:
            # The leg fits inside the relaxed tube (or, not circular, is no longer round than it): no
            # stress; the fabric's bending and compression are not modelled as a load, so no pressure.
            self.reset()
            if self.fabric.zone.uniform:
                slack = self.fabric.zone.initial_perimeter_mm - leg.perimeter_mm - 2 * math.pi * offset
                note = (f"no contact: the leg ({leg.perimeter_mm:g} mm round) fits inside the relaxed fabric "
                        f"(P0 {self.fabric.zone.initial_perimeter_mm:g} mm) with {max(slack, 0.0):.3g} mm to spare, so the "
                        "pressure is 0")
            else:
                note = "no contact: the leg fits inside the relaxed stocking at every height, so the pressure is 0"
            report.update(steps=0, newton_iterations=0, al_updates=0, preconditioner_setups=0, krylov_iterations=0, seed="rest",
                          continued=False, wall_time_s=time.perf_counter() - t_start, note=note)
            contact = RigidContact(leg, np.zeros(len(m.X)), np.zeros(len(m.X)), offset)  # no force anywhere
            return build_result(m, leg, m.positions(m.Q), contact, target, self.extrapolate, report)

        if self._family != leg.family():  # a leg of another shape: the path so far does not lead there
            self.reset()
            self._family = leg.family()
            # off a circle the contact normal is not radial: the penalty couples the radial and
            # circumferential unknowns, so they are preconditioned together
            self.linear = BlockSolver.for_model(self.model, coupled="rotation" not in leg.symmetry())
        continued = bool(self._points)
        # with friction the state depends on the path: no seed jumps over it, the leg grows from rest
        seed = "continued" if continued else ((None if opt.friction > 0 else self._seed(leg)) or "rest")
        progress.stage(f"{m.n_dofs} DOFs, {'sector' if m.sector else 'whole tube'}, from {seed}")
        seeded = seed not in ("continued", "rest")
        radius_start = self._points[-1][0] if self._points else self.touching_radius_mm(leg)
        q = self._points[-1][1] if self._points else m.Q
        multipliers = self._points[-1][2] if self._points else None
        radius_final = leg.equivalent_radius_mm
        penalty = contact_penalties(m, opt, strain_hint)
        penalty_factor = opt.penalty_factor
        setups0 = self.linear.preconditioner_setups
        phases0, wall_start, cpu_start = self.linear.phases.snapshot(), time.perf_counter(), time.process_time()
        krylov0, full0 = self.linear.krylov_iterations, self.linear.full_factorisations
        load = LegScaling(leg, radius_start, radius_final)
        newton_its = al_updates = 0
        history, contact, reason = [], None, ""
        friction = None

        def friction_on(contact, q_try):
            """The friction item of a trial step: anchored where the last converged state left them (from rest:
            where the nodes lie, at the trial's radii); None without friction."""
            if opt.friction <= 0:
                return None
            if self._anchors is None:
                anchors = (m.Q[:, 1].copy(), m.Q[:, 2].copy(), q_try[:, 0].copy())
            else:
                anchors = self._anchors
            return RigidFriction(contact, opt.friction, opt.friction_slip_mm, *anchors, m.contact_nodes)

        def solve_at(s_try):
            nonlocal q, multipliers, contact, reason, newton_its, al_updates, penalty, penalty_factor, friction
            radius_try = load.radius_mm(s_try)
            q_try, multipliers_try = self._predict(leg, radius_try)
            scaled = load.at(s_try)
            contact = RigidContact(scaled, multipliers_try, penalty, offset, contact_smoothing_n(opt, multipliers_try),
                                   m.contact_nodes)
            friction = friction_on(contact, q_try)
            system = self.system.with_items([contact, *([friction] if friction is not None else []),
                                             *self._loads_on(loads, scaled)], phases=self.linear.phases)
            gap_before = np.inf

            def raise_stalled_penalty(gap):
                # Uzawa reduces the gap by about k / (k + penalty) per update: a penalty far below the
                # fabric's stiffness k stalls it, so raise it (never past the default level)
                nonlocal penalty, penalty_factor, gap_before
                if gap > 0.25 * gap_before and penalty_factor < DEFAULT_PENALTY_FACTOR:
                    grow = min(10.0, DEFAULT_PENALTY_FACTOR / penalty_factor)
                    penalty, penalty_factor = penalty * grow, penalty_factor * grow
                    contact.penalty_n_per_mm = penalty
                gap_before = gap

            found = converge(system, q_try, linear=self.linear, rtol=opt.rtol, gap_rtol=opt.gap_rtol, radius_mm=radius_try,
                             max_newton=opt.max_newton, max_updates=opt.max_al_updates, step_limit=self.step_limit,
                             after_update=raise_stalled_penalty)
            self.system = system
            newton_its += found.newton_iterations
            al_updates += found.multiplier_updates
            history.extend(found.residual_histories)
            reason = found.reason
            if found.converged:
                self._points = (([] if seeded else self._points) + [(radius_try, found.state, contact.multiplier_n)])[-2:]
                q, multipliers = found.state, contact.multiplier_n
                if friction is not None:  # the return mapping: the history the next step starts from
                    returned = friction.returned(found.state)
                    self._anchors = (returned.anchor_theta_rad, returned.anchor_z_mm, returned.anchor_radius_mm)
            return found.converged, found.info.iterations

        def start_over_from_rest(s_try):
            """A seed that did not lead the whole tube to equilibrium: start over from rest (True), else a cut."""
            nonlocal seeded, seed, load, q, multipliers
            self.linear.forget()
            if not seeded:
                return False
            seeded, self._points, seed = False, [], f"rest (from the {seed} seed Newton did not converge)"
            self._anchors = None
            load, q, multipliers = LegScaling(leg, self.touching_radius_mm(leg), radius_final), m.Q, None
            return True

        def give_up(s_try, cuts):
            raise ConvergenceError(f"static solve did not converge at leg perimeter {2 * math.pi * load.radius_mm(s_try):.4g} "
                                   f"mm after {cuts - 1} load-step cuts: {reason}")

        first, largest = opt.initial_step, opt.max_step
        if opt.friction > 0:  # a history-dependent path: its steps resolve the slip (measured: validation/friction.py)
            first, largest = min(first, FRICTION_LOAD_STEP), min(largest, FRICTION_LOAD_STEP)
        steps, cuts = follow(solve_at, StepControl(first, largest, max_cuts=opt.max_load_cuts),
                             on_failure=start_over_from_rest, give_up=give_up)
        contact = RigidContact(leg, multipliers, penalty, offset, contact.smoothing_n, m.contact_nodes)
        x = m.positions(q)
        if self.inertia:
            # negative eigenvalues of the converged tangent: > 0 means the state is unstable (bifurcation)
            system = self.system.with_items([contact, *self._loads_on(loads, leg)])
            report["negative_eigenvalues"] = factor_with_inertia(system.evaluate(q)[1])[1]
        report.update(
            continued=continued,
            seeded_from_sector=seed == "sector",
            seed=seed,
            steps=steps,
            load_cuts=cuts,
            newton_iterations=newton_its,
            al_updates=al_updates,
            preconditioner_setups=self.linear.preconditioner_setups - setups0,
            full_factorisations=self.linear.full_factorisations - full0,
            krylov_iterations=self.linear.krylov_iterations - krylov0,
            residual_history=history,
            penetration_mm=contact.penetration_mm(x),
            gap_error_mm=contact.gap_error_mm(x),
            gap_tolerance_mm=opt.gap_rtol * radius_final,
            rtol=opt.rtol,
            penalty_factor=opt.penalty_factor,
            final_penalty_factor=penalty_factor,
            wall_time_s=time.perf_counter() - t_start,
            threads=kernel_threads(),
        )
        report["phases"] = self.linear.phases.report_since(phases0, time.perf_counter() - wall_start,
                                                           time.process_time() - cpu_start)
        if friction is not None:
            report["friction"] = friction_report(friction, q, m)
        result = build_result(m, leg, x, contact, target, self.extrapolate, report)
        if opt.friction > 0:
            result.friction_force_n = friction_forces_on_tube(friction, q, m)
            result.warnings = result.warnings + friction_warnings(opt.friction)
        return result


def friction_forces_on_tube(friction, q, model):
    """The leg's tangential friction force on each node of a whole tube (n, 2) N: (hoop, axial); None on a
    sector (its report's totals are the sector's)."""
    return None if model.sector else friction.forces_n(q)


def friction_report(friction, q, model):
    """The friction's part of the report: coefficient, regularisation, stick / slip node counts, and the
    leg's total hoop and axial friction force (N) and the total normal force (N) on the converged state."""
    forces = friction.forces_n(q)
    if friction.nodes is not None:
        forces = forces * friction.nodes[:, None]
    return {
        "mu": friction.mu,
        "law": "regularised Coulomb: elastic slip distance s0 from an anchor carried along the load path, bound mu x "
               "the normal multiplier (Tresca inside Newton, Coulomb at the multiplier updates' convergence)",
        "slip_mm": friction.slip_mm,
        **friction.state_counts(q),
        "hoop_force_n": float(forces[:, 0].sum()),
        "axial_force_n": float(forces[:, 1].sum()),
        "normal_force_n": float(friction.contact.multiplier_n[friction.nodes].sum() if friction.nodes is not None
                                else friction.contact.multiplier_n.sum()),
    }
