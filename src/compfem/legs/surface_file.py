"""A leg surface file (any surface meshio reads, in mm): reading it, slicing it across an axis, sampling
each slice along rays, and fitting the leg's axis through the slices' centroids. ScannedLeg (scanned.py)
makes its smooth surface from these samples; they work on the input's triangles, not on a Leg.
"""

import contextlib
import io
import warnings
from pathlib import Path

import numpy as np

from ..errors import InputError

#: legs shipped with compfem (data/legs), which a scene may name by file name alone
SHIPPED_LEGS = Path(__file__).parent.parent / "data" / "legs"
#: the shipped body-model leg (MakeHuman base mesh, CC0; see data/legs/README.md)
MAKEHUMAN_LEFT_LEG = SHIPPED_LEGS / "makehuman_left_leg.ply"


def read_surface(path):
    """(points (n, 3) mm, triangles (m, 3)) of a surface file meshio reads; InputError otherwise."""
    import meshio  # here, not at import: `import compfem` stays fast

    path = Path(path)
    if not path.is_file():
        raise InputError(f"leg surface {path}: no such file")
    said = io.StringIO()
    try:  # meshio raises many kinds for a file it cannot parse, prints, and may even exit
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # meshio's STL size check overflows on ASCII files
            mesh = meshio.read(path)
    except (Exception, SystemExit) as exc:
        why = " ".join(said.getvalue().split()) or f"{type(exc).__name__}: {exc}"
        raise InputError(f"leg surface {path}: meshio cannot read it ({why[:200]})".replace("\n", " ")) from None
    triangles = []
    for block in mesh.cells:
        c = np.asarray(block.data)
        if c.ndim != 2 or c.shape[1] < 3 or block.type in ("line", "vertex", "tetra", "hexahedron", "wedge", "pyramid"):
            continue
        triangles += [c[:, [0, k, k + 1]] for k in range(1, c.shape[1] - 1)]  # fan of each polygon
    points = np.asarray(mesh.points, float)
    if not triangles or points.ndim != 2 or points.shape[1] != 3 or not np.all(np.isfinite(points)):
        raise InputError(f"leg surface {path}: no surface faces with finite 3-D points (a leg surface is triangles, "
                         "quads or polygons)")
    return points, np.vstack(triangles)


#: the units a surface file's coordinates may be in, and their size in mm
LENGTH_UNITS_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0}
#: the file axis that points up the leg -> the rotation (rows: the file's x, y, z) to compfem's z up, right-handed:
#: y up as glTF, OBJ and MakeHuman write it, (x, y, z) -> (x, -z, y); x up, (x, y, z) -> (y, z, x)
UP_AXES = {"z": np.eye(3), "y": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),
           "x": np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])}


def to_millimetres_z_up(points, units="mm", up_axis="z"):
    """A surface file's points (n, 3) in mm with z up the leg, from its units ("mm", "cm", "m") and the file
    axis that points up ("z", "y", "x"); InputError naming a unit or axis that is not one of these."""
    if units not in LENGTH_UNITS_MM:
        raise InputError(f"[leg] units must be one of {', '.join(map(repr, LENGTH_UNITS_MM))} (the surface file's), "
                         f"got {units!r}")
    if up_axis not in UP_AXES:
        raise InputError(f"[leg] up_axis must be one of {', '.join(map(repr, UP_AXES))} (the surface file's axis "
                         f"that points up the leg), got {up_axis!r}")
    return (np.asarray(points, float) @ UP_AXES[up_axis].T) * LENGTH_UNITS_MM[units]


def frame_hint(points_mm):
    """A hint (" (...)" or "") at the likely mistake when a surface, read in mm with z up, is not leg-sized
    or lies on its side: its units or its up axis."""
    extent = np.ptp(points_mm, axis=0)
    hints = []
    if extent.max() < 20.0:
        hints.append("is it in metres? [leg] units = \"m\", --leg-units m")
    elif extent.max() < 200.0:
        hints.append("is it in centimetres? [leg] units = \"cm\", --leg-units cm")
    if extent[2] < 0.75 * extent[:2].max():
        hints.append(f"it is longest along its {'xy'[int(np.argmax(extent[:2]))]} axis: is that up the leg? "
                     "[leg] up_axis, --up-axis")
    return f" ({'; '.join(hints)})" if hints else ""


def fit_axis(points, triangles, spacing_mm=5.0, *, near_height_mm=None, window_mm=150.0):
    """(point on the axis, unit direction) of a leg surface, pointing up (+z): the line through the
    centroids of its closed horizontal slices (least squares), refitted twice through the centroids of
    the closed slices across the line so far. With near_height_mm, the refits use only the slices within
    window_mm / 2 of that height along the axis: a leg's axis bends, and the fabric needs its own."""
    origin, direction = np.zeros(3), np.array([0.0, 0.0, 1.0])
    for fit in range(3):
        rotation = axis_frame(direction)
        local = (points - origin) @ rotation
        z = local[:, 2]
        low, high = z.min() + spacing_mm / 2, z.max()
        if near_height_mm is not None and fit > 0:
            if not z.min() <= near_height_mm <= z.max():
                raise InputError(f"fabric_centre_height_mm {near_height_mm:g}: outside the leg surface's heights, "
                                 f"{z.min():.4g} to {z.max():.4g} mm from the floor along its axis"
                                 + frame_hint(points))
            low, high = max(low, near_height_mm - window_mm / 2), min(high, near_height_mm + window_mm / 2)
        centres = []
        for level in np.arange(low, high, spacing_mm):
            seg = slice_at(local, triangles, level)
            if len(seg) >= 3 and is_closed(seg):
                centres.append([*outline_centroid(seg), level])
        if len(centres) < 2:
            raise InputError("leg surface: too few closed slices across its height to fit the leg's axis "
                             f"(give axis=(point, direction)){frame_hint(points)}")
        c = np.array(centres)
        A = np.column_stack([c[:, 2], np.ones(len(c))])
        (ax, bx), (ay, by) = (np.linalg.lstsq(A, c[:, k], rcond=None)[0] for k in (0, 1))
        origin = origin + rotation @ np.array([bx, by, 0.0])
        direction = rotation @ np.array([ax, ay, 1.0])
        direction /= np.linalg.norm(direction)
        origin = axis_on_floor(origin, direction)
    return origin, direction


def axis_on_floor(point, direction):
    """The point where the axis through `point` along `direction` crosses the input's z = 0 (the leg
    frame's origin: heights along the axis then match the input's near z = 0), or `point` if it is level."""
    return point - point[2] / direction[2] * direction if abs(direction[2]) > 1e-9 else point


def axis_frame(direction):
    """Rotation (3, 3) whose columns are e1, e2, e3 = direction, e1 the input x made normal to it."""
    e3 = direction / np.linalg.norm(direction)
    e1 = np.array([1.0, 0.0, 0.0]) - e3[0] * e3
    if np.linalg.norm(e1) < 1e-6:
        e1 = np.array([0.0, 1.0, 0.0]) - e3[1] * e3
    e1 /= np.linalg.norm(e1)
    return np.column_stack([e1, np.cross(e3, e1), e3])


def is_closed(segments):
    """True if the slice's segments close round their own centroid (every end shared by two segments)."""
    ends = np.round(segments.reshape(-1, 2), 6)
    _, counts = np.unique(ends, axis=0, return_counts=True)
    return bool(np.all(counts % 2 == 0))


def slice_at(points, triangles, level):
    """Segments (k, 2, 2) where the plane z = level cuts the triangles (x, y of the two ends). A plane
    through a vertex is moved off it by a micrometre, so that every crossing is of an edge's inside."""
    while np.any(np.abs(points[:, 2] - level) < 1e-6):
        level += 1e-3
    z = points[triangles, 2] - level  # (m, 3)
    above = z > 0
    cut = above.any(axis=1) & ~above.all(axis=1)
    tri, zc = triangles[cut], z[cut]
    ends = []
    for a, b in ((0, 1), (1, 2), (2, 0)):  # per triangle edge, vectorised over triangles
        crosses = (zc[:, a] > 0) != (zc[:, b] > 0)
        t = np.where(crosses, zc[:, a] / np.where(crosses, zc[:, a] - zc[:, b], 1.0), np.nan)
        pa, pb = points[tri[:, a], :2], points[tri[:, b], :2]
        ends.append(pa + t[:, None] * (pb - pa))
    ends = np.stack(ends, axis=1)  # (k, 3, 2), exactly two finite per triangle
    ok = np.isfinite(ends[:, :, 0])
    two = ok.sum(axis=1) == 2
    ends, ok = ends[two], ok[two]
    return ends[ok].reshape(-1, 2, 2)


def outline_centroid(segments):
    """The centroid (2,) of a closed slice's outline (its segments weighted by length)."""
    mid = 0.5 * (segments[:, 0] + segments[:, 1])
    length = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1)
    return length @ mid / length.sum()


def smooth_centres(centres, sigma_levels):
    """Section centres (levels, 2) with the missing ones (nan) filled from their neighbours and smoothed
    by a Gaussian of sigma_levels levels along the leg (the centreline the sections are sampled about)."""
    known = np.all(np.isfinite(centres), axis=1)
    if known.sum() < 2:
        return centres
    k = np.arange(len(centres))
    filled = np.column_stack([np.interp(k, k[known], centres[known, j]) for j in (0, 1)])
    if sigma_levels > 0:
        from scipy.ndimage import gaussian_filter1d  # here, not at import: `import compfem` stays fast

        filled = gaussian_filter1d(filled, sigma_levels, axis=0, mode="nearest")
    return np.where(known[:, None], filled, np.nan)


def ray_radii(segments, angles):
    """Distance (mm) along each ray from the origin at the given angles to the segments it crosses:
    (radius per ray (nan if none), crossings per ray). A segment is crossed when its two ends lie on
    opposite sides of the ray's line (one side half-open, so a ray through a shared end counts once)."""
    d = np.column_stack([np.cos(angles), np.sin(angles)])  # (R, 2)
    a, b = segments[:, 0], segments[:, 1]  # (S, 2)
    cross = lambda u, v: u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]  # noqa: E731
    side_a, side_b = cross(d[:, None, :], a[None]), cross(d[:, None, :], b[None])  # (R, S)
    straddles = (side_a > 0) != (side_b > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = side_a / (side_a - side_b)  # where along the segment the line crosses
        point = a[None] + t[..., None] * (b - a)[None]
        s = np.einsum("rsk,rk->rs", point, d)
    hit = straddles & (s > 0)
    count = hit.sum(axis=1)
    radius = np.where(hit, s, np.inf).min(axis=1)
    return np.where(count > 0, radius, np.nan), count
