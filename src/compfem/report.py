"""A design's report: one self-contained HTML page (`compfem report`, `Result.report_html`, `compfem batch --report`).

The page needs no network: its pictures are inline PNGs (data: URLs, drawn by the figures of export.py,
plots.py and graduation.py), its style and its 3-D view are inline too. The 3-D view is a small WebGL
viewer of this module's own (pyvista's export_html is deprecated in pyvista 0.49 and needs the trame,
trame-vtk and trame-pyvista packages, none installed, for a vtk.js page of several MB): the deformed fabric
coloured by the local pressure (one unit cell windows, as the maps), turned with the mouse and zoomed with
the wheel.

A report is made from a solved Result (`report_data`), or from the folder `compfem solve --export` wrote
(`read_export`: result.json for the numbers, its PNG figures and fabric.vtu for the 3-D view) without
solving again; both give the same ReportData, which `render_html` lays out.
"""

import base64
import datetime
import hashlib
import html
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import observables, standards
from .atomic import atomic_write
from .export import section_pressure_figure, unrolled_map_figure
from .errors import ConvergenceError, InputError
from .units import kpa_to_mmhg, mmhg_to_kpa
from .version import __version__

#: the 3-D view shows at most this many quads (a finer tube is shown on every k-th node row and column): below
#: 65536 vertices, which WebGL 1 draws with 16-bit indices (a mesh that cannot be thinned so takes 32-bit ones)
MAX_VIEW_QUADS = 30_000
#: the figures' resolution (pixels per inch), as the export's PNG files
FIGURE_DPI = 120
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: the figures of a report and the export's file each is read from
FIGURES = {"profile": "pressure_profile.png", "unrolled": "pressure_unrolled.png", "section": "pressure_section.png"}
FIGURE_CAPTIONS = {
    "profile": "Pressure profile p(z) along the stocking: band mean per course row (the spread round the leg shaded), "
               "the measuring points, the local hoop balance dashed.",
    "unrolled": "Unrolled map: the local contact pressure (one unit cell windows) against the angle round the leg and "
                "the height.",
    "section": "Section: the pressure round the leg on the course at the headline's height, with the uniform hoop "
               "tension times the section's curvature (N kappa, Laplace's law locally).",
}
BELOW_COLOUR, ABOVE_COLOUR = "#d3d3d3", "#ff0000"  # export.BELOW_SCALE_COLOUR (lightgrey) and ABOVE_SCALE_COLOUR (red)


@dataclass
class ReportData:
    """What a report shows, from a solved result or an export folder.

    summary     the result's summary (result.json's numbers: Result.summary)
    scene       the result's inputs in the scene-file layout (Result.inputs, result.json's "scene")
    figures     {"profile" | "unrolled" | "section": PNG bytes}; a figure not there has its reason in `missing`
    missing     {figure or "view": why it is not in the report}
    view        the 3-D view's mesh (view_mesh), or None (its reason in missing["view"])
    provenance  what the result carries about where it came from (compfem version; the git commit and the
                libraries' versions where the result records them under "provenance")
    source      where the numbers come from, in words
    """

    summary: dict
    scene: dict
    figures: dict = field(default_factory=dict)
    missing: dict = field(default_factory=dict)
    view: dict | None = None
    provenance: dict = field(default_factory=dict)
    source: str = ""


# -- the data ----------------------------------------------------------------------------------------

def scene_hash(scene_tables):
    """The hash of a result's inputs: equal scenes give equal hashes.

    Parameters
    ----------
    scene_tables : dict
        the scene tables (Result.inputs, result.json's "scene"); a compfem_version key is left out

    Returns
    -------
    str
        the sha256 (64 hex digits) of the tables as canonical JSON; its first 16 digits are compfem.batch.scene_id
        of the same scene
    """
    tables = {k: v for k, v in scene_tables.items() if k != "compfem_version"}
    return hashlib.sha256(json.dumps(tables, sort_keys=True, default=str).encode()).hexdigest()


def _yarn_hashes(scene_tables):
    """{where: sha256} of every yarn curve in a result's scene tables ("yarn", "zone ankle: yarn", ...)."""
    out = {}
    if isinstance(scene_tables.get("yarn"), dict) and "sha256" in scene_tables["yarn"]:
        out["yarn"] = scene_tables["yarn"]["sha256"]
    zones = scene_tables.get("zone")
    for zone in zones if isinstance(zones, list) else ():
        if isinstance(zone.get("yarn"), dict) and "sha256" in zone["yarn"]:
            out[f"zone {zone.get('name')}: yarn"] = zone["yarn"]["sha256"]
    return out


def _provenance_of(scene_tables, recorded=None):
    """The provenance a report shows: compfem's version (from the scene tables), the scene hash, the yarn curves'
    hashes, and whatever the result records under "provenance" (recorded: a dict, e.g. the git commit and the
    libraries' versions)."""
    out = {"compfem_version": scene_tables.get("compfem_version"), "scene_sha256": scene_hash(scene_tables),
           **{f"{where} sha256": digest for where, digest in _yarn_hashes(scene_tables).items()}}
    for key, value in (recorded or {}).items():
        out.setdefault(key, value)
    return out


def _view_colour_range(summary):
    """(low, high) kPa of the 3-D view's colour scale from a summary: the band's local pressures (a stocking's: its
    whole band less the cut edges) with the margin of export.band_colour_range (5 % of the span, or 10 % of the
    headline), so that the cut edges do not set it."""
    stocking = summary.get("zone") == "stocking"
    prefix = "stocking_band" if stocking else "band"
    low, high = summary.get(f"{prefix}_min_pressure_kpa"), summary.get(f"{prefix}_max_pressure_kpa")
    if low is None or high is None:
        return 0.0, 1.0
    headline = summary.get("mean_pressure_kpa") or 0.0
    pad = max(0.05 * (high - low), 0.1 * abs(headline), 1e-6)
    return max(0.0, low - pad), high + pad


def element_rows_of(quads):
    """The element rows per column of a tube's quads, read from their numbering.

    Parameters
    ----------
    quads : array (n, 4) of int
        node numbers of each quad, numbered column by column as mesh.TubeMesh.cells (cell a * rows + b, its
        corner 3 the next cell's corner 0 along a column)

    Returns
    -------
    int or None
        the rows per column; None where the quads are not so numbered
    """
    quads = np.asarray(quads)
    if len(quads) < 2:
        return None
    breaks = np.flatnonzero(quads[:-1, 3] != quads[1:, 0])
    if not breaks.size:
        return None
    rows = int(breaks[0]) + 1
    if len(quads) % rows or not np.array_equal(breaks + 1, np.arange(rows, len(quads), rows)):
        return None
    return rows


def view_mesh(points_mm, quads, pressure_kpa, clim_kpa, *, element_rows=None, max_quads=MAX_VIEW_QUADS):
    """The 3-D view's mesh: the fabric's quads (n, 4) on its points (mm), at most `max_quads` of them (a finer tube,
    numbered column by column with `element_rows` per column, is shown on every k-th node row and column), each
    point's pressure (kPa) coded 1-254 over clim_kpa, 0 below it and 255 above.

    Returns
    -------
    dict
        points_mm (m, 3) float32 about `centre_mm`, triangles (t, 3) vertex indices, codes (m,) uint8, clim_kpa,
        centre_mm (3,), radius_mm (the largest distance of a point from the centre), every (k), quads (shown)
    """
    points_mm = np.asarray(points_mm, float)
    quads = np.asarray(quads, np.int64)
    pressure_kpa = np.asarray(pressure_kpa, float)
    every = 1
    if element_rows and len(quads) % element_rows == 0 and len(quads) > max_quads:
        every = math.ceil(math.sqrt(len(quads) / max_quads))
        while (math.ceil(len(quads) // element_rows / every) * math.ceil(element_rows / every)) > max_quads:
            every += 1
        columns = len(quads) // element_rows
        a0, b0 = (g.ravel() for g in np.meshgrid(np.arange(0, columns, every), np.arange(0, element_rows, every),
                                                 indexing="ij"))
        a1, b1 = np.minimum(a0 + every, columns) - 1, np.minimum(b0 + every, element_rows) - 1
        quads = np.column_stack([quads[a0 * element_rows + b0, 0], quads[a1 * element_rows + b0, 1],
                                 quads[a1 * element_rows + b1, 2], quads[a0 * element_rows + b1, 3]])
    used, inverse = np.unique(quads, return_inverse=True)
    quads = inverse.reshape(quads.shape)
    points, pressure = points_mm[used], pressure_kpa[used]
    low, high = (float(v) for v in clim_kpa)
    scaled = (pressure - low) / max(high - low, 1e-300)
    codes = np.where(scaled < 0, 0, np.where(scaled > 1, 255, 1 + np.round(np.clip(scaled, 0, 1) * 253))).astype(np.uint8)
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    relative = points - centre
    triangles = np.vstack([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    return {"points_mm": relative.astype(np.float32), "triangles": triangles, "codes": codes, "clim_kpa": (low, high),
            "centre_mm": centre, "radius_mm": float(np.linalg.norm(relative, axis=1).max()), "every": every,
            "quads": len(quads)}


def _figure_png(fig, dpi=FIGURE_DPI):
    """A matplotlib figure as PNG bytes (the figure closed)."""
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    try:
        fig.savefig(buffer, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    return buffer.getvalue()


def report_data(res):
    """What the report of a solved result shows.

    Parameters
    ----------
    res : Result
        a solved result (a single zone's, a stocking's, on any leg)

    Returns
    -------
    ReportData
        its summary and inputs, its figures drawn here (PNG), its 3-D view from its fabric, its provenance
    """
    summary = res.summary()
    scene = res.inputs()
    stocking = observables.scene_kind(res).stocking
    has_headline = observables.headline_pressure_kpa(res) is not None
    figures, missing = {}, {}
    if stocking:
        figures["profile"] = _figure_png(res.profile_figure())
    if res.contact:
        figures["unrolled"] = _figure_png(unrolled_map_figure(res))
    else:
        missing["unrolled"] = "the fabric does not touch the leg: no pressure to map"
    if res.contact and (has_headline or not stocking):
        figures["section"] = _figure_png(section_pressure_figure(res))
    else:
        missing["section"] = ("the fabric does not touch the leg" if not res.contact else
                              f"no point {observables.HEADLINE_POINT} on the stocking: no course to cut")
    mesh = res.fabric.mesh
    view = view_mesh(res.leg.to_input_frame(res.positions_mm), mesh.cells.T, res.local_pressure,
                     _view_colour_range(summary), element_rows=mesh.element_rows)
    return ReportData(summary=summary, scene=scene, figures=figures, missing=missing, view=view,
                      provenance=_provenance_of(scene, res.report.get("provenance") or summary.get("provenance")),
                      source="solved by compfem in this run")


def read_export(path):
    """What the report of an export folder shows, without solving again.

    Parameters
    ----------
    path : str or Path
        the folder `compfem solve --export` wrote, or its result.json

    Returns
    -------
    ReportData
        the numbers from result.json, the figures from its PNG files, the 3-D view from fabric.vtu; a file the
        folder lacks is in `missing`, said on the page

    Raises
    ------
    InputError
        for a file that cannot be read or is not a compfem result.json
    ConvergenceError
        for a result whose solve did not converge
    """
    path = Path(path)
    json_path = path / "result.json" if path.is_dir() else path
    try:
        data = json.loads(json_path.read_bytes().decode("utf-8-sig"))
    except FileNotFoundError:
        raise InputError(f"result {json_path}: no such file" + (" (the folder holds no result.json)" if path.is_dir()
                                                                else "")) from None
    except OSError as exc:
        raise InputError(f"result {json_path}: cannot be read ({exc.strerror or exc})") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"result {json_path}: not valid JSON ({exc})") from None
    needed = ("scene", "zone", "mean_pressure_kpa", "converged", "model", "warnings")
    if not isinstance(data, dict) or not isinstance(data.get("scene"), dict) or any(k not in data for k in needed):
        lacking = "not a JSON object" if not isinstance(data, dict) else \
            "no " + ", ".join(repr(k) for k in needed if k not in data or (k == "scene" and not isinstance(data[k], dict)))
        raise InputError(f"result {json_path}: not a compfem result.json ({lacking}; compfem solve --export DIR "
                         "writes one)")
    if data["converged"] is False:
        raise ConvergenceError(f"result {json_path}: its solve did not converge; a report shows converged results only")
    folder = json_path.parent
    summary = {k: v for k, v in data.items() if k not in ("scene", "provenance")}
    figures, missing = {}, {}
    for name, filename in FIGURES.items():
        if name == "profile" and summary["zone"] != "stocking":
            continue
        file = folder / filename
        content = file.read_bytes() if file.is_file() else None
        if content is not None and content.startswith(PNG_SIGNATURE):
            figures[name] = content
        else:
            missing[name] = (f"{filename} is not a PNG file" if content is not None else
                             f"{filename} is not in {folder} (an export of an earlier compfem, or the fabric did not "
                             "touch the leg); `compfem report SCENE.toml` solves the scene and draws it")
    view = None
    vtu = folder / "fabric.vtu"
    if vtu.is_file():
        view, why = _view_from_vtu(vtu, summary)
        if view is None:
            missing["view"] = why
    else:
        missing["view"] = f"fabric.vtu is not in {folder}: no deformed fabric to show"
    return ReportData(summary=summary, scene=data["scene"], figures=figures, missing=missing, view=view,
                      provenance=_provenance_of(data["scene"], data.get("provenance") or data["scene"].get("provenance")),
                      source=f"read from {json_path} (not solved again)")


def _view_from_vtu(path, summary):
    """(view_mesh of an export's fabric.vtu, None) or (None, why not)."""
    import pyvista as pv

    try:
        with pv.vtk_verbosity("off"):
            grid = pv.read(path)
        quads = grid.cells_dict.get(pv.CellType.QUAD)
        pressure = grid.point_data["local_pressure_kpa"]
    except Exception as exc:  # noqa: BLE001 - VTK raises many kinds for a damaged file
        return None, f"{path.name} cannot be read as the export's fabric ({type(exc).__name__}: {exc})"
    if quads is None or not len(quads):
        return None, f"{path.name} holds no quads"
    return view_mesh(np.asarray(grid.points), quads, pressure, _view_colour_range(summary),
                     element_rows=element_rows_of(quads)), None


# -- the page ----------------------------------------------------------------------------------------

def _e(value):
    return html.escape(str(value), quote=True)


UNIT_SUFFIXES = (("_n_per_mm", "N/mm"), ("_per_mm", "/mm"), ("_mm2", "mm²"), ("_mm", "mm"), ("_mpa", "MPa"),
                 ("_kpa", "kPa"), ("_mmhg", "mmHg"), ("_deg", "deg"), ("_gb", "GB"), ("_s", "s"), ("_n", "N"),
                 ("_ml", "ml"))


def unit_of(key):
    """A key's name and unit, read from its ending.

    Parameters
    ----------
    key : str
        a scene or summary key whose name ends in its unit, e.g. "initial_perimeter_mm"

    Returns
    -------
    (str, str)
        the name without its unit and the unit: ("initial perimeter", "mm"), ("course density", "/mm") for
        "course_density_per_mm", ("nu", "") for a key without one
    """
    for suffix, unit in UNIT_SUFFIXES:
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)].replace("_", " "), unit
    return key.replace("_", " "), ""


def _number(value):
    if isinstance(value, bool) or value is None:
        return "—" if value is None else str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isinf(value):
            return "∞" if value > 0 else "-∞"
        return f"{value:.6g}"
    return str(value)


def _value(value):
    """A scene value in a cell: numbers to 6 digits, a long list by its length and range."""
    if isinstance(value, list):
        if len(value) > 12 and all(isinstance(v, (int, float)) for v in value):
            return f"{len(value)} values, {_number(min(value))} to {_number(max(value))}"
        return ", ".join(_value(v) for v in value)
    if isinstance(value, dict):
        return "; ".join(f"{k} {_value(v)}" for k, v in value.items())
    return _number(value)


def _table(headers, rows, cls=""):
    if not any(headers):  # a table of names and values: no header row
        body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
        return f'<table class="{cls}"><tbody>{body}</tbody></table>'
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _key_table(table):
    """A scene table {key: value} as rows of name, value, unit."""
    rows = []
    for key, value in table.items():
        name, unit = unit_of(key)
        rows.append([_e(name), _e(_value(value)), _e(unit)])
    return _table(("input", "value", "unit"), rows, "inputs")


def _yarn_rows(yarn):
    """A [yarn] table in words: the curve, its data's reach and hash (not its data)."""
    out = {"curve": yarn.get("curve")}
    strain, force = yarn.get("strain"), yarn.get("force_n")
    if strain:
        out["data points"] = len(strain)
        out["data end strain"] = strain[-1]
        out["force at the data end_n"] = force[-1] if force else None
    for key in ("extrapolate", "sha256"):
        if key in yarn:
            out[key] = yarn[key]
    return out


def _inputs_html(scene):
    parts = []
    zones = scene.get("zone")
    if isinstance(zones, list):  # a stocking's zones: one row each
        keys = ["name", "start_height_mm", "end_height_mm", "initial_perimeter_mm", "course_density_per_mm"]
        headers = [" ".join(x for x in (unit_of(k)[0], f"({unit_of(k)[1]})" if unit_of(k)[1] else "") if x)
                   for k in keys] + ["own yarn or shell"]
        rows = [[_e(_value(z.get(k))) for k in keys]
                + [_e("; ".join(f"{what} {z[what].get('curve', z[what].get('law'))}" for what in ("yarn", "shell")
                                if isinstance(z.get(what), dict)) or "—")] for z in zones]
        parts.append("<h3>zones</h3>" + _table(headers, rows, "inputs"))
    elif isinstance(zones, dict):
        parts.append("<h3>zone</h3>" + _key_table(zones))
    for section in ("stocking", "points", "leg", "probe", "tissue", "shell"):
        if isinstance(scene.get(section), dict):
            parts.append(f"<h3>{_e(section)}</h3>" + _key_table(scene[section]))
    if isinstance(scene.get("yarn"), dict):
        parts.append("<h3>yarn</h3>" + _key_table(_yarn_rows(scene["yarn"])))
    for section in ("solver", "fabric"):
        if isinstance(scene.get(section), dict):
            parts.append(f"<details><summary>{_e(section)} ({len(scene[section])} settings)</summary>"
                         + _key_table(scene[section]) + "</details>")
    if isinstance(scene.get("item"), list):
        parts.append("<h3>items</h3>" + "".join(_key_table(item) for item in scene["item"]))
    return "".join(parts)


def _headline(summary):
    """(headline pressure kPa or None, the words of where it is) from a summary: a stocking's at point B, a single
    zone's band mean over its central 30 mm."""
    if summary.get("zone") == "stocking":
        if summary.get("headline_pressure_kpa") is None:
            return None, f"no point {observables.HEADLINE_POINT} on the stocking (give [points] B = height_mm)"
        return (summary["headline_pressure_kpa"],
                f"band mean at point {summary['headline_point']} ({summary['headline_height_mm']:.0f} mm up the leg, "
                f"girth {summary['headline_girth_mm']:.0f} mm), over {summary.get('point_band_mm', 10):g} mm of fabric")
    if not summary.get("contact", True):
        return None, "the fabric does not touch the leg: no pressure"
    return (summary["mean_pressure_kpa"], f"zone {summary['zone']}, band mean over the central 30 mm on a leg of "
            f"perimeter {summary['perimeter_mm']:g} mm")


def _class_rows(summary):
    """Per class standard: (key, name, class or the one answer of Standard.classify, margin mmHg, its interval) at
    the headline pressure; a stocking's from its class checks at B (summary["classes"])."""
    pressure_kpa, _ = _headline(summary)
    if pressure_kpa is None:
        return []
    mmhg = kpa_to_mmhg(pressure_kpa)
    checks = summary.get("classes") or {}
    rows = []
    for key, std in standards.STANDARDS.items():
        check = checks.get(key)
        name = check["class_at_B"] if check else std.compression_class(mmhg)
        answer = check["class_text"] if check else std.classify(mmhg)
        margin = check.get("class_margin_mmhg") if check else std.margin_mmhg(mmhg)
        interval = std.classes_mmhg.get(name) if name is not None else None
        rows.append((key, std.name, name, answer, margin, interval))
    return rows


def _class_html(summary):
    rows = []
    for key, name, cls, answer, margin, interval in _class_rows(summary):
        if cls is not None:
            inside = "open above" if margin == math.inf else f"{margin:.2f} mmHg inside"
            where = (f"[{interval[0]:g}, {interval[1]:g}) mmHg" if interval[1] is not None else f"≥ {interval[0]:g} mmHg")
            rows.append([_e(f"{name} ({key})"), f'<b class="class">class {_e(cls)}</b>', _e(inside), _e(where)])
        else:
            rows.append([_e(f"{name} ({key})"), f'<b class="class noclass">{_e(answer)}</b>',
                         _e(f"{-margin:.2f} mmHg from the nearest class"), "—"])
    note = ("<p class='note'>A class is the half-open interval of the pressures that round into its published "
            "band (data/standards.toml); the margin is the distance to the nearest edge of that interval.</p>")
    return _table(("standard", "class", "margin", "interval"), rows) + note if rows else \
        "<p>No class: no headline pressure.</p>"


def _points_html(summary):
    rows = []
    for name, p in (summary.get("points") or {}).items():
        if p.get("outside"):
            rows.append([_e(name), _e(_number(p["height_mm"])), _e(p.get("note", "outside")), "", "", "", "", ""])
            continue
        rows.append([_e(name), _e(f"{p['height_mm']:.0f}"), _e(p.get("zone", "")), _e(f"{p['girth_mm']:.1f}"),
                     _e(f"{p['mean_pressure_kpa']:.3f}"), _e(f"{p['mean_pressure_mmhg']:.2f}"),
                     _e("—" if p.get("ratio_to_B") is None else f"{p['ratio_to_B']:.3f}"),
                     _e(f"{p['hoop_reference_kpa']:.3f}") + (" *" if p.get("extrapolated") else "")])
    text = _table(("point", "height (mm)", "zone", "girth (mm)", "pressure (kPa)", "pressure (mmHg)", "ratio to B",
                   "local hoop balance (kPa)"), rows)
    if any(p.get("extrapolated") for p in (summary.get("points") or {}).values()):
        text += f"<p class='note'>{_e(observables.EXTRAPOLATED_FOOTNOTE)}</p>"
    return text


def _graduation_html(summary):
    checks = summary.get("classes")
    if not checks:
        return "<p>No graduation check: no point B on the stocking.</p>"
    parts = []
    for key, check in checks.items():
        reference = [r for r in check["rules"] if r["status"] == "reference profile"]
        if reference:
            parts.append(f"<h3>{_e(check['standard'])}: reference profile (not a class standard)</h3>"
                         + _table(("point", "ratio to B", "profile's ratio"),
                                  [[_e(r["point"]), _e(f"{r['ratio']:.2f}"), _e(f"{r['reference_ratio']:.2f}")]
                                   for r in reference]))
            continue
        passed = check.get("graduation_passed")
        verdict = {True: "passes", False: "fails", None: "not checked"}[passed]
        rows = []
        for r in check["rules"]:
            if r["status"] == "unsourced":
                rows.append([_e(", ".join(r.get("points", [])) or "profile"), "unsourced", "not checked", "—"])
            elif r["kind"] == "non_increasing":
                if not r.get("checked"):
                    rows.append(["profile from B", "non-increasing", "not checked", _e(r.get("note", ""))])
                else:
                    rise = r["largest_rise"]
                    rows.append(["profile from B", _e(f"rises at most {100 * r['rise_tolerance_of_B']:g} % of B"),
                                 "passes" if r["passed"] else "<b>fails</b>",
                                 _e(f"largest rise {rise['rise_mmhg']:.2f} mmHg ({rise['rise_of_B']:.3f} x B) "
                                    f"from {rise['from_height_mm']:.1f} to {rise['height_mm']:.1f} mm")])
            else:
                rows.append([_e(r["point"]), _e(f"≤ {r['max_ratio']:.2f} x B"), "passes" if r["passed"] else "<b>fails</b>",
                             _e(f"ratio {r['ratio']:.3f} (margin {r['margin']:+.3f})")])
        hint = standards.graduation_hint(check)
        parts.append(f"<h3>{_e(check['standard'])}: graduation {verdict}</h3>"
                     f"<p>{_e(standards.verdict_text(check))}</p>"
                     + (_table(("where", "rule", "result", "measured"), rows) if rows else "")
                     + (f"<p class='note'>hint: {_e(hint)}</p>" if hint else ""))
    return "".join(parts)


def _model_html(summary):
    model = summary.get("model") or {}
    rows = [["model", _e(model.get("kind", "—"))], ["why", _e(model.get("reason", "—"))],
            ["unknowns", _e(_number(summary.get("n_dofs")))],
            ["Newton iterations", _e(_number(summary.get("newton_iterations")))],
            ["wall time of the solve", _e(f"{summary.get('wall_time_s', 0.0):.2f} s")]]
    if summary.get("zone") != "stocking" and summary.get("laplace_pressure_kpa") is not None:
        rows.append(["exact hoop balance (Laplace)", _e(f"{summary['laplace_pressure_kpa']:.4f} kPa = "
                                                        f"{summary['laplace_pressure_mmhg']:.2f} mmHg")])
    if summary.get("laplace_reference_note"):
        rows.append(["reference", _e(summary["laplace_reference_note"])])
    if summary.get("probe_reading_kpa") is not None:  # a probe on the leg: what it reads, beside the band mean
        rows.append(["probe reading", _e(f"{summary['probe_reading_kpa']:.4f} kPa = {summary['probe_reading_mmhg']:.2f} "
                                         f"mmHg ({summary.get('probe_note', '')})")])
    if summary.get("max_indentation_mm") is not None:  # a soft leg: its tissue
        rows.append(["soft leg", _e(f"skin indented by up to {summary['max_indentation_mm']:.3f} mm; tissue von Mises "
                                    f"up to {summary['tissue_max_von_mises_kpa']:.3f} kPa, hydrostatic down to "
                                    f"{summary['tissue_min_hydrostatic_kpa']:.3f} kPa")])
    if summary.get("note"):
        rows.append(["note", _e(summary["note"])])
    if summary.get("extrapolated"):
        rows.append(["yarn curve", "<b>EXTRAPOLATED</b> past its data (extrapolate = 'linear')"])
    return _table(("", ""), rows, "model")


def _figure_html(data, name):
    if name in data.figures:
        encoded = base64.b64encode(data.figures[name]).decode()
        return (f'<figure><img alt="{_e(name)}" src="data:image/png;base64,{encoded}">'
                f"<figcaption>{_e(FIGURE_CAPTIONS[name])}</figcaption></figure>")
    if name in data.missing:
        return f"<p class='missing'>{_e(FIGURE_CAPTIONS[name].split(':')[0])}: not shown: {_e(data.missing[name])}.</p>"
    return ""


def _lut():
    """The 3-D view's 256 colours (hex): 0 below the scale, 1-254 viridis over it, 255 above."""
    import matplotlib

    viridis = matplotlib.colormaps["viridis"](np.linspace(0, 1, 254))[:, :3]
    rgb = np.vstack([matplotlib.colors.to_rgb(BELOW_COLOUR), viridis, matplotlib.colors.to_rgb(ABOVE_COLOUR)])
    return "".join(f"{int(round(255 * c)):02x}" for c in rgb.ravel()), viridis


def _b64(array):
    return base64.b64encode(np.ascontiguousarray(array).tobytes()).decode()


def _view_html(data):
    view = data.view
    if view is None:
        return f"<p class='missing'>3-D view: not shown: {_e(data.missing.get('view', 'no fabric'))}.</p>"
    lut, viridis = _lut()
    wide = len(view["codes"]) > 65535  # 32-bit indices: WebGL 2, or WebGL 1 with OES_element_index_uint
    payload = {"points": _b64(view["points_mm"].astype("<f4")), "codes": _b64(view["codes"]), "wide": wide,
               "triangles": _b64(view["triangles"].astype("<u4" if wide else "<u2")), "radius": view["radius_mm"],
               "lut": lut}
    low, high = view["clim_kpa"]
    stops = ", ".join(f"#{int(255 * r):02x}{int(255 * g):02x}{int(255 * b):02x} {100 * k / 10:.0f}%"
                      for k, (r, g, b) in enumerate(viridis[np.linspace(0, len(viridis) - 1, 11).astype(int)]))
    shown = ("every node" if view["every"] == 1 else
             f"every {view['every']}th node row and column ({view['quads']} quads of the fabric's finer mesh)")
    return f"""
<div class="view">
<canvas id="view3d" width="900" height="560"></canvas>
<div class="colourbar"><div class="bar" style="background: linear-gradient(to right, {stops})"></div>
<div class="ticks"><span>{low:.3f} kPa ({kpa_to_mmhg(low):.1f} mmHg)</span>
<span>{0.5 * (low + high):.3f} kPa</span><span>{high:.3f} kPa ({kpa_to_mmhg(high):.1f} mmHg)</span></div></div>
<p class="note">The deformed fabric coloured by the local contact pressure (one unit cell windows), drawn on {_e(shown)};
grey below the scale (0 kPa: no contact, at the cut edges), red above it. Drag to turn, wheel to zoom, double-click
to reset. <label><input type="checkbox" id="view3d-shade"> shade (darkens faces turned away: the colours then no
longer read on the scale)</label></p>
<p id="view3d-message" class="missing" hidden></p>
</div>
<script id="view3d-data" type="application/json">{json.dumps(payload)}</script>
<script>{VIEWER_JS}</script>"""


def _warnings_html(summary):
    found = summary.get("warnings") or []
    if not found:
        return "<p>None: every input and result is within what a knitted compression fabric has.</p>"
    return "<ul class='warnings'>" + "".join(f"<li>{_e(w)}</li>" for w in found) + "</ul>"


def _provenance_html(data):
    rows = [[_e(unit_of(k)[0] if not k.endswith("sha256") else k.replace("_", " ")),
             f"<code>{_e(_value(v))}</code>"] for k, v in data.provenance.items()]
    if "git_commit" not in data.provenance:
        rows.append(["git commit, libraries", _e("not recorded in this result (a result that carries a "
                                                  "'provenance' table shows it here)")])
    rows.append(["numbers", _e(data.source)])
    rows.append(["report", _e(f"written by compfem {__version__} at "
                              f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC")])
    return _table(("", ""), rows, "model")


def _headline_text(summary):
    """The headline in words for the page's title: "B (120 mm, girth 230 mm): 16.5 mmHg = 2.200 kPa", "ankle, leg
    perimeter 230 mm: band mean 2.178 kPa = 16.3 mmHg" (observables.headline_label from a summary)."""
    pressure, where = _headline(summary)
    if pressure is None:
        return where
    if summary.get("zone") == "stocking":
        return (f"{summary['headline_point']} ({summary['headline_height_mm']:.0f} mm, girth "
                f"{summary['headline_girth_mm']:.0f} mm): {kpa_to_mmhg(pressure):.1f} mmHg = {pressure:.3f} kPa")
    return (f"{summary['zone']}, leg perimeter {summary['perimeter_mm']:g} mm: band mean {pressure:.3f} kPa = "
            f"{kpa_to_mmhg(pressure):.1f} mmHg")


def render_html(data):
    """The report page of a ReportData.

    Parameters
    ----------
    data : ReportData
        what the page shows (report_data, read_export)

    Returns
    -------
    str
        the whole page, one self-contained HTML document
    """
    summary = data.summary
    stocking = summary.get("zone") == "stocking"
    pressure, where = _headline(summary)
    if pressure is None:
        big = f'<p class="headline" id="headline">{_e(where)}</p>'
    else:
        big = (f'<p class="headline" id="headline"><span class="mmhg">{kpa_to_mmhg(pressure):.1f} mmHg</span> = '
               f'<span class="kpa">{pressure:.3f} kPa</span></p><p>{_e(where)}</p>')
    sections = [("Headline", big + _class_html(summary))]
    if stocking:
        sections.append(("Measuring points and graduation", _points_html(summary) + _graduation_html(summary)))
    sections += [("Model", _model_html(summary)), ("Inputs", _inputs_html(data.scene)),
                 ("Pressure along and round the leg", "".join(_figure_html(data, n) for n in FIGURES
                                                             if n in data.figures or n in data.missing)),
                 ("3-D view", _view_html(data)), ("Warnings", _warnings_html(summary)),
                 ("Provenance", _provenance_html(data))]
    body = "".join(f'<section><h2>{_e(title)}</h2>{content}</section>' for title, content in sections)
    title = f"compfem report: {'stocking, ' if stocking else ''}{_headline_text(summary)}"
    return PAGE.format(title=_e(title), style=STYLE, body=body)


def _write_html(path, text):
    """Write a report's HTML to `path` atomically (a temporary file beside it, renamed); InputError if its folder
    does not exist or cannot be written."""
    path = Path(path)
    if not path.resolve().parent.is_dir():
        raise InputError(f"report {path}: folder {path.resolve().parent} does not exist")
    try:
        atomic_write(path, text)
    except OSError as exc:
        raise InputError(f"report {path}: cannot be written ({exc.strerror or exc})") from None
    return path


def check_report_path(path):
    """Check a report's path before any work.

    Parameters
    ----------
    path : str or Path
        the report to write: an .html (or .htm) file in a folder that exists

    Returns
    -------
    Path
        the path; InputError otherwise
    """
    path = Path(path)
    if path.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"report {path}: a report is an .html file")
    if not path.resolve().parent.is_dir():
        raise InputError(f"report {path}: folder {path.resolve().parent} does not exist")
    return path


def report_html(source, path):
    """Write the report of a result as one self-contained HTML file.

    Parameters
    ----------
    source : Result, ReportData, or str or Path
        a solved Result; a ReportData; or an export folder (or its result.json) that `compfem solve --export`
        wrote, read without solving (read_export)
    path : str or Path
        the .html file to write (replaced atomically)

    Returns
    -------
    Path
        the file written
    """
    path = check_report_path(path)
    if isinstance(source, (str, Path)):
        data = read_export(source)
    elif isinstance(source, ReportData):
        data = source
    else:
        data = report_data(source)
    return _write_html(path, render_html(data))


# -- a batch's report ----------------------------------------------------------------------------------

def _class_columns(frame):
    """{standard key: the batch column of its class (a stocking's class_at_B.<std>, a zone's compression_class.<std>)}."""
    out = {}
    for key in standards.STANDARDS:
        for column in (f"class_at_B.{key}", f"compression_class.{key}"):
            if column in frame.columns and frame[column].notna().any():
                out[key] = column
                break
    return out


def _point_columns(frame):
    """{label: mmHg column} of the pressures a batch's plot shows: each measuring point's, or the band mean's."""
    points = [c[: -len(".pressure_mmhg")] for c in frame.columns if c.endswith(".pressure_mmhg")]
    points = [p for p in points if frame[f"{p}.pressure_mmhg"].notna().any()]
    if points:
        return {f"point {p}": f"{p}.pressure_mmhg" for p in points}
    return {"band mean": "mean_pressure_mmhg"}


def _variant_label(row, varied):
    """A batch row's varied inputs in words: "leg.perimeter_mm 230, zone.course_density_per_mm 1.2"."""
    return ", ".join(f"{k} {_value(row[k])}" for k in varied if k in row) or f"scene {row['scene']}"


def _batch_figure(frame, varied, standard=None):
    """Pressure (mmHg, kPa beside it) at each measuring point (or the band mean) against the variant: the varied
    key's value where one numeric key is varied, else the scene number; the classes of `standard` (default
    standards.DEFAULT_STANDARD) shaded. Only rows whose status is "ok"."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = frame.loc[frame["status"] == "ok"]
    numeric = len(varied) == 1 and ok[varied[0]].map(lambda v: isinstance(v, (int, float))
                                                     and not isinstance(v, bool)).all()
    x = ok[varied[0]].astype(float).to_numpy() if numeric else ok["scene"].to_numpy()
    order = np.argsort(x, kind="stable")
    fig, ax = plt.subplots(figsize=(8.5, 4.8), layout="constrained")
    top = 0.0
    for k, (label, column) in enumerate(_point_columns(frame).items()):
        y = ok[column].astype(float).to_numpy()
        ax.plot(x[order], y[order], "o-", color=f"C{k}", label=label)
        top = max(top, float(np.nanmax(y)) if y.size else 0.0)
    std = standards.standard(standard or standards.DEFAULT_STANDARD)
    ax.set_ylim(0, 1.25 * max(top, 1.0))
    colours = ("#e8f4e8", "#fff4dc", "#fde6e6", "#ece6f6")
    limit = ax.get_ylim()[1]
    for (name, (low, high)), colour in zip(std.classes_mmhg.items(), colours):
        if low < limit:
            ax.axhspan(low, min(high if high is not None else limit, limit), color=colour, zorder=0)
            ax.text(1.0, min(0.5 * (low + (high if high is not None else limit)), limit), f"class {name} ",
                    transform=ax.get_yaxis_transform(), ha="right", va="center", fontsize=7, color="0.4")
    ax.set_ylabel("interface pressure (mmHg)")
    secondary = ax.secondary_yaxis("right", functions=(mmhg_to_kpa, kpa_to_mmhg))
    secondary.set_ylabel("kPa")
    if numeric:
        ax.set_xlabel(varied[0])
    else:
        ax.set_xlabel("variant")
        ax.set_xticks(ok["scene"].to_numpy(), [_variant_label(r, varied) for r in ok.to_dict("records")],
                      rotation=30, ha="right", fontsize=7)
    ax.set_title(f"pressure per variant (bands: {std.name} classes)", fontsize=9)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    return fig


def batch_report_html(frame, path, *, varied, source="", standard=None, wall_time_s=None):
    """Write a batch's report as one self-contained HTML file: a row per scene (its varied inputs, status, the
    pressure at each measuring point or the band mean in kPa and mmHg, the class under each standard, a stocking's
    graduation, its warnings), and a plot of the pressures against the variant.

    Parameters
    ----------
    frame : pandas.DataFrame
        compfem.batch's result table
    path : str or Path
        the .html file to write (replaced atomically)
    varied : list of str
        the plan's varied keys (the table's columns that tell the rows apart)
    source : str
        the plan, in words (its file)
    standard : str, optional
        the standard whose classes the plot shades (default standards.DEFAULT_STANDARD)
    wall_time_s : float, optional
        the batch's wall time (s)

    Returns
    -------
    Path
        the file written
    """
    path = check_report_path(path)
    varied = [k for k in varied if k in frame.columns]
    classes = _class_columns(frame)
    pressures = _point_columns(frame)
    graduation = [f"graduation.{k}" for k in standards.STANDARDS if f"graduation.{k}" in frame.columns
                  and frame[f"graduation.{k}"].notna().any()]
    headers = (["scene", *varied, "status", *(f"{label} (kPa)" for label in pressures),
                *(f"{label} (mmHg)" for label in pressures), *(f"class ({k})" for k in classes),
                *(f"graduation ({c.split('.', 1)[1]})" for c in graduation), "warnings or error"])
    rows = []
    for r in frame.to_dict("records"):
        ok = r["status"] == "ok"

        def cell(column, digits):
            value = r.get(column)
            return "—" if not ok or value is None or (isinstance(value, float) and math.isnan(value)) else \
                f"{value:.{digits}f}"

        def word(value):
            if not ok or value is None or (isinstance(value, float) and math.isnan(value)):
                return "—"
            return {True: "passes", False: "fails"}.get(value, str(value))

        kpa = [cell(c.replace("_mmhg", "_kpa"), 3) for c in pressures.values()]
        mmhg = [cell(c, 2) for c in pressures.values()]
        pressure = r.get("mean_pressure_mmhg")
        answers = []
        for key, column in classes.items():
            name = r.get(column)
            if ok and (name is None or (isinstance(name, float) and math.isnan(name))) and pressure is not None \
                    and not (isinstance(pressure, float) and math.isnan(pressure)):
                name = standards.STANDARDS[key].classify(pressure)  # "below I", "between I and II"
            answers.append(word(name))
        message = r.get("error") if not ok else r.get("warnings")
        message = "" if message is None or (isinstance(message, float) and math.isnan(message)) else str(message)
        rows.append([_e(r["scene"]), *(_e(_value(r[k])) for k in varied), _e(r["status"]), *map(_e, kpa),
                     *map(_e, mmhg), *(f'<b class="class">{_e(a)}</b>' for a in answers),
                     *(_e(word(r.get(c))) for c in graduation), _e(message)])
    counts = frame["status"].value_counts()
    status = ", ".join(f"{int(counts[s])} {s}" for s in counts.index)
    figure = ""
    if (frame["status"] == "ok").any():
        encoded = base64.b64encode(_figure_png(_batch_figure(frame, varied, standard))).decode()
        figure = (f'<figure><img alt="pressure per variant" src="data:image/png;base64,{encoded}">'
                  "<figcaption>Pressure against the variant (rows whose status is not ok are left out).</figcaption>"
                  "</figure>")
    info = [["plan", _e(source)], ["scenes", _e(f"{len(frame)}: {status}")],
            ["varied", _e(", ".join(varied) or "—")],
            ["report", _e(f"written by compfem {__version__} at "
                          f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC")]]
    if wall_time_s is not None:
        info.insert(2, ["wall time", _e(f"{wall_time_s:.1f} s")])
    body = (f"<section><h2>Batch</h2>{_table(('', ''), info, 'model')}</section>"
            f"<section><h2>Rows</h2>{_table(headers, rows)}<p class='note'>A stocking's pressure and class are at "
            f"point B (its headline); a single zone's are its band mean over the central 30 mm. scene_id in the "
            f"table file is each scene's hash.</p></section>"
            f"<section><h2>Pressure per variant</h2>{figure or '<p>No row is ok: nothing to plot.</p>'}</section>")
    return _write_html(path, PAGE.format(title=_e(f"compfem batch report: {source}"), style=STYLE, body=body))


STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 1em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.4em; } h2 { border-bottom: 1px solid #ccc; margin-top: 1.6em; } h3 { font-size: 1em; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
th, td { border: 1px solid #ddd; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
th { background: #f4f4f4; } table.model td:first-child { font-weight: 600; }
.headline { font-size: 1.8em; margin: 0.3em 0; } .headline .mmhg { font-weight: 700; }
.class { color: #135; } .noclass { color: #a40; } .note { color: #555; font-size: 0.85em; }
.missing { color: #a40; } figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.85em; color: #555; } code { font-size: 0.85em; word-break: break-all; }
canvas#view3d { width: 100%; max-width: 900px; height: 560px; border: 1px solid #ccc; background: #fff;
  touch-action: none; cursor: grab; }
.colourbar { max-width: 900px; } .colourbar .bar { height: 14px; border: 1px solid #999; }
.colourbar .ticks { display: flex; justify-content: space-between; font-size: 0.8em; }
ul.warnings li { color: #a40; }
"""

PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>{style}</style></head>
<body><h1>{title}</h1>{body}</body></html>
"""

#: the 3-D view: WebGL (2, or 1 with 16-bit indices), the fabric's triangles coloured per vertex from the codes
VIEWER_JS = r"""
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("view3d-data").textContent);
  var canvas = document.getElementById("view3d");
  var message = document.getElementById("view3d-message");
  function bytes(text) {
    var raw = atob(text), out = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) out[i] = raw.charCodeAt(i);
    return out.buffer;
  }
  var options = {preserveDrawingBuffer: true, antialias: true};
  var gl = canvas.getContext("webgl2", options) || canvas.getContext("webgl", options);
  if (!gl) {
    message.hidden = false;
    message.textContent = "3-D view: this browser gives no WebGL; the maps above show the same pressures.";
    window.compfemView = {drawn: false, error: "no WebGL"};
    return;
  }
  var points = new Float32Array(bytes(data.points));
  var triangles = data.wide ? new Uint32Array(bytes(data.triangles)) : new Uint16Array(bytes(data.triangles));
  if (data.wide && !(window.WebGL2RenderingContext && gl instanceof WebGL2RenderingContext)
      && !gl.getExtension("OES_element_index_uint")) {
    message.hidden = false;
    message.textContent = "3-D view: this browser's WebGL cannot draw more than 65536 vertices.";
    window.compfemView = {drawn: false, error: "no 32-bit indices"};
    return;
  }
  var codes = new Uint8Array(bytes(data.codes));
  var n = codes.length, lut = data.lut;
  var colours = new Float32Array(3 * n), normals = new Float32Array(3 * n);
  var table = new Float32Array(768);
  for (var k = 0; k < 768; k++) table[k] = parseInt(lut.substr(2 * k, 2), 16) / 255;
  for (var v = 0; v < n; v++) {
    var c = 3 * codes[v];
    colours[3 * v] = table[c]; colours[3 * v + 1] = table[c + 1]; colours[3 * v + 2] = table[c + 2];
  }
  for (var t = 0; t < triangles.length; t += 3) {  // area-weighted vertex normals, for the optional shading
    var a = 3 * triangles[t], b = 3 * triangles[t + 1], d = 3 * triangles[t + 2];
    var ux = points[b] - points[a], uy = points[b + 1] - points[a + 1], uz = points[b + 2] - points[a + 2];
    var wx = points[d] - points[a], wy = points[d + 1] - points[a + 1], wz = points[d + 2] - points[a + 2];
    var nx = uy * wz - uz * wy, ny = uz * wx - ux * wz, nz = ux * wy - uy * wx;
    [a, b, d].forEach(function (i) { normals[i] += nx; normals[i + 1] += ny; normals[i + 2] += nz; });
  }
  function shader(kind, source) {
    var s = gl.createShader(kind);
    gl.shaderSource(s, source);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
    return s;
  }
  var program = gl.createProgram();
  gl.attachShader(program, shader(gl.VERTEX_SHADER,
    "attribute vec3 p; attribute vec3 c; attribute vec3 q; uniform mat4 m; uniform mat3 r; varying vec3 colour;" +
    "varying vec3 normal; void main() { gl_Position = m * vec4(p, 1.0); colour = c; normal = r * q; }"));
  gl.attachShader(program, shader(gl.FRAGMENT_SHADER,
    "precision mediump float; varying vec3 colour; varying vec3 normal; uniform float shade;" +
    "void main() { float l = length(normal) > 0.0 ? abs(normalize(normal).z) : 1.0;" +
    "gl_FragColor = vec4(colour * mix(1.0, 0.45 + 0.55 * l, shade), 1.0); }"));
  gl.linkProgram(program);
  gl.useProgram(program);
  function attribute(name, array) {
    var buffer = gl.createBuffer(), where = gl.getAttribLocation(program, name);
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, array, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(where);
    gl.vertexAttribPointer(where, 3, gl.FLOAT, false, 0, 0);
  }
  attribute("p", points); attribute("c", colours); attribute("q", normals);
  var index = gl.createBuffer();
  gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, index);
  gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, triangles, gl.STATIC_DRAW);
  var uM = gl.getUniformLocation(program, "m"), uR = gl.getUniformLocation(program, "r");
  var uShade = gl.getUniformLocation(program, "shade");
  var shade = document.getElementById("view3d-shade");
  var radius = data.radius, start = {yaw: 0.6, pitch: -1.25, distance: 3.2 * radius};
  var view = {yaw: start.yaw, pitch: start.pitch, distance: start.distance};
  function multiply(a, b) {  // column-major 4 x 4
    var out = new Float32Array(16);
    for (var i = 0; i < 4; i++) for (var j = 0; j < 4; j++) {
      var s = 0;
      for (var k = 0; k < 4; k++) s += a[k * 4 + j] * b[i * 4 + k];
      out[i * 4 + j] = s;
    }
    return out;
  }
  function draw() {
    var width = Math.max(1, Math.round(canvas.clientWidth * (window.devicePixelRatio || 1)));
    var height = Math.max(1, Math.round(canvas.clientHeight * (window.devicePixelRatio || 1)));
    if (canvas.width !== width || canvas.height !== height) { canvas.width = width; canvas.height = height; }
    gl.viewport(0, 0, width, height);
    var cy = Math.cos(view.yaw), sy = Math.sin(view.yaw), cp = Math.cos(view.pitch), sp = Math.sin(view.pitch);
    var rz = [cy, sy, 0, 0, -sy, cy, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
    var rx = [1, 0, 0, 0, 0, cp, sp, 0, 0, -sp, cp, 0, 0, 0, 0, 1];
    var rotation = multiply(rx, rz);
    var translate = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, -view.distance, 1];
    var near = Math.max(0.01 * radius, view.distance - 2 * radius), far = view.distance + 2 * radius;
    var f = 1 / Math.tan(0.5 * 0.6), aspect = width / height;
    var projection = [f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (far + near) / (near - far), -1,
                      0, 0, 2 * far * near / (near - far), 0];
    gl.uniformMatrix4fv(uM, false, multiply(projection, multiply(translate, rotation)));
    gl.uniformMatrix3fv(uR, false, new Float32Array([rotation[0], rotation[1], rotation[2], rotation[4], rotation[5],
                                                    rotation[6], rotation[8], rotation[9], rotation[10]]));
    gl.uniform1f(uShade, shade && shade.checked ? 1.0 : 0.0);
    gl.clearColor(1, 1, 1, 1);
    gl.enable(gl.DEPTH_TEST);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.drawElements(gl.TRIANGLES, triangles.length, data.wide ? gl.UNSIGNED_INT : gl.UNSIGNED_SHORT, 0);
    window.compfemView = {drawn: true, triangles: triangles.length / 3, vertices: n};
  }
  var drag = null;
  canvas.addEventListener("pointerdown", function (e) { drag = {x: e.clientX, y: e.clientY};
    canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointermove", function (e) {
    if (!drag) return;
    view.yaw += 0.01 * (e.clientX - drag.x);
    view.pitch = Math.max(-Math.PI, Math.min(0, view.pitch + 0.01 * (e.clientY - drag.y)));
    drag = {x: e.clientX, y: e.clientY};
    requestAnimationFrame(draw);
  });
  canvas.addEventListener("pointerup", function () { drag = null; });
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    view.distance = Math.max(0.3 * radius, Math.min(20 * radius, view.distance * Math.exp(0.001 * e.deltaY)));
    requestAnimationFrame(draw);
  }, {passive: false});
  canvas.addEventListener("dblclick", function () {
    view.yaw = start.yaw; view.pitch = start.pitch; view.distance = start.distance; requestAnimationFrame(draw);
  });
  if (shade) shade.addEventListener("change", function () { requestAnimationFrame(draw); });
  window.addEventListener("resize", function () { requestAnimationFrame(draw); });
  try { draw(); } catch (error) {
    message.hidden = false;
    message.textContent = "3-D view: " + error;
    window.compfemView = {drawn: false, error: String(error)};
  }
})();
"""
