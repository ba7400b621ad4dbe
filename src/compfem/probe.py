"""What a pressure sensor reads: a probe between the fabric and the leg.

Two kinds, two kinds of instrument. `Probe(kind="rigid")` models a rigid force sensor (the piezoresistive or
capacitive kind: a FlexiForce or Tekscan cell, usually under a rigid puck): a smooth dome on the leg's surface
that reads the normal force on its sensing face. On the surface unrolled about the probe's centre (s the
distance from it), the surface is raised by h(s) = t (1 - s^2 / b^2)^2 out to the dome's radius
b = (1 + RIM_FRACTION) a, where a = D / 2 is the sensing face's radius and t the centre thickness: the dome
meets the skin with zero slope at b (the gap stays C1; its curvature jumps there), and its rim between a and b
rises from the skin, so that the sensing face's edge is not flat. The fabric turns over that rim into the face:
the reading rises with the thickness from the pressure without a probe (a lens whose rim were the face's own
edge, with zero slope there, would take the same hoop force in and out of the face and read no more until the
fabric bridged its rim). `Probe.on(leg)` is the leg with the dome (`ProbedLeg`, a Leg like any other: the
contact sees only its kinematics), and the reading is the normal force the fabric puts on the sensing face
over its area (`probe_reading_kpa`); the band's statistics leave the whole dome out.

`Probe(kind="bladder")` models a pneumatic instrument (PicoPress, Kikuhime): a sealed air pouch (the
PicoPress's is a flat bladder about 50 mm across holding about 2 ml of air) on the unchanged leg surface: the fabric nodes over its footprint are pushed
out by its uniform gauge pressure p, the footprint's area shared among them in proportion to their
knitted areas (A_a), so that the air between fabric and leg is V = sum A_a g_a (g the gap), and p is
the unknown of the isothermal gas law (p_atm + p) V = p_atm V0. The load is the potential
-p sum A_a g_a at each p (BladderPressure, an item of the System beside the contact), and p is the root of
V(p) - p_atm V0 / (p_atm + p): bracketed in steps of at most 10 % up from the fabric's own pressure,
then Illinois regula falsi, each evaluation a solve continued from the last (about eight). The reading
is p, as the instrument's transducer reads it.

The PicoPress probe is described by Partsch and Mosti (Int Angiol 2010;29:426-430, "Comparison of three
portable instruments to measure compression pressure") as a flat plastic bladder 5 cm across filled
with 2 ml of air; its accuracy against the other pneumatic and piezoresistive sensors is studied in
Sensors 2020, 20, 5777 (doi 10.3390/s20205777).
"""

import math
import time
from dataclasses import asdict, dataclass, replace

import numpy as np

from .errors import InputError, check_positive, check_range
from .legs.base import Leg, Section
from .units import ml_to_mm3, mpa_to_kpa

PROBE_KINDS = ("rigid", "bladder")
ATMOSPHERE_MPA = 0.101325
#: the gas law is solved until (p_atm + p) V / (p_atm V0) - 1 is below this
GAS_LAW_TOLERANCE = 1e-7
#: a rigid lens's dome runs this fraction of the sensing face's radius past it, falling to the skin
RIM_FRACTION = 0.25


@dataclass(frozen=True)
class Probe:
    """A pressure probe on the leg, as clinicians measure a stocking's pressure (see the module doc).

    Parameters
    ----------
    kind : str, optional
        "rigid" (a force sensor: a dome of centre thickness thickness_mm whose rim runs RIM_FRACTION
        of its radius past the sensing face) or "bladder" (a pneumatic sensor: an air pouch holding
        air_volume_ml at atmospheric pressure).
    diameter_mm : float, optional
        The footprint's (sensing face's) diameter (mm), in (0, 300].
    thickness_mm : float, optional
        A rigid probe's centre thickness (mm), in [0, 20]; default 1.
    angle_deg : float, optional
        Where its centre sits round the leg (deg, from the leg's x axis, counter-clockwise).
    height_mm : float, optional
        Its centre's height on the leg (mm); None: the fabric's centre height on the leg.
    air_volume_ml : float, optional
        A bladder's air volume at atmospheric pressure (ml), in (0, 100]; default 2.

    Raises
    ------
    InputError
        An unknown kind, a thickness given to a bladder or an air volume to a rigid probe, or a value
        outside its range.
    """

    kind: str = "rigid"
    diameter_mm: float = 50.0
    thickness_mm: float | None = None
    angle_deg: float = 0.0
    height_mm: float | None = None
    air_volume_ml: float | None = None

    def __post_init__(self):
        if self.kind not in PROBE_KINDS:
            raise InputError(f"probe kind must be one of {', '.join(map(repr, PROBE_KINDS))}, got {self.kind!r}")
        object.__setattr__(self, "diameter_mm", check_positive("probe diameter_mm", self.diameter_mm, upper=300.0,
                                                               unit="mm"))
        if self.kind == "rigid":
            if self.air_volume_ml is not None:
                raise InputError("probe air_volume_ml goes with kind = 'bladder'; a rigid probe takes thickness_mm")
            thickness = 1.0 if self.thickness_mm is None else self.thickness_mm
            object.__setattr__(self, "thickness_mm", check_range("probe thickness_mm", thickness, 0.0, 20.0, unit="mm"))
        else:
            if self.thickness_mm is not None:
                raise InputError("probe thickness_mm goes with kind = 'rigid'; a bladder takes air_volume_ml")
            volume = 2.0 if self.air_volume_ml is None else self.air_volume_ml
            object.__setattr__(self, "air_volume_ml", check_positive("probe air_volume_ml", volume, upper=100.0, unit="ml"))
        object.__setattr__(self, "angle_deg", check_range("probe angle_deg", self.angle_deg, -360.0, 360.0, unit="deg"))
        if self.height_mm is not None:
            object.__setattr__(self, "height_mm", check_range("probe height_mm", self.height_mm, -3000.0, 3000.0,
                                                              unit="mm"))

    @property
    def radius_mm(self):
        """The footprint's radius, diameter / 2 (mm)."""
        return 0.5 * self.diameter_mm

    @property
    def footprint_area_mm2(self):
        """The footprint's area (mm^2)."""
        return math.pi * self.radius_mm**2

    @property
    def dome_radius_mm(self):
        """How far from the centre the probe raises the leg's surface (mm): a lens's dome, a bladder's face."""
        return self.radius_mm * (1.0 + RIM_FRACTION if self.kind == "rigid" else 1.0)

    def on(self, leg, fabric):
        """Put this probe on a leg's surface, under a fabric.

        At height_mm, or the middle of `fabric` as placed on the leg.

        Parameters
        ----------
        leg : Leg
            A rigid leg without a probe.
        fabric : Fabric
            One zone's tube over it.

        Returns
        -------
        ProbedLeg
            The leg with the probe (its ``probe`` at its height); solve the fabric on it and read
            ``res.probe_reading_kpa``.

        Raises
        ------
        InputError
            A leg with a probe already, a soft leg, a stocking, or a fabric that does not cover the footprint
            with half its diameter to spare each side.
        """
        from .reduction import leg_placement_mm

        if isinstance(leg, ProbedLeg):
            raise InputError("one probe per leg: this leg already carries one")
        if leg.procedure == "soft":
            raise InputError(f"probe ({self.kind}, {self.diameter_mm:g} mm across) on a soft leg: not supported yet; "
                             "a probe sits on a rigid leg (cylinder, ellipse, profile or surface)")
        if not fabric.zone.uniform:
            raise InputError("a probe goes on one zone's tube (cf.Fabric), not on a stocking yet: model the zone it "
                             "sits on as a section of its own")
        low = leg_placement_mm(fabric, leg)
        high = low + fabric.mesh.height_mm
        height = 0.5 * (low + high) if self.height_mm is None else self.height_mm
        a = self.radius_mm
        if not (low + 2 * a <= height <= high - 2 * a):
            raise InputError(f"probe at height {height:g} mm ({self.diameter_mm:g} mm across) needs the fabric to cover "
                             f"it with {a:g} mm to spare each side: the fabric spans {low:g} to {high:g} mm (a "
                             f"{4 * a:g} mm fabric at least, the probe at its centre)")
        return ProbedLeg(leg, replace(self, height_mm=float(height)))


@dataclass(frozen=True, eq=False)
class ProbedLeg(Leg):
    """A leg with a probe on it (what `Probe.on` returns): a rigid probe's lens added to its surface r(theta, z).

    See the module doc. A bladder lies flat (its pressure pushes the fabric); the probe breaks every
    symmetry of the leg, so the whole tube is modelled.

    Parameters
    ----------
    leg : Leg
        The rigid leg under the probe.
    probe : Probe
        The probe, at its height (mm).
    """

    leg: Leg
    probe: Probe

    @property
    def underlying(self):
        """The leg without the probe: its equilibrium seeds the whole tube."""
        return self.leg.underlying

    @property
    def procedure(self):
        """A bladder's pressure is closed by its gas law ("bladder"); a lens is rigid contact ("rigid")."""
        return "bladder" if self.probe.kind == "bladder" else "rigid"

    @property
    def fabric_centre_height_mm(self):
        """Where the fabric's centre sits on the leg under the probe (mm)."""
        return self.leg.fabric_centre_height_mm

    @property
    def height_range_mm(self):
        """The heights (low, high) of the leg under the probe (mm), or None."""
        return self.leg.height_range_mm

    @property
    def perimeter_mm(self):
        """The girth of the leg under the probe (mm)."""
        return self.leg.perimeter_mm

    @property
    def _centre(self):
        theta = math.radians(self.probe.angle_deg)
        z = self.probe.height_mm
        return theta, z, float(self.leg.section_radius(theta, z))

    @property
    def centre_point_mm(self):
        """The footprint's centre on the leg's surface (3,) mm."""
        theta0, z0, r0 = self._centre
        point = np.array([r0 * math.cos(theta0), r0 * math.sin(theta0), z0])
        found = self.leg.centreline(np.array([z0]))
        if found is not None:
            point[:2] += found[0][0]
        return point

    def lens(self, theta, z):
        """The lens's height over the leg's surface and its derivatives; 0 outside the dome.

        Parameters
        ----------
        theta : array_like of float
            Angles (rad).
        z : array_like of float
            Heights (mm).

        Returns
        -------
        tuple of numpy.ndarray
            (h mm, h_t mm/rad, h_tt mm/rad^2, h_z dimensionless, h_zz 1/mm, h_tz 1/rad); 0 outside the
            dome (radius Probe.dome_radius_mm).
        """
        theta0, z0, r0 = self._centre
        b, t = self.probe.dome_radius_mm, self.probe.thickness_mm
        u = r0 * (np.angle(np.exp(1j * (theta - theta0))))  # arc length round the leg from the centre, mm
        v = z - z0
        w = 1.0 - (u * u + v * v) / (b * b)
        inside = w > 0
        w = np.where(inside, w, 0.0)
        k = -4.0 * t / (b * b)
        h = t * w * w
        h_u, h_v = k * w * u, k * w * v
        h_uu = k * (w - 2.0 * u * u / (b * b)) * inside
        h_vv = k * (w - 2.0 * v * v / (b * b)) * inside
        h_uv = -2.0 * k * u * v / (b * b) * inside
        return h, r0 * h_u, r0 * r0 * h_uu, h_v, h_vv, r0 * h_uv

    def section(self, theta, z):
        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        base = self.leg.section(theta, z)
        if self.probe.kind != "rigid":
            return base  # a bladder lies flat on the leg: it pushes the fabric (BladderPressure), not the surface
        return Section(*(b + l for b, l in zip(base, self.lens(theta, z))))

    def centreline(self, z):
        return self.leg.centreline(z)

    def with_radius(self, radius_mm):
        return replace(self, leg=self.leg.with_radius(radius_mm))

    def symmetry(self):
        return frozenset()  # the probe breaks every symmetry of the leg

    def screw_symmetry_breaker(self, rise_mm, low_mm, high_mm):
        probe = self.probe
        return (f"a {probe.kind} probe {probe.diameter_mm:g} mm across on the leg at {probe.angle_deg:g} deg, "
                f"{probe.height_mm:g} mm breaks every symmetry of the scene: the whole tube is used")

    def inputs(self):
        """Return the leg under the probe as a scene file's [leg] table (the probe is `scene_tables`' [probe]).

        Returns
        -------
        dict
            The leg's table.
        """
        return self.leg.inputs()

    def scene_tables(self):
        """Return the scene file's [probe] table and the tables of the leg under it.

        Returns
        -------
        dict
            {"probe": ..., "leg": ..., ...} (lengths in mm, angle in deg, volume in ml).
        """
        return {"probe": {k: v for k, v in asdict(self.probe).items() if v is not None}, **self.leg.scene_tables()}

    def family(self):
        return ("probed", self.leg.family(), self.probe)

    def to_input_frame(self, x):
        return self.leg.to_input_frame(x)

    def footprint(self, x, radius_mm=None):
        """Say which points lie over the probe's footprint (its sensing face).

        Parameters
        ----------
        x : numpy.ndarray
            (n, 3) points (mm).
        radius_mm : float, optional
            Within this distance of its centre (mm), default the footprint's radius.

        Returns
        -------
        numpy.ndarray of bool
            (n,) mask.
        """
        local = self.to_local(np.asarray(x, float))
        theta0, z0, r0 = self._centre
        u = r0 * np.angle(np.exp(1j * (np.arctan2(local[:, 1], local[:, 0]) - theta0)))
        radius = self.probe.radius_mm if radius_mm is None else radius_mm
        return u * u + (local[:, 2] - z0) ** 2 < radius**2

    def covered(self, x):
        """Say which points lie over the probe's whole dome (the footprint and a lens's rim): the band leaves them out.

        Parameters
        ----------
        x : numpy.ndarray
            (n, 3) points (mm).

        Returns
        -------
        numpy.ndarray of bool
            (n,) mask.
        """
        return self.footprint(x, self.probe.dome_radius_mm)


def probe_reading_kpa(result):
    """The probe's reading (kPa), None without a probe. Rigid: the fabric's normal force on the lens,
    summed over the fabric nodes over the footprint, over their tributary area on the leg (without a lens:
    the pressure there). Bladder: its gauge pressure at equilibrium."""
    leg = result.leg
    if not isinstance(leg, ProbedLeg):
        return None
    if leg.probe.kind == "bladder":
        return result.report["probe"]["gauge_pressure_kpa"]
    over = leg.footprint(result.positions_mm)
    force = np.sum(result.contact_pressure_kpa[over] * result.nodal_area_mm2[over])
    return float(force / np.sum(result.nodal_area_mm2[over]))


class BladderPressure:
    """The bladder's uniform gauge pressure `pressure_mpa` (MPa) on the fabric nodes over its footprint, an
    item of the System: the potential -p sum_a A_a g_a on `leg` (the leg as scaled along the load path,
    see on_leg), the gap g measured at offset_mm from the leg's surface."""

    def __init__(self, nodes, areas_mm2, pressure_mpa=0.0, *, leg=None, offset_mm=0.0):
        self.nodes, self.areas_mm2, self.pressure_mpa = nodes, areas_mm2, float(pressure_mpa)
        self.leg, self.offset_mm = leg, float(offset_mm)

    def on_leg(self, leg):
        """This load (at its present pressure) on `leg`."""
        return BladderPressure(self.nodes, self.areas_mm2, self.pressure_mpa, leg=leg, offset_mm=self.offset_mm)

    def volume_mm3(self, leg, x, offset_mm=0.0):
        """The air between the fabric over the footprint and the leg, sum A_a g_a (mm^3)."""
        return float(self.areas_mm2 @ leg.gap(x[self.nodes], offset_mm))

    def assemble(self, state, out):
        """The System item: energy, the nodal forces (counted in the reference force, as the contact's) and
        nodal tangents at the state's fabric positions."""
        energy, forces, K = self.potential(self.leg, state.x, self.offset_mm, tangent=out.tangent)
        out.add_energy(energy)
        out.add_cartesian_force(forces, external=True)
        if out.tangent:
            out.add_cartesian_node_blocks(K)


    def potential(self, leg, x, offset_mm, *, tangent=True):
        """(energy N mm, dPi/dx (n, 3), nodal Hessians (n, 3, 3) or None)."""
        p, a, over = self.pressure_mpa, self.areas_mm2, self.nodes
        xs = x[over]
        energy = -p * float(a @ leg.gap(xs, offset_mm))
        forces = np.zeros_like(x)
        forces[over] = -(p * a)[:, None] * leg.gap_gradient(xs)
        K = None
        if tangent:
            K = np.zeros((len(x), 3, 3))
            K[over] = -(p * a)[:, None, None] * leg.gap_hessian(xs)
        return energy, forces, K


def solve_bladder(path, leg):
    """The equilibrium with a bladder probe on `leg` (a ProbedLeg) along `path` (an EquilibriumPath of the
    whole tube): a Result whose report["probe"] has the gauge pressure (kPa), the air volume and the gas
    law's residual. InputError if the air cannot fit (the fabric would stretch past its yarn data)."""
    from .errors import ConvergenceError, YarnStrainOutOfRange

    t_start = time.perf_counter()
    probe, m = leg.probe, path.model
    over = leg.footprint(m.positions(m.Q))
    if not over.any():
        raise InputError(f"probe {probe.diameter_mm:g} mm across: no fabric node over its footprint (refine the fabric)")
    weight = m.reference_nodal_area[over]
    load = BladderPressure(over, probe.footprint_area_mm2 * weight / weight.sum(), offset_mm=path.offset)
    air_mm3 = ml_to_mm3(probe.air_volume_ml)
    solves = newton_iterations = 0

    def imbalance(p):
        """V(p) - p_atm V0 / (p_atm + p) (mm^3) at gauge pressure p (MPa), and the result."""
        nonlocal solves, newton_iterations
        load.pressure_mpa = p
        solves += 1
        try:
            res = path.advance(leg, loads=(load,))
            newton_iterations += res.report.get("newton_iterations", 0)
        except YarnStrainOutOfRange as exc:
            raise InputError(f"probe air_volume_ml {probe.air_volume_ml:g}: the air cannot fit under the fabric at "
                             f"{probe.diameter_mm:g} mm across (the fabric would stretch past its yarn data: {exc})") from None
        return load.volume_mm3(leg, res.positions_mm, path.offset) - ATMOSPHERE_MPA * air_mm3 / (ATMOSPHERE_MPA + p), res

    # Bracket the root upward from the fabric's own pressure p_f (the pouch flat: V = 0 < the air's
    # volume). V(p) is steep above p_f (the fabric balloons off the leg), so each step is a secant from
    # the last two points, at most 10 % up: every solve continues from a nearby state.
    low, (f_low, res) = 0.0, imbalance(0.0)
    high = 1.02e-3 * max(res.mean_pressure_kpa, 0.1)
    f_high, res = imbalance(high)
    while f_high < 0:
        step = -f_high * (high - low) / (f_high - f_low)
        low, f_low, high = high, f_high, high + min(max(step, 0.01 * high), 0.1 * high)
        if high > 1.0:
            raise ConvergenceError(f"probe air_volume_ml {probe.air_volume_ml:g}: no gauge pressure below 1 MPa "
                                   "holds the air under the fabric")
        f_high, res = imbalance(high)
    side = 0
    for _ in range(60):  # Illinois regula falsi on the bracket [low, high]
        p = high - f_high * (high - low) / (f_high - f_low)
        f, res = imbalance(p)
        if abs(f) <= GAS_LAW_TOLERANCE * air_mm3:
            break
        if f > 0:
            high, f_high = p, f
            f_low *= 0.5 if side == 1 else 1.0
            side = 1
        else:
            low, f_low = p, f
            f_high *= 0.5 if side == -1 else 1.0
            side = -1
    else:
        raise ConvergenceError(f"probe: the gas law did not converge in {solves} solves (imbalance {f:.3g} mm^3)")
    volume = load.volume_mm3(leg, res.positions_mm, path.offset)
    res.report["probe"] = _bladder_report(p, volume, air_mm3, (ATMOSPHERE_MPA + p) * volume / (ATMOSPHERE_MPA * air_mm3) - 1,
                                          solves, res.report["wall_time_s"], res.report.get("newton_iterations", 0))
    # the run's figures are the whole reading's (every solve of the gas law's root), not its last solve's
    res.report.update(wall_time_s=time.perf_counter() - t_start, newton_iterations=newton_iterations)
    return res


def _bladder_report(p_mpa, volume_mm3, air_mm3, residual, solves, last_wall_s, last_newton):
    return {"kind": "bladder", "gauge_pressure_kpa": mpa_to_kpa(p_mpa), "air_volume_mm3": volume_mm3,
            "air_volume_at_atmosphere_mm3": air_mm3, "gas_law_residual": residual, "solves": solves,
            "last_solve_wall_time_s": last_wall_s, "last_solve_newton_iterations": last_newton,
            "note": "mean_pressure_kpa and the band statistics leave the probe's footprint out; wall_time_s and "
                    "newton_iterations are the whole reading's (every solve)"}
