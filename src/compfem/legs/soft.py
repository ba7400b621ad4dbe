"""A soft leg: hyperelastic tissue between rigid bones and the skin, the skin in contact with the fabric.

The skin's undeformed shape is a rigid leg's surface (`surface`: a Cylinder, EllipticCylinder or
ScannedLeg with a straight axis); the fabric is first pulled onto it as onto a rigid leg, then the
tissue is softened from a hundred times its stiffness to its own (solvers.soft). The bones are
circles in the section (prismatic along the leg): the first is meshed exactly (the tissue's rays start
on it), further ones hold the tissue nodes inside their circles (a stair-step boundary at the mesh
size).

Bones of the shipped MakeHuman leg (`makehuman_bones`): idealised circles placed by the anatomy every
atlas gives (the tibia anteromedial with its medial face under a thin layer of skin, the fibula
lateral and behind it: e.g. Gray's Anatomy, 42nd ed., the leg's cross-sections; StatPearls, "Anatomy,
Bony Pelvis and Lower Limb: Leg Bones", https://www.statpearls.com/sp/ms/372/43116/); their sizes are
typical adult values (tibial shaft about 24 mm across, fibula about 14 mm), not measured on this body
model, which has no skeleton.
"""

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..errors import InputError, _as_number, check_positive, check_whole
from ..materials.tissue import NeoHookeanTissue
from ..tissue import TissueGrid
from .base import Leg
from .registry import build_leg, register_leg_kind
from .surface_file import MAKEHUMAN_LEFT_LEG

TISSUE_MODELS = ("auto", "3d", "plane-strain", "axisymmetric")
#: a soft leg's section and the rigid shape that gives its skin
SOFT_SECTIONS = {"circle": "cylinder", "ellipse": "ellipse", "surface": "surface"}
#: the keys of each [[leg.bone]] table
BONE_SCHEMA = {"centre_x_mm": "number", "centre_y_mm": "number", "radius_mm": "number"}
MIN_TISSUE_MM = 1.0  # tissue every bone needs between itself and the skin (and between two bones)
#: the tissue's default reach beyond each end of the fabric, in fabric lengths (the leg's height range, or
#: where the bones leave the skin, may end it sooner): far enough that the ends' conditions do not matter
BEYOND_BAND_LENGTHS = 2.0
#: the step (mm) at which the tissue's reach is checked against the bones' fit
REACH_STEP_MM = 5.0
#: the default reach also stops where the tissue over a bone thins below this fraction of its thinnest under
#: the fabric: past there the tissue is a different, thinner layer held by the bone (the MakeHuman ankle's tibia
#: comes within 1.5 mm of the skin 50 mm below the band, its 3-D elements there 0.5 mm thick and 17 mm long).
#: Reaching into it, the MakeHuman ankle's and calf's solves did not converge; cut here, both do
#: (validation/out/soft_leg.md). The stall measured was the contact Newton's crawl from the rigid start (the
#: tissue undeformed, det F >= 0.999), so this is the reach that converges, not a proven mechanism.
REACH_COVER_FRACTION = 0.5


@dataclass(frozen=True)
class Bone:
    """A rigid bone: a circle in the leg's section, held fixed.

    Parameters
    ----------
    centre_x_mm : float, optional
        x of its centre in the leg's own frame, about its axis (mm).
    centre_y_mm : float, optional
        y of its centre (mm).
    radius_mm : float, optional
        Its radius (mm), in (0, 200].

    Raises
    ------
    InputError
        A centre that is not finite or a radius outside (0, 200] mm.
    """

    centre_x_mm: float = 0.0
    centre_y_mm: float = 0.0
    radius_mm: float = 10.0

    def __post_init__(self):
        for name in ("centre_x_mm", "centre_y_mm"):
            v = _as_number(f"bone {name}", getattr(self, name))
            if not math.isfinite(v):
                raise InputError(f"bone {name} must be finite (mm), got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        object.__setattr__(self, "radius_mm", check_positive("bone radius_mm", self.radius_mm, upper=200.0, unit="mm"))

    @property
    def centre_mm(self):
        """The bone's centre (x, y) in the leg's section (mm)."""
        return np.array([self.centre_x_mm, self.centre_y_mm])


@dataclass(frozen=True)
class TissueLayer:
    """A layer of tissue under the skin (or under the layer above it) with its own law.

    Parameters
    ----------
    thickness_mm : float
        The layer's thickness (mm), in (0, 200].
    law : NeoHookeanTissue
        The layer's law.

    Raises
    ------
    InputError
        A thickness outside its range or a law that is not a NeoHookeanTissue.
    """

    thickness_mm: float
    law: NeoHookeanTissue

    def __post_init__(self):
        object.__setattr__(self, "thickness_mm", check_positive("tissue layer thickness_mm", self.thickness_mm,
                                                                 upper=200.0, unit="mm"))
        if not isinstance(self.law, NeoHookeanTissue):
            raise InputError(f"tissue layer law must be a NeoHookeanTissue, got {self.law!r}")


@register_leg_kind
@dataclass(frozen=True, eq=False)
class SoftLeg(Leg):
    """Tissue over bone under the skin `surface`: a leg that deforms under the fabric.

    See the module doc: the fabric is first pulled onto the skin as onto a rigid leg, then the tissue
    is softened from a hundred times its stiffness to its own (solvers.soft).

    Parameters
    ----------
    surface : Leg
        The skin's undeformed shape: a rigid leg with a straight axis (Cylinder, EllipticCylinder,
        ScannedLeg).
    tissue : NeoHookeanTissue, optional
        The deepest tissue's law (all of it without layers); default E 20 kPa, nu 0.49.
    bones : tuple of Bone, optional
        One or more bones (default one 10 mm in radius at the axis).
    layers : tuple of TissueLayer, optional
        Layers from the skin inward, above the deepest tissue.
    model : str, optional
        "auto" (the axisymmetric r-z section on a circle with one bone at its axis under a uniform zone,
        else 3-D), "axisymmetric", "3d" or "plane-strain" (F_zz = 1: the tissue cannot flow along the
        leg; only on request).
    grid : TissueGrid, optional
        Elements round, through each layer (skin inward, then the deep tissue) and the axial size.
    tissue_beyond_mm : float, optional
        How far the tissue runs past each end of the fabric (mm), its ends traction-free; None:
        BEYOND_BAND_LENGTHS fabric lengths (cut short by the leg's height range or where the bones leave
        the skin); 0: the tissue spans the fabric only, its end faces held axially (the confined model).

    Raises
    ------
    InputError
        A surface that is not a straight rigid leg, bones outside the skin or overlapping, layers
        thicker than the tissue, or a grid or model outside its range.
    """

    shape = "soft"
    scene_keys = {"section": tuple(SOFT_SECTIONS), "perimeter_mm": "number", "aspect_ratio": "number",
                  "surface": "string", "harmonics": "whole", "smoothing_mm": "number",
                  "fabric_centre_height_mm": "number", "scale": "number", "bone_radius_mm": "number", "bone": BONE_SCHEMA}
    takes_tissue = True
    procedure = "soft"

    surface: Leg
    tissue: NeoHookeanTissue = field(default_factory=lambda: NeoHookeanTissue(20.0, 0.49))
    bones: tuple = (Bone(),)
    layers: tuple = ()
    model: str = "auto"
    grid: TissueGrid | None = None
    tissue_beyond_mm: float | None = None

    def __post_init__(self):
        if not isinstance(self.surface, Leg) or isinstance(self.surface, SoftLeg) or self.surface.underlying is not self.surface:
            raise InputError(f"a soft leg's surface must be a rigid leg (Cylinder, EllipticCylinder, ScannedLeg), got "
                             f"{type(self.surface).__name__}")
        if self.surface.centreline(np.zeros(1)) is not None:
            raise InputError("a soft leg needs a straight axis: read the surface with centreline = false")
        if not isinstance(self.tissue, NeoHookeanTissue):
            raise InputError(f"tissue must be a NeoHookeanTissue, got {self.tissue!r}")
        bones = tuple(self.bones) if isinstance(self.bones, (list, tuple)) else (self.bones,)
        if not bones or not all(isinstance(b, Bone) for b in bones):
            raise InputError(f"bones must be one or more Bone (centre_x_mm, centre_y_mm, radius_mm), got {self.bones!r}")
        object.__setattr__(self, "bones", bones)
        layers = tuple(self.layers)
        if not all(isinstance(layer, TissueLayer) for layer in layers):
            raise InputError(f"layers must be TissueLayer (thickness_mm, law), got {self.layers!r}")
        object.__setattr__(self, "layers", layers)
        if self.model not in TISSUE_MODELS:
            raise InputError(f"tissue model must be one of {TISSUE_MODELS}, got {self.model!r}")
        grid = self.grid or default_grid(len(layers))
        if not isinstance(grid, TissueGrid):
            raise InputError(f"grid must be a TissueGrid, got {grid!r}")
        check_whole("tissue grid around", grid.around, 8, 2048)
        radial = tuple(grid.radial) if isinstance(grid.radial, (list, tuple)) else (grid.radial,)
        if len(radial) != len(layers) + 1:
            raise InputError(f"tissue grid radial gives elements for {len(radial)} layers; the tissue has {len(layers)} "
                             f"layer(s) over the deep tissue, so it needs {len(layers) + 1} numbers (skin inward)")
        for n in radial:
            check_whole("tissue grid radial (elements per layer)", n, 1, 256)
        check_positive("tissue grid axial_size_mm", grid.axial_size_mm, upper=1000.0, unit="mm")
        object.__setattr__(self, "grid", replace(grid, radial=tuple(int(n) for n in radial)))
        if self.tissue_beyond_mm is not None:
            beyond = _as_number("tissue beyond_mm", self.tissue_beyond_mm)
            if not (math.isfinite(beyond) and 0.0 <= beyond <= 1000.0):
                raise InputError(f"tissue beyond_mm (the tissue past each end of the fabric) must lie in [0, 1000] mm, "
                                 f"got {self.tissue_beyond_mm!r}")
            object.__setattr__(self, "tissue_beyond_mm", beyond)
        self.check_fits()

    @classmethod
    def check_table(cls, table):
        """Check nothing here: the section's rigid kind checks the keys it is given (see `from_table`).

        Parameters
        ----------
        table : dict
            The [leg] table without its shape.
        """

    @classmethod
    def from_table(cls, table, base_dir=".", tissue=None):
        """Build a SoftLeg from a [leg] table of shape "soft" and the scene's [tissue] table.

        The skin is the rigid kind of ``section`` built from the other keys.

        Parameters
        ----------
        table : dict
            The [leg] table without its shape: ``section`` ("circle", "ellipse", "surface", ...), the skin's
            keys (lengths in mm), ``bone_radius_mm`` or [[leg.bone]] tables.
        base_dir : str or path-like, optional
            The folder relative paths are read from.
        tissue : dict, optional
            The [tissue] table: E_kpa (kPa), nu (dimensionless), model, around, radial, axial_size_mm (mm),
            [[tissue.layer]] tables.

        Returns
        -------
        SoftLeg or None
            The leg, or None if the table does not give the skin's size.

        Raises
        ------
        InputError
            Both bone_radius_mm and bone tables, a surface without its bones, a layer without its thickness.
        """
        lg, tissue = dict(table), tissue or {}
        section = lg.pop("section", "circle")
        bone_radius = lg.pop("bone_radius_mm", None)
        bones = lg.pop("bone", None)
        if bone_radius is not None and bones is not None:
            raise InputError("[leg] give bone_radius_mm (one bone at the axis) or [[leg.bone]] tables, not both")
        surface = build_leg({**lg, "shape": SOFT_SECTIONS[section]}, base_dir)
        if surface is None:
            return None
        if bones is not None:
            bones = tuple(Bone(**b) for b in bones)
        elif bone_radius is not None:
            bones = (Bone(0.0, 0.0, check_positive("[leg] bone_radius_mm", bone_radius, upper=200.0, unit="mm")),)
        elif section == "surface" and Path(surface.source).name == MAKEHUMAN_LEFT_LEG.name:
            bones = makehuman_bones(surface, surface.fabric_centre_height_mm)
        elif section == "surface":
            raise InputError("[leg] a soft leg on a surface needs its bones: [[leg.bone]] tables (centre_x_mm, "
                             "centre_y_mm, radius_mm in the leg's frame)")
        else:
            bones = (Bone(),)
        for k, t in enumerate(tissue.get("layer", [])):
            if "thickness_mm" not in t:
                raise InputError(f"[[tissue.layer]] {k + 1} needs thickness_mm (mm, from the skin inward)")
        layers = tuple(TissueLayer(t["thickness_mm"], NeoHookeanTissue(t.get("E_kpa", tissue.get("E_kpa", 20.0)),
                                                                        t.get("nu", tissue.get("nu", 0.49))))
                       for t in tissue.get("layer", []))
        grid = default_grid(len(layers))
        grid = TissueGrid(tissue.get("around", grid.around), tuple(tissue.get("radial", grid.radial)),
                          tissue.get("axial_size_mm", grid.axial_size_mm))
        return cls(surface, NeoHookeanTissue(tissue.get("E_kpa", 20.0), tissue.get("nu", 0.49)), bones, layers,
                   tissue.get("model", "auto"), grid, tissue.get("beyond_mm"))

    # -- geometry checks ------------------------------------------------------------------------------
    def check_fits(self, heights_mm=None):
        """Check that the bones lie inside the skin and apart, and the layers leave deep tissue.

        Parameters
        ----------
        heights_mm : array_like of float, optional
            Heights to check at (mm); default the fabric's centre (the solve checks every height it meshes).

        Raises
        ------
        InputError
            A bone that leaves or touches the skin, bones that overlap, or layers thicker than the tissue.
        """
        heights = [self.fabric_centre_height_mm] if heights_mm is None else np.unique(heights_mm)
        theta = np.linspace(0.0, 2 * np.pi, 256, endpoint=False)
        cover = self.bone_cover_mm(heights)
        for z, row in zip(heights, cover):
            for k, (bone, clearance) in enumerate(zip(self.bones, row)):
                if clearance < MIN_TISSUE_MM:
                    what = "leaves the skin" if clearance < 0 else "touches the skin"
                    raise InputError(
                        f"bone {k + 1} (centre ({bone.centre_x_mm:g}, {bone.centre_y_mm:g}) mm, radius {bone.radius_mm:g} mm) "
                        f"{what} at z = {z:.4g} mm: it must lie inside the section with at least {MIN_TISSUE_MM:g} mm of "
                        f"tissue round it (clearance {clearance:.3g} mm)")
            for a in range(len(self.bones)):
                for b in range(a):
                    A, B = self.bones[a], self.bones[b]
                    if np.linalg.norm(A.centre_mm - B.centre_mm) < A.radius_mm + B.radius_mm + MIN_TISSUE_MM:
                        raise InputError(f"bones {b + 1} and {a + 1} overlap or touch: their centres must be at least "
                                         f"the sum of their radii plus {MIN_TISSUE_MM:g} mm apart")
        if self.layers:
            depth = float(np.min(self.tissue_depth_mm(theta, heights)))
            total = sum(layer.thickness_mm for layer in self.layers)
            if total >= depth - MIN_TISSUE_MM:
                raise InputError(f"tissue layers: {total:g} mm of layers is thicker than the tissue, which is {depth:.3g} mm "
                                 f"deep between the skin and the bone at its thinnest (the layers must leave at least "
                                 f"{MIN_TISSUE_MM:g} mm of deep tissue)")

    def bone_cover_mm(self, heights_mm):
        """The thinnest tissue between each bone and the skin, at each height.

        Measured from the bone's circle (256 points) out along the rays from the section's centre to the skin
        (negative where the bone leaves the skin).

        Parameters
        ----------
        heights_mm : array_like of float
            Heights (mm).

        Returns
        -------
        numpy.ndarray
            (heights, bones) cover (mm).
        """
        z = np.atleast_1d(np.asarray(heights_mm, float))
        theta = np.linspace(0.0, 2 * np.pi, 256, endpoint=False)
        ring = np.column_stack([np.cos(theta), np.sin(theta)])
        out = np.empty((len(z), len(self.bones)))
        for k, bone in enumerate(self.bones):
            p = bone.centre_mm + bone.radius_mm * ring
            angle, r = np.arctan2(p[:, 1], p[:, 0]), np.hypot(p[:, 0], p[:, 1])
            skin = self.surface.section_radius(np.tile(angle, len(z)), np.repeat(z, len(p))).reshape(len(z), len(p))
            out[:, k] = np.min(skin - r, axis=1)
        return out

    def ray_length_mm(self, theta, z):
        """Distance from the main bone's centre to the skin along rays about it.

        By bisection on the surface's r(theta, z).

        Parameters
        ----------
        theta : array_like of float
            Ray angles about the bone's centre (rad).
        z : array_like of float
            Heights (mm), broadcast with theta.

        Returns
        -------
        numpy.ndarray
            The distances (mm), flattened.
        """
        theta, z = np.broadcast_arrays(np.asarray(theta, float), np.asarray(z, float))
        theta, z = theta.ravel(), z.ravel()
        c = self.bones[0].centre_mm
        e = np.column_stack([np.cos(theta), np.sin(theta)])
        lo, hi = np.zeros(len(theta)), np.full(len(theta), 4.0 * self.surface.equivalent_radius_mm + np.hypot(*c))
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            p = c + mid[:, None] * e
            outside = np.hypot(p[:, 0], p[:, 1]) > self.surface.section_radius(np.arctan2(p[:, 1], p[:, 0]), z)
            hi, lo = np.where(outside, mid, hi), np.where(outside, lo, mid)
        return 0.5 * (lo + hi)

    def tissue_depth_mm(self, theta, z):
        """Tissue depth between the skin and the main bone along its rays.

        Parameters
        ----------
        theta : array_like of float
            Ray angles about the bone's centre (rad).
        z : array_like of float
            Heights (mm).

        Returns
        -------
        numpy.ndarray
            (heights, angles) depths (mm).
        """
        T, Z = np.meshgrid(np.asarray(theta, float), np.asarray(z, float))
        return self.ray_length_mm(T, Z).reshape(T.shape) - self.bones[0].radius_mm

    # -- what the scene analysis asks ----------------------------------------------------------------
    def axisymmetric(self):
        """Say whether the soft leg is invariant under rotation about its axis.

        Returns
        -------
        bool
            True for a circular skin with one bone at the axis.
        """
        bone = self.bones[0]
        return ({"rotation", "translation"} <= self.surface.symmetry() and len(self.bones) == 1
                and bone.centre_x_mm == 0.0 and bone.centre_y_mm == 0.0)

    def tissue_model(self, fabric):
        """Choose the tissue model for a fabric on this leg, and say why.

        Parameters
        ----------
        fabric : Fabric or Stocking
            The fabric pressing the leg.

        Returns
        -------
        model : str
            "axisymmetric", "plane-strain" or "3d".
        why : str
            The reason, for the result's report.

        Raises
        ------
        InputError
            "axisymmetric" asked for a scene that is not.
        """
        prismatic = "translation" in self.surface.symmetry()
        if self.model == "axisymmetric" and not (self.axisymmetric() and fabric.zone.uniform):
            raise InputError("tissue model 'axisymmetric' needs a circular leg with one bone at its axis under a uniform "
                             "zone; use 'plane-strain' or '3d'")
        if self.model != "auto":
            return self.model, f"{self.model} tissue model requested"
        if self.axisymmetric() and fabric.zone.uniform:
            return "axisymmetric", ("a circular leg with one bone at its axis under a uniform zone: the scene is "
                                    "axisymmetric, so the tissue is its r-z section (running past the fabric, free to "
                                    "flow out from under it) under the fabric's normal force, spread evenly over the "
                                    "fabric's height, and the fabric is its screw-periodic sector on the pressed skin's "
                                    "mean radius r' under it (the hoop balance p = N / r')")
        if prismatic and fabric.zone.uniform:
            why = ("a prismatic leg that is not axisymmetric: the tissue under the band flows along the leg (plane "
                   "strain would hold it; ask for 'plane-strain' to have it)")
        else:
            why = "the leg varies along its height" if not prismatic else "the stocking's zones load the leg unevenly along it"
        return "3d", f"{why}: the tissue is meshed in 3-D"

    def tissue_reach_mm(self, low_mm, high_mm):
        """How far the tissue runs past each end of the fabric.

        `tissue_beyond_mm`, or BEYOND_BAND_LENGTHS fabric lengths, cut short at the leg's height range and at
        the last height (in REACH_STEP_MM steps) where the bones fit inside the skin; the default reach also
        at the last height where the tissue over every bone is at least REACH_COVER_FRACTION of its thinnest
        under the fabric (`bone_cover_mm`).

        Parameters
        ----------
        low_mm, high_mm : float
            The fabric's span on the leg (mm).

        Returns
        -------
        tuple
            (below (mm), above (mm), what cut either short ("" if nothing did)).
        """
        default = self.tissue_beyond_mm is None
        want = BEYOND_BAND_LENGTHS * (high_mm - low_mm) if default else self.tissue_beyond_mm
        reach, why = [want, want], ["", ""]
        limits = self.height_range_mm or (-math.inf, math.inf)
        # the thinnest tissue over each bone under the fabric, and what the default reach keeps of it
        band = np.clip(np.linspace(low_mm, high_mm, max(2, int(np.ceil((high_mm - low_mm) / REACH_STEP_MM)) + 1)),
                       *limits)
        keep = REACH_COVER_FRACTION * self.bone_cover_mm(band).min(axis=0)
        for side, (edge, sign, bound) in enumerate(((low_mm, -1.0, limits[0]), (high_mm, 1.0, limits[1]))):
            where = "below" if sign < 0 else "above"
            room = abs(bound - edge)
            if room < reach[side]:
                reach[side] = max(room, 0.0)
                why[side] = f"{where}: the leg's surface ends"
            steps = np.minimum(np.arange(REACH_STEP_MM, reach[side] + REACH_STEP_MM, REACH_STEP_MM), reach[side])
            for d in steps:
                z = edge + sign * d
                try:
                    self.check_fits([z])
                except InputError:
                    reach[side] = max(float(d) - REACH_STEP_MM, 0.0)
                    why[side] = f"{where}: the bones leave the skin past {edge + sign * reach[side]:.4g} mm"
                    break
                cover = self.bone_cover_mm([z])[0]
                if default and np.any(cover < keep):
                    k = int(np.argmax(keep - cover))
                    reach[side] = max(float(d) - REACH_STEP_MM, 0.0)
                    why[side] = (f"{where}: past {edge + sign * reach[side]:.4g} mm the tissue over bone {k + 1} thins "
                                 f"below {REACH_COVER_FRACTION:g} of its thinnest under the fabric ({cover[k]:.3g} < "
                                 f"{keep[k]:.3g} mm at {z:.4g} mm)")
                    break
        return reach[0], reach[1], "; ".join(w for w in why if w)

    def layer_laws(self):
        """List each layer's law, skin inward, the deep tissue last.

        Returns
        -------
        list of NeoHookeanTissue
            The laws.
        """
        return [layer.law for layer in self.layers] + [self.tissue]

    def layer_depths_mm(self):
        """Depth below the skin of each layer's inner face.

        Returns
        -------
        list of float
            The depths (mm).
        """
        return list(np.cumsum([layer.thickness_mm for layer in self.layers]))

    # -- the rigid surface's protocol, delegated --------------------------------------------------
    @property
    def perimeter_mm(self):
        """The skin's girth at the fabric's centre (mm)."""
        return self.surface.perimeter_mm

    @property
    def fabric_centre_height_mm(self):
        """Where the fabric's centre sits on the skin (mm)."""
        return self.surface.fabric_centre_height_mm

    @property
    def height_range_mm(self):
        """The heights (low, high) the skin is defined over (mm), or None."""
        return self.surface.height_range_mm

    def section(self, theta, z):
        return self.surface.section(theta, z)

    def girth_mm(self, z=0.0):
        return self.surface.girth_mm(z)

    def with_radius(self, radius_mm):
        """Refuse: a soft leg is solved at its own size.

        Parameters
        ----------
        radius_mm : float
            The equivalent radius asked for (mm).

        Raises
        ------
        InputError
            Always: sweep the perimeter of a rigid leg instead.
        """
        raise InputError("a soft leg is solved at its own size: sweep the perimeter of a rigid leg instead")

    def at_height(self, fabric_centre_height_mm):
        return replace(self, surface=self.surface.at_height(fabric_centre_height_mm))

    def symmetry(self):
        return frozenset()

    def screw_symmetry_breaker(self, rise_mm, low_mm, high_mm):
        if self.model in ("auto", "axisymmetric") and self.axisymmetric():
            return None  # the fabric's sector on the pressed skin's radius (solvers.soft)
        return ("a soft leg: the fabric presses its tissue, which is meshed round the whole section, so the fabric "
                "is modelled as the whole tube over it")

    def family(self):
        return ("soft", self.surface.family(), self.tissue, self.bones, self.layers, self.model, self.grid,
                self.tissue_beyond_mm)

    def to_input_frame(self, x):
        return self.surface.to_input_frame(x)

    def report(self, low_mm=None, high_mm=None):
        """Say what the leg is made of, for the result's report.

        Parameters
        ----------
        low_mm : float, optional
            Lowest height of the fabric (mm), passed to the skin's report.
        high_mm : float, optional
            Highest height of the fabric (mm).

        Returns
        -------
        dict
            The skin's report (a scanned skin's), the tissue's table and the bones.
        """
        base = self.surface.report(low_mm, high_mm) if hasattr(self.surface, "report") else {}
        return {**base, "tissue": self.tissue_inputs(), "bones": [vars(b) for b in self.bones]}

    def tissue_inputs(self):
        """Return the tissue as a scene file's [tissue] table.

        Returns
        -------
        dict
            law, E_kpa (kPa), nu, model, around, radial, axial_size_mm (mm), the layers and beyond_mm (mm) where set.
        """
        table = {"law": self.tissue.law, "E_kpa": self.tissue.E_kpa, "nu": self.tissue.nu, "model": self.model,
                 "around": self.grid.around, "radial": list(self.grid.radial), "axial_size_mm": self.grid.axial_size_mm,
                 "layer": [{"thickness_mm": l.thickness_mm, "E_kpa": l.law.E_kpa, "nu": l.law.nu} for l in self.layers]}
        if self.tissue_beyond_mm is not None:
            table["beyond_mm"] = self.tissue_beyond_mm
        return table

    def scene_tables(self):
        """Return the scene file's [leg] and [tissue] tables.

        Returns
        -------
        dict
            {"leg": inputs(), "tissue": tissue_inputs()}.
        """
        return {"leg": self.inputs(), "tissue": self.tissue_inputs()}

    def inputs(self):
        """Return the leg as a scene file's [leg] table (the tissue's is `tissue_inputs`).

        Returns
        -------
        dict
            The skin's keys with shape "soft", its section and its bones.
        """
        table = dict(self.surface.inputs())
        rigid = table.pop("shape")
        table["section"] = {"cylinder": "circle"}.get(rigid, rigid)
        table["shape"] = "soft"
        table["bone"] = [dict(vars(b)) for b in self.bones]
        return table

    def warnings(self):
        """List the tissue's implausible but possible values, naming the likely mistake.

        Returns
        -------
        list of str
            One warning per implausible modulus, the deep tissue's and each layer's.
        """
        out = self.tissue.warnings("tissue")
        for k, layer in enumerate(self.layers):
            out += layer.law.warnings(f"tissue layer {k + 1}")
        return out


def default_grid(n_layers):
    return TissueGrid(around=128, radial=(2,) * n_layers + (6 if n_layers == 0 else 4,), axial_size_mm=5.0)


def makehuman_bones(leg, z_mm, *, span_mm=60.0, tibia_radius_mm=12.0, fibula_radius_mm=7.0, tibia_cover_mm=5.0,
                    fibula_cover_mm=15.0):
    """(tibia, fibula) as Bone circles in the shipped MakeHuman left leg's frame about height z_mm (see the
    module doc): the tibia's centre on the ray 30 deg medial of straight ahead (the shin faces -y, the
    body's midline -x for the left leg) with at least tibia_cover_mm of tissue over it, the fibula's on the
    ray 30 deg behind lateral (+x) with fibula_cover_mm over it, over the heights z_mm -+ span_mm / 2 (the
    bones are prismatic, the leg tapers). Rays from the section's centre."""
    heights = np.clip(np.linspace(z_mm - 0.5 * span_mm, z_mm + 0.5 * span_mm, 13), *leg.height_range_mm)

    def placed(direction_input, radius, cover):
        d = leg.rotation.T @ np.array([*direction_input, 0.0])
        theta = math.atan2(d[1], d[0])
        r = float(np.min(leg.section_radius(np.full(len(heights), theta), heights)))
        distance = r - cover - radius
        return Bone(distance * math.cos(theta), distance * math.sin(theta), radius)

    ahead, medial, lateral, behind = np.array([0.0, -1.0]), np.array([-1.0, 0.0]), np.array([1.0, 0.0]), np.array([0.0, 1.0])
    c30, s30 = math.cos(math.radians(30)), math.sin(math.radians(30))
    tibia = placed(c30 * ahead + s30 * medial, tibia_radius_mm, tibia_cover_mm)
    fibula = placed(c30 * lateral + s30 * behind, fibula_radius_mm, fibula_cover_mm)
    return tibia, fibula
