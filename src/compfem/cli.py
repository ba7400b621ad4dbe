"""The `compfem` command: solve, sweep or slide one scene, design a stocking, check a size chart, run a batch, identify a yarn curve, or reproduce the paper's tables.

User errors (bad input, unreadable files) print one line on stderr and exit with status 2;
a solver that does not converge prints one line and exits with status 3.
"""

import argparse
import contextlib
import importlib
import importlib.util
import json
import os
import sys
import time
import warnings
from pathlib import Path

from . import standards
from .atomic import atomic_figure, atomic_write
from .batch import Plan, batch, require_dask, summary_line
from .deck import ELEMENTS, FORMATS, LEG_MODELS, difference_result, read_deck_result, write_deck
from .design import design, parse_targets
from .errors import ConvergenceError, InputError, WallTimeExceeded, check_positive
from .execution import execution
from .export import check_export_folder, export
from .identify import identify_yarn, read_pressures
from .legs.registry import leg_shapes
from .observables import render_text
from .paper import format_tables, machine_label, run_paper_cases, write_figures, write_outputs
from .plausibility import PlausibilityWarning
from .plots import check_paper_zone
from .report import batch_report_html, check_report_path, read_export, report_html
from .scene import build_scene, read_scene, to_toml
from .sizes import SizeChart
from .solvers import progress
from .solvers.progress import terminal_bar
from .solvers.explicit import slide
from .solvers.static import solve
from .stocking import Stocking
from .sweep import parse_perimeters, sweep
from .version import __version__, provenance


def _print_json(record):
    """Print one --json object: the command's record and the run's provenance (version.provenance)."""
    print(json.dumps({**record, "provenance": provenance()}))


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2, no usage dump
        sys.stderr.write(f"compfem: error: {message}\n")
        raise SystemExit(2)


#: the fabric and scene flags: (flag, argparse options)
FABRIC_FLAGS = {
    "--zone": dict(help="paper preset: ankle | calf"),
    "--P0": dict(type=float, help="initial fabric perimeter (mm)"),
    "--course-density": dict(type=float, help="inlay courses per mm"),
    "--length": dict(type=float, help="tube length (mm)"),
    "--thickness": dict(type=float, help="fabric thickness (mm)"),
    "--helices": dict(type=int, help="inlay feeds (helical paths)"),
    "--shell-law": dict(help="hencky | svk | neo-hookean"),
    "--E": dict(type=float, help="membrane Young's modulus (MPa)"),
    "--nu": dict(type=float, help="membrane Poisson ratio"),
    "--yarn-curve": dict(help="strain,force_n CSV, or 'none'"),
    "--delimiter": dict(help="the yarn curve CSV's column separator: , (default) ; tab space (a decimal comma is "
                             "read with ; tab or space)"),
    "--strain-unit": dict(choices=["fraction", "percent"],
                          help="the yarn curve's strains (default fraction; strains reaching 5 are refused as percent)"),
    "--force-unit": dict(choices=["N", "cN", "mN", "gf"], help="the yarn curve's forces (default N)"),
    "--extrapolate": dict(choices=["linear"], help="extend the yarn curve past its data"),
    "--refine": dict(type=int, help="elements per unit-cell edge (default 1)"),
    "--free-z": dict(action="store_true", default=None, help="let the tube move axially"),
    "--axial-stretch": dict(type=float, help="hold the tube at this stretch of its knitted length along the leg (default 1)"),
    "--leg-shape": dict(help="the leg (default cylinder; a tapered profile is given in a scene file)"),
    "--aspect-ratio": dict(type=float, help="an elliptic leg's a / b (>= 1)"),
    "--facet-mm": dict(type=float, help="a faceted leg's facet size (mm)"),
    "--surface": dict(help="a leg surface file meshio reads (STL, PLY, OBJ, VTK; mm) for --leg-shape surface"),
    "--fabric-height": dict(type=float, help="where the fabric's centre sits on a tapered or scanned leg (mm from the "
                                            "floor along the leg's axis)"),
    "--leg-units": dict(choices=["mm", "cm", "m"], help="the units of a --surface file's coordinates (default mm)"),
    "--up-axis": dict(choices=["z", "y", "x"], help="the axis of a --surface file that points up the leg (default z)"),
    "--contact-surface": dict(choices=["midsurface", "inner"],
                              help="the fabric surface that touches the leg: midsurface (default) or inner (t/2 inside)"),
}


def _fabric_flags(p, names=FABRIC_FLAGS):
    for name in names:
        options = FABRIC_FLAGS[name]
        if name == "--leg-shape":  # every registered leg kind, one a user registered before main() too
            options = {**options, "choices": leg_shapes()}
        p.add_argument(name, **options)


def _scene_args(p):
    """Flags shared by `solve`, `sweep` and `slide`: the scene file and its overrides."""
    p.add_argument("scene", nargs="?", help="scene file: TOML, or a result.json (flags override it)")
    _fabric_flags(p)
    p.add_argument("--full", action="store_true",
                   help="model the whole tube even when a screw-periodic sector is exact for the scene")


def _scene(args, perimeter=None):
    data = read_scene(args.scene) if args.scene else None
    return build_scene(
        data, zone=args.zone, perimeter=perimeter, P0=args.P0, course_density=args.course_density,
        length=args.length, thickness=args.thickness, helices=args.helices, shell_law=args.shell_law,
        E=args.E, nu=args.nu, yarn_curve=args.yarn_curve, extrapolate=args.extrapolate, refine=args.refine,
        free_z=args.free_z, contact_surface=args.contact_surface, axial_stretch=args.axial_stretch,
        leg_shape=args.leg_shape, aspect_ratio=args.aspect_ratio, facet_mm=args.facet_mm, surface=args.surface,
        fabric_height=args.fabric_height, yarn_delimiter=args.delimiter, yarn_strain_unit=args.strain_unit,
        yarn_force_unit=args.force_unit, leg_units=args.leg_units, up_axis=args.up_axis,
    )


def default_standard_words():
    """'RAL, Germany (RAL-GZ 387/1)': the default standard (standards.DEFAULT_STANDARD) as the help says it."""
    std = standards.standard(standards.DEFAULT_STANDARD)
    return f"{std.key.upper()}, {std.name}"


def _standard_arg(p, what):
    """--standard KEY: a class standard (the Sigel profile is a reference, not a class), default the default
    standard (read when the parser is built: the help says which)."""
    p.add_argument("--standard", choices=list(standards.STANDARDS), default=None,
                   help=f"{what} (default: {default_standard_words()})")


SOLVE_DESCRIPTION = """Solve one scene to equilibrium and report the interface pressure: a zone (a preset or P0 and Cd) on a leg
(a cylinder, an ellipse, a tapered profile, a scanned surface, a faceted leg), a graduated stocking ([[zone]]
tables along a profile or a scan: its measuring points B, C, ..., its profile and each standard's class at B),
a pressure probe between fabric and leg ([probe]), or a soft leg (tissue over bone, [leg] shape = "soft").
The scene comes from a TOML file (or a result.json); the flags override it. A single zone's headline is
the band mean over its central 30 mm, a stocking's the band mean at point B, where the standards read the
class (every standard's class is printed; the default standard, {default}, shades the stocking's profile figure)."""


def _solve_parser(sub):
    p = sub.add_parser("solve", help="equilibrium pressure of a zone, a stocking, a probe or a soft leg on a leg",
                       description=SOLVE_DESCRIPTION.format(default=default_standard_words()))
    _scene_args(p)
    p.add_argument("--perimeter", type=float, help="leg perimeter (mm)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--compare-rigid", action="store_true",
                   help="soft leg: also give the pressure on the same skin held rigid (rigid_leg_pressure_kpa)")
    _add_export_args(p)
    _long_work_args(p)


#: --max-wall-time's upper bound (s): about four months
MAX_WALL_TIME_S = 1e7


def _long_work_args(p):
    """--max-wall-time and --quiet of the commands that solve (solve, design, sizes)."""
    p.add_argument("--max-wall-time", type=float, metavar="S",
                   help="stop cleanly with exit 3 and write nothing after this many seconds of wall time")
    p.add_argument("--quiet", action="store_true", help="no estimate line and no progress bar on a terminal")


def _long_work(args):
    """The execution context of a solving command: its wall-time limit (checked between Newton iterations) and
    whether the estimate and progress bar show (on a terminal unless --quiet)."""
    if args.max_wall_time is not None:
        check_positive("--max-wall-time", args.max_wall_time, upper=MAX_WALL_TIME_S, unit="s")
    stack = contextlib.ExitStack()
    stack.enter_context(execution(progress=False if args.quiet else "auto", max_wall_time_s=args.max_wall_time))
    if args.command in ("design", "sizes"):  # one bar over their solves, the first solve's estimate above it
        stack.enter_context(progress.watching(args.command))
    return stack


def _cmd_solve(args):
    scene = _scene(args, args.perimeter)
    if scene.leg is None:
        raise InputError("leg perimeter is required: --perimeter MM or [leg] perimeter_mm in the scene")
    _check_export_folder(args)
    if args.compare_rigid and getattr(scene.leg, "tissue", None) is None:
        raise InputError("--compare-rigid compares a soft leg with its rigid skin: the scene's leg is rigid "
                         "([leg] shape = 'soft')")
    with _long_work(args):
        res = solve(scene, model="full" if args.full else scene.model)
    summary = res.summary(compare_rigid=True) if args.compare_rigid else res.summary()
    _export(res, args)
    if args.json:
        _print_json(summary)
        return
    print(render_text(res, summary))


def _check_output_folders(args, names):
    """InputError before any work if an output file's folder does not exist."""
    from pathlib import Path

    for name in names:
        target = getattr(args, name)
        if target and not Path(target).resolve().parent.is_dir():
            raise InputError(f"--{name} {target}: folder does not exist")


def _add_export_args(p):
    p.add_argument("--export", metavar="DIR", help="write result.json, fabric.vtu, leg.vtp, yarns.vtp and PNG maps")
    p.add_argument("--format", action="append", metavar="EXT",
                   help="fabric file format(s) besides vtu, through meshio (e.g. vtk, xdmf); repeatable")
    p.add_argument("--overwrite", action="store_true", help="replace an earlier export in DIR as a whole")


def _check_export_folder(args):
    """Before any work: refuse an export folder that holds an earlier export, unless --overwrite."""
    if args.export:
        check_export_folder(args.export, overwrite=args.overwrite)


def _export(res, args):
    if not args.export:
        return

    try:
        export(res, args.export, formats=("vtu", *(args.format or ())), overwrite=args.overwrite)
    except (OSError, KeyError, ImportError, InputError) as exc:  # unwritable folder, unknown format
        raise InputError(f"--export {args.export}: {exc}") from None


def _slide_parser(sub):
    p = sub.add_parser("slide", help="explicit simulation of pulling the fabric onto the leg over a conical lead-in")
    _scene_args(p)
    p.add_argument("--perimeter", type=float, help="leg perimeter (mm)")
    p.add_argument("--cone-length", type=float, default=20.0, help="lead-in cone length (mm, default 20)")
    p.add_argument("--cone-tip-radius", type=float, help="cone tip radius (mm, default 0.8 x the fabric's radius)")
    p.add_argument("--leg-length", type=float, default=70.0, help="cylinder length (mm, default 70)")
    p.add_argument("--pull-speed", type=float, help="pull speed (mm/s)")
    p.add_argument("--mass-scaling", type=float,
                   help="factor on the fabric's mass (raises the time step; default: chosen for --target-time-step)")
    p.add_argument("--target-time-step", type=float, help="time step the mass scaling is chosen for (s, default 1.5e-4)")
    p.add_argument("--max-wall-time", type=float, help="stop with exit 3 after this many seconds")
    p.add_argument("--damping-ratio", type=float, help="fraction of critical damping of the breathing mode")
    p.add_argument("--json", action="store_true", help="print one JSON object (summary and run figures)")
    p.add_argument("--plot", metavar="FILE.png", help="write the time histories (energies, pressure, pull) as PNG")
    p.add_argument("--history", metavar="FILE.json", help="write the time histories as JSON")
    _add_export_args(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _cmd_slide(args):
    scene = _scene(args, args.perimeter)
    if scene.leg is None:
        raise InputError("leg perimeter is required: --perimeter MM or [leg] perimeter_mm in the scene")
    if scene.free_z:
        raise InputError("--free-z: the slide prescribes the axial motion (as in the paper); drop the flag")
    if scene.axial_stretch != 1.0:
        raise InputError("--axial-stretch: the slide prescribes the axial motion (as in the paper); drop the flag")
    _check_output_folders(args, ("plot", "history"))
    _check_export_folder(args)
    options = {name: value for name, value in (
        ("pull_speed_mm_per_s", args.pull_speed), ("mass_scaling", args.mass_scaling),
        ("damping_ratio", args.damping_ratio), ("tip_radius_mm", args.cone_tip_radius),
        ("target_time_step_s", args.target_time_step), ("max_wall_time_s", args.max_wall_time)) if value is not None}
    res = slide(scene.fabric, scene.leg, cone_length_mm=args.cone_length, leg_length_mm=args.leg_length,
                extrapolate=scene.extrapolate, progress=False if args.quiet else "auto",
                log=None if args.quiet else lambda message: sys.stderr.write(f"compfem: {message}\n"), **options)
    summary = res.summary(include=("explicit",) if args.json else ())
    _export(res, args)
    if args.history:
        atomic_write(args.history, json.dumps(res.history.to_json()))
    if args.plot:
        atomic_figure(args.plot, lambda tmp: res.history.plot(tmp, static_pressure_kpa=res.laplace_pressure_kpa))
    if args.json:
        _print_json(summary)
        return
    print(render_text(res, summary))


def _stocking_scene(args):
    scene = _scene(args)
    if not isinstance(scene.fabric, Stocking):
        raise InputError(f"{args.scene or 'the scene'}: {args.command} needs a stocking ([[zone]] tables, one per zone)")
    if scene.leg is None:
        raise InputError("the stocking needs a leg: [leg] shape = 'profile' or 'surface' in the scene")
    return scene


def _design_parser(sub):
    p = sub.add_parser("design", help="the zones' knitting widths (or course densities) that reach target pressures",
                       description="The zones' knitting widths (or course densities) that reach target pressures at "
                       "the measuring points of a stocking scene; the designed stocking's classes at B are "
                       f"those of every standard (the default standard: {default_standard_words()}).")
    _scene_args(p)
    p.add_argument("--target", action="append", required=True, metavar="POINT=VALUE",
                   help="a target pressure at a measuring point, e.g. B=25mmHg or C=2.1kPa (repeatable, one per zone)")
    p.add_argument("--vary", default="initial_perimeter_mm", choices=["initial_perimeter_mm", "course_density_per_mm"],
                   help="what is designed in each targeted zone (default initial_perimeter_mm, the knitting width)")
    _standard_arg(p, "the class standard the targets and the design are read against")
    p.add_argument("--exact", action="store_true",
                   help="keep a target at B that lies within the tolerance of a class limit (default: moved inside the class)")
    p.add_argument("--write", metavar="DESIGNED.toml", help="write the designed stocking as a scene file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _long_work_args(p)


def _cmd_design(args):
    targets = parse_targets(args.target)
    scene = _stocking_scene(args)
    _check_output_folders(args, ("write",))
    keywords = {**scene.solve_keywords(), "model": "full" if args.full else scene.model}
    keywords.pop("points_mm", None)
    with _long_work(args):
        found = design(scene.fabric, scene.leg, targets, vary=args.vary, points_mm=scene.points_mm,
                       standard=args.standard or standards.DEFAULT_STANDARD, exact=args.exact, **keywords)
    summary = found.summary()
    if args.write:
        atomic_write(args.write, to_toml(scene.replace(fabric=found.stocking, points_mm=found.result.point_heights_mm).tables()))
    if args.json:
        _print_json(summary)
        return
    print("\n".join(found.text()))


def _sizes_parser(sub):
    p = sub.add_parser("sizes", help="each size of a design over its girth range against its class",
                       description="Each size of a stocking design on its leg at the smallest, middle and largest "
                       "girths of its chart, its pressure at B against the class of a standard (the default "
                       f"standard: {default_standard_words()}).")
    _scene_args(p)
    p.add_argument("--chart", required=True, metavar="CHART.csv",
                   help="size chart: size,point,min_girth_mm,max_girth_mm,height_mm (girths and heights in mm)")
    _standard_arg(p, "the class standard")
    p.add_argument("--class", dest="labelled_class", help="the class on the label (default: the class at mid girth)")
    p.add_argument("--plot", metavar="FILE.png", help="pressure at B against girth, one line per size")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _long_work_args(p)


def _cmd_sizes(args):
    scene = _stocking_scene(args)
    chart = SizeChart.from_csv(args.chart)
    _check_output_folders(args, ("plot",))
    fields = {k: getattr(scene, k) for k in ("extrapolate", "free_z", "contact_surface", "axial_stretch", "options")}
    with _long_work(args):
        check = chart.check(scene.fabric, standard=args.standard, labelled_class=args.labelled_class,
                            model="full" if args.full else scene.model, **fields)
    if args.plot:
        named = f"{Path(args.scene).name} ({check.design})" if args.scene else None
        atomic_figure(args.plot, lambda path: check.plot(path, title=named))
    if args.json:
        _print_json(check.to_json())
        return
    print(check.table())
    print("\n".join(check.closing_lines()))


REPORT_DESCRIPTION = """One self-contained HTML page of a design (no network needed; pictures inline): the inputs with units,
the model and why, the headline (a stocking's point B) in kPa and mmHg, the class and its margin under each
standard, a stocking's graduation checks, the p(z) profile, the unrolled map, the section plot, a 3-D view of the
pressure on the leg (turn it with the mouse), the warnings and the provenance. SOURCE is a scene file (solved
first), or a result.json (or its folder) that `compfem solve --export DIR` wrote (read, not solved again)."""


def _report_parser(sub):
    p = sub.add_parser("report", help="one self-contained HTML report of a scene (solved) or of an export's result.json",
                       description=REPORT_DESCRIPTION)
    p.add_argument("source", metavar="SOURCE",
                   help="a scene file (TOML), or a result.json / export folder of `compfem solve --export`")
    p.add_argument("--out", required=True, metavar="FILE.html", help="the report to write (replaced if it exists)")
    _long_work_args(p)


def _cmd_report(args):
    check_report_path(args.out)
    source = Path(args.source)
    if source.is_dir() or source.suffix.lower() == ".json":
        data = read_export(source)  # every check before the page is written
        report_html(data, args.out)
    else:
        scene = build_scene(read_scene(source))
        if scene.leg is None:
            raise InputError(f"{source}: the scene has no leg ([leg] perimeter_mm or a [leg] shape)")
        with _long_work(args):
            res = solve(scene, model=scene.model)
        report_html(res, args.out)
    print(f"wrote {args.out}")


def _batch_parser(sub):
    p = sub.add_parser("batch", help="many scenes from a plan (TOML or CSV) on Dask: this machine's cores, or a cluster",
                       description="Many scenes from a plan (TOML or CSV) on Dask, one row per scene: a single zone's "
                       "band mean and its class under every standard (compression_class.<std>), a stocking's "
                       "pressure at each measuring point (P.pressure_kpa ...), its class at B and graduation under "
                       f"every standard (class_at_B.<std>, graduation.<std>; the default standard: "
                       f"{default_standard_words()}). A plan varies dotted scene keys, a stocking's zones as "
                       "zone.<name>.initial_perimeter_mm or zone.<name>.course_density_per_mm.")
    p.add_argument("plan", help="a TOML plan ([base] scene, [vary] dotted keys and their values) or a CSV of scenes")
    p.add_argument("--out", required=True, metavar="FILE.parquet|FILE.csv", help="the result table, one row per scene")
    p.add_argument("--resume", action="store_true", help="keep the rows already in --out and run the other scenes")
    p.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    p.add_argument("--workers", type=int, help="local cluster: worker processes, one thread each (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (tcp://host:8786) instead")
    p.add_argument("--serial", action="store_true", help="no cluster: solve the scenes one after another in this process")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--report", nargs="?", const="", metavar="FILE.html",
                   help="also write the batch's report (a row per scene, the pressures per variant plotted) as one "
                        "self-contained HTML file (default: <out's stem>_report.html beside --out, e.g. rows_report.html)")


def _batch_report_path(args):
    """The batch report's path: --report FILE, or <out's stem>_report.html beside --out; None without --report."""
    if args.report is None:
        return None
    return Path(args.report) if args.report else Path(args.out).resolve().with_name(Path(args.out).stem + "_report.html")


def _cmd_batch(args):
    if args.serial and (args.scheduler or args.workers):
        raise InputError("--serial runs in this process: it takes no --scheduler or --workers")
    if args.scheduler and args.workers:
        raise InputError("--workers sizes a local cluster: an existing scheduler (--scheduler) has its own workers")
    require_dask()
    report = _batch_report_path(args)
    if report is not None:
        check_report_path(report)
    plan = Plan.read(args.plan)
    t = time.perf_counter()
    frame = batch(plan, "serial" if args.serial else args.scheduler, out=args.out, resume=args.resume,
                  overwrite=args.overwrite, workers=args.workers, progress=False if args.quiet else "auto")
    wall = time.perf_counter() - t
    print(summary_line(frame, wall, args.out))
    if len(frame) and (frame["status"] == "input_error").all():  # no report of a plan that is all bad input
        raise InputError(f"every scene is an input error (the first: {frame['error'].iloc[0]})")
    if report is not None and len(frame):
        batch_report_html(frame, report, varied=plan.varied_keys(), source=plan.source, wall_time_s=wall)
        print(f"wrote {report}")


def _sweep_parser(sub):
    p = sub.add_parser("sweep", help="pressure against leg perimeter, each point continued from the last")
    _scene_args(p)
    p.add_argument("--perimeters", required=True, metavar="START:STOP:STEP|LIST",
                   help="leg perimeters (mm): 200:300:5 (stop included) or 220,230,240")
    p.add_argument("--json", action="store_true", help='print {"results": [...]} as JSON')
    p.add_argument("--csv", metavar="FILE", help="write the rows as CSV")
    p.add_argument("--plot", metavar="FILE.png", help="write pressure against perimeter as PNG")
    p.add_argument("--paper", action="store_true",
                   help="the plot also shows the paper's FE points (Table 3; the paper's ankle or calf zone)")
    _standard_arg(p, "the standard whose compression class each row carries and the plot shades")
    p.add_argument("--inertia", action="store_true",
                   help="count the tangent's negative eigenvalues at each point (one LU each; flags bifurcations)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _cmd_sweep(args):
    perimeters = parse_perimeters(args.perimeters)
    scene = _scene(args)
    _check_output_folders(args, ("csv", "plot"))
    if args.paper:
        if not args.plot:
            raise InputError("--paper marks the paper's points on the plot: give --plot FILE.png too")
        check_paper_zone(scene.fabric.zone)
    result = sweep(scene.fabric, perimeters, leg=scene.leg, free_z=scene.free_z, axial_stretch=scene.axial_stretch,
                   extrapolate=scene.extrapolate,
                   contact_surface=scene.contact_surface, standard=args.standard,
                   progress=False if args.quiet else "auto", keep_results=False,
                   inertia=args.inertia, model="full" if args.full else scene.model, **scene.options)
    if args.csv:
        atomic_write(args.csv, result.to_csv())
    if args.plot:
        atomic_figure(args.plot, lambda path: result.plot(path, paper=args.paper))
    if args.json:
        _print_json(result.to_json())
    else:
        print(result.text(inertia=args.inertia))
    if not all(r["converged"] for r in result.rows):
        raise ConvergenceError(f"{sum(not r['converged'] for r in result.rows)} sweep point(s) did not converge")


def _identify_parser(sub):
    p = sub.add_parser("identify", help="identify an inlay-yarn curve from pressures measured at leg perimeters")
    p.add_argument("pressures", help="CSV with a header perimeter_mm,pressure_kpa (or pressure_mmhg)")
    p.add_argument("--out", required=True, metavar="FILE.csv", help="the yarn curve to write (strain,force_n)")
    _fabric_flags(p, ("--zone", "--P0", "--course-density", "--thickness", "--shell-law", "--E", "--nu", "--free-z",
                      "--axial-stretch", "--contact-surface"))


def _cmd_identify(args):
    _check_output_folders(args, ("out",))
    perimeters, pressures = read_pressures(args.pressures)
    scene = build_scene(None, zone=args.zone, P0=args.P0, course_density=args.course_density, thickness=args.thickness,
                        shell_law=args.shell_law, E=args.E, nu=args.nu, yarn_curve="none")
    curve = identify_yarn(scene.fabric.zone, perimeters, pressures, shell=scene.fabric.shell, free_z=bool(args.free_z),
                          axial_stretch=args.axial_stretch or 1.0, contact_surface=args.contact_surface or "midsurface",
                          source=args.pressures)
    curve.to_csv(args.out, [f"identified by compfem identify from {args.pressures}"])
    print(f"{'strain':>8s} {'force N':>10s}")
    for eps, F in zip(curve.strain[1:], curve.force_n[1:]):
        print(f"{eps:8.4f} {F:10.5f}")
    print(f"wrote {args.out} (identified for " + ", ".join(f"{k} {v}" for k, v in curve.identified_for.items()) + ")")


def _cmd_paper(args):
    if args.figures and not args.out:
        raise InputError("--figures needs --out DIR (the folder the PNG files go into)")

    with terminal_bar(total=6, desc="paper cases", unit="case", disable=args.quiet or not sys.stderr.isatty()) as bar:

        def progress(row):
            bar.set_postfix_str(f"{row['zone']} {row['perimeter_mm']:.0f} mm: {row['wall_time_s']:.1f} s")
            bar.update()

        results = [] if args.figures else None
        rows = run_paper_cases(progress=progress, keep_results=results)
    print(format_tables(rows))
    print(f"\nmachine: {machine_label()}")
    if not args.out:
        return
    write_outputs(rows, args.out)
    print(f"wrote {args.out}/paper_tables.csv, .json, .txt")
    if args.figures:
        write_figures(rows, results, args.out)
        print(f"wrote {args.out}/fig8_pressure_maps.png, fig9_10_validation.png")


def _run(command, args):
    """Run one command; PlausibilityWarnings are printed once each on stderr, after its output."""
    caught = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", PlausibilityWarning)
            command(args)
    finally:  # reported once the recording has stopped: a warning shown while recording is recorded again
        seen = set()
        for w in caught:
            if issubclass(w.category, PlausibilityWarning):
                if str(w.message) not in seen:
                    seen.add(str(w.message))
                    sys.stderr.write(f"compfem: warning: {w.message}\n")
            else:
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)


IMPORT_HELP = ("a module of your own to import first (a file path.py, or a module name importable from here), "
               "whose leg kinds, item kinds and observables it registers; repeat for more")


def import_user_modules(names):
    """Import the user's modules (file paths or module names) that register their own parts; InputError naming
    the one that cannot be imported."""
    for name in names:
        path = Path(name)
        try:
            if path.suffix == ".py":
                if not path.is_file():
                    raise InputError(f"--import {name}: no such file")
                spec = importlib.util.spec_from_file_location(path.stem, path)
                module = importlib.util.module_from_spec(spec)
                sys.modules[path.stem] = module
                spec.loader.exec_module(module)
            else:
                if "" not in sys.path and str(Path.cwd()) not in sys.path:
                    sys.path.insert(0, str(Path.cwd()))
                importlib.import_module(name)
        except InputError:
            raise
        except Exception as exc:  # the user's code: say which module and what went wrong, in one line
            raise InputError(f"--import {name}: {type(exc).__name__}: {exc}") from None


def _deck_parsers(sub):
    p = sub.add_parser("deck", help="write the scene as a CalculiX or Abaqus input deck (deck.inp, deck.json)")
    _scene_args(p)
    p.add_argument("--perimeter", type=float, help="leg perimeter (mm)")
    p.add_argument("--format", choices=FORMATS, default="calculix")
    p.add_argument("--element", choices=ELEMENTS, default="M3D4", help="the fabric's element (default M3D4)")
    p.add_argument("--leg-model", choices=LEG_MODELS, default="contact",
                   help="contact: the growing brick leg and frictionless contact (default); driven: a cylinder "
                        "only, the fabric's radial DOFs prescribed to the leg, their reactions the contact forces")
    p.add_argument("--out", metavar="DIR", required=True, help="the deck's folder (new, or --overwrite)")
    p.add_argument("--overwrite", action="store_true")
    p = sub.add_parser("deck-read", help="a peer's results in a deck folder (CalculiX deck.frd) beside compfem's")
    p.add_argument("folder", help="a folder written by `compfem deck` after `ccx deck` ran in it")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--no-compare", action="store_true", help="do not solve the scene with compfem beside it")
    p.add_argument("--export", metavar="DIR", help="export the peer's result and the difference map (vtu, PNG)")


def _cmd_deck(args):
    """`compfem deck` and `compfem deck-read`: one handler, by the subcommand."""
    if args.command == "deck":
        scene = _scene(args, args.perimeter)
        folder = write_deck(scene, args.out, args.format, element=args.element, leg_model=args.leg_model,
                            overwrite=args.overwrite)
        print(f"{args.format} deck written: {folder / 'deck.inp'} (map: {folder / 'deck.json'})")
        return
    if args.export and not Path(args.export).parent.is_dir():
        raise InputError(f"--export {args.export}: folder does not exist")
    read = read_deck_result(args.folder, compare=not args.no_compare)
    keys = ("mean_pressure_kpa", "band_min_pressure_kpa", "band_max_pressure_kpa", "reaction_mean_pressure_kpa",
            "reaction_total_force_n", "compfem_mean_pressure_kpa", "mean_difference_percent")
    summary = {"folder": read["folder"], "format": read["format"],
               **{k: read[k] for k in keys if read.get(k) is not None}}
    if args.export:
        read["result"].export(Path(args.export) / "peer", overwrite=True)
        if "compfem" in read:
            difference_result(read).export(Path(args.export) / "difference", overwrite=True)
        summary["export"] = args.export
    if args.json:
        _print_json(summary)
        return
    print("\n".join(f"{k}: {v:.6g}" if isinstance(v, float) else f"{k}: {v}" for k, v in summary.items()))


def build_parser():
    """The command line's argparse parser (its subcommands and flags; the docs' CLI reference is read from it).

    Returns
    -------
    argparse.ArgumentParser
        ``compfem``'s parser, with the leg kinds registered so far as ``--leg-shape`` choices.
    """
    parser = _Parser(prog="compfem", description=__doc__.splitlines()[0],
                     epilog=f"Classes are read at point B under fr, ral and uk; the default standard is "
                     f"{default_standard_words()}.")
    parser.add_argument("--version", action="version", version=f"compfem {__version__}")
    parser.add_argument("--import", dest="modules", action="append", default=[], metavar="MODULE", help=IMPORT_HELP)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _solve_parser(sub)
    _sweep_parser(sub)
    _slide_parser(sub)
    _identify_parser(sub)
    _design_parser(sub)
    _sizes_parser(sub)
    _batch_parser(sub)
    _report_parser(sub)
    _deck_parsers(sub)
    p = sub.add_parser("paper", help="reproduce the paper's Tables 3 and 4")
    p.add_argument("--out", metavar="DIR", help="also write paper_tables.{csv,json,txt} into DIR "
                   "(the repository's validation/out/ is regenerated with --out validation/out)")
    p.add_argument("--figures", action="store_true", help="also write Fig. 8 and Figs. 9-10 like PNG files")
    p.add_argument("--quiet", action="store_true")
    return parser


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    early = argparse.ArgumentParser(add_help=False)
    early.add_argument("--import", dest="modules", action="append", default=[])
    try:  # before the parser is built: the modules' leg kinds are --leg-shape choices
        import_user_modules(early.parse_known_args(argv)[0].modules)
    except InputError as exc:
        sys.stderr.write(f"compfem: error: {exc}\n")
        return 2
    args = build_parser().parse_args(argv)
    try:
        commands = {"solve": _cmd_solve, "sweep": _cmd_sweep, "slide": _cmd_slide, "identify": _cmd_identify,
                    "paper": _cmd_paper, "design": _cmd_design, "sizes": _cmd_sizes,
                    "batch": _cmd_batch, "report": _cmd_report, "deck": _cmd_deck, "deck-read": _cmd_deck}
        with execution(avoid_huge_page_stalls=True):  # a program, not a library: the process is the CLI's
            _run(commands[args.command], args)
    except InputError as exc:
        sys.stderr.write(f"compfem: error: {exc}\n")
        return 2
    except WallTimeExceeded as exc:  # a ConvergenceError: exit 3, but said as what it is
        sys.stderr.write(f"compfem: stopped: {exc}\n")
        return 3
    except ConvergenceError as exc:
        sys.stderr.write(f"compfem: did not converge: {exc}\n")
        return 3
    except BrokenPipeError:  # `compfem solve ... | head`: the reader left; say nothing more (Python's own recipe)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
