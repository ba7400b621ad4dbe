"""Batches of scenes on Dask: this machine's cores by default, a cluster when given.

    table = compfem.batch(scenes)                      # a list of Scenes, or a Plan
    table = compfem.batch(Plan.read("plan.toml"), client="tcp://10.0.0.5:8786", out="results.parquet")

A plan (TOML) is a base scene and the values to vary, their product (default) or zip:

    mode = "product"
    [base.zone]
    preset = "ankle"
    [base.leg]
    perimeter_mm = 230
    [vary]
    "leg.perimeter_mm" = [220, 230, 240]
    "zone.course_density_per_mm" = [1.2, 1.467]

or a CSV whose columns are dotted scene keys and whose rows are scenes. Each scene is one row of the
result table: the varied keys, the outputs of the observables that apply to its scenes (compfem.observables,
None where a status is not "ok" or a value does not apply), status ("ok" | "input_error" | "not_converged", or
"error" for an exception compfem does not expect: a bug to report), error, wall_time_s and worker.
Scenes that differ only in the leg's perimeter are one task, solved along one equilibrium path in
increasing perimeter (each point continued from the last, as `compfem sweep` does). Tasks are pure:
a task that runs again (its worker was killed) gives the same rows. Rows stream to `out` (Parquet or
CSV by its extension) as tasks finish, the file always a whole table; `resume=True` keeps its rows
and runs only the scenes not in it.

By default a LocalCluster on the loopback interface: one worker process per core, one thread each
(compfem's kernels then use one thread too). Nothing listens on another interface unless the caller
passes a scheduler address; tables are read back as Parquet/CSV and plans as TOML/CSV, never unpickled.
"""

import csv
import difflib
import hashlib
import io
import itertools
import json
import os
import socket
import time
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from . import observables
from .atomic import atomic_write
from .errors import ConvergenceError, InputError, check_whole
from .execution import execution, show_progress
from .plausibility import PlausibilityWarning
from .scene import SCHEMA, Scene, build_scene, check_value, read_scene, scene_tables, validate_scene_data
from .solvers.static import equilibrium_path, solve_on
from .warmup import load_kernels
from .units import kpa_to_mmhg
from .version import provenance_label

MODES = ("product", "zip")
STATUSES = ("ok", "input_error", "not_converged", "error")
ROW_END = ("status", "error", "wall_time_s", "worker")
INSTALL_HINT = "pip install 'compfem[distributed]'"
SCHEDULER_TIMEOUT_S = 3.0


def require_dask():
    """The distributed module, or an InputError saying in one line how to install it."""
    try:
        import distributed
        import pandas  # noqa: F401 - the result table
    except ImportError:
        raise InputError(f"batches run on Dask, which is not installed: {INSTALL_HINT}") from None
    return distributed


# -- plans -----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Case:
    """One scene of a plan: its position, the varied keys' values and its scene data (read_scene's layout)."""

    index: int
    inputs: dict
    data: dict = field(repr=False)


#: what a plan may vary in each [[zone]] of a stocking: "zone.<name>.<key>" (or "zone.<number>.<key>", from 1)
ZONE_KEYS = ("initial_perimeter_mm", "course_density_per_mm", "start_height_mm", "end_height_mm")


def _zone_position(zones, which):
    """The position in `zones` ([[zone]] tables) of the zone a plan key names: by name, or by its number from 1."""
    names = [z.get("name") for z in zones]
    if which in names:
        return names.index(which)
    if which.isdigit() and 1 <= int(which) <= len(zones):
        return int(which) - 1
    return None


def _set_dotted(data, key, value):
    section, name = key.split(".", 1)
    if section == "zone" and isinstance(data.get("zone"), list):  # a stocking: zone.<name | number>.<key>
        which, field_name = name.rsplit(".", 1)
        data["zone"][_zone_position(data["zone"], which)][field_name] = value
        return
    data.setdefault(section, {})[name] = value


def plan_keys(zones=None):
    """Every dotted key a plan may vary: a scene file's "section.key" (a one-zone base), or with a stocking's
    [[zone]] tables each zone's "zone.<name>.<key>" and "zone.<number>.<key>" instead of the one [zone]'s."""
    keys = [f"{s}.{k}" for s in SCHEMA for k in SCHEMA[s] if not isinstance(SCHEMA[s][k], dict)
            and not (zones is not None and s == "zone")]
    for k, zone in enumerate(zones or ()):
        keys += [f"zone.{zone.get('name', k + 1)}.{f}" for f in ZONE_KEYS] + [f"zone.{k + 1}.{f}" for f in ZONE_KEYS]
    return keys


def check_dotted_key(key, where, zones=None):
    """InputError unless `key` is a key a plan may vary (plan_keys; zones: the base's [[zone]] tables of a
    stocking); the message says the closest one to three keys. (section, key, its schema kind)."""
    key = str(key)
    section, _, name = key.partition(".")
    if zones is not None and section == "zone":
        which, _, field_name = name.rpartition(".")
        if which and field_name in ZONE_KEYS and _zone_position(zones, which) is not None:
            return section, name, "number"
    elif section in SCHEMA and name in SCHEMA[section] and not isinstance(SCHEMA[section][name], dict):
        return section, name, SCHEMA[section][name]
    close = difflib.get_close_matches(key, plan_keys(zones), n=3, cutoff=0.6)
    if zones is not None and section == "zone" and not close:  # a zone's name mistyped or a one-zone key
        close = difflib.get_close_matches(key, plan_keys(zones), n=3, cutoff=0.3)
    quoted = [repr(k) for k in close]
    hint = (f"did you mean {', '.join(quoted[:-1]) + ' or ' if len(quoted) > 1 else ''}{quoted[-1]}?" if close else
            f"a dotted key of a scene file, section.key, the sections {', '.join(SCHEMA)}"
            + ("; a stocking's zones are zone.<name>.<key> with a key among " + ", ".join(ZONE_KEYS)
               if zones is not None else ""))
    raise InputError(f"{where}: unknown scene key {key!r} ({hint})")


@dataclass(frozen=True)
class Plan:
    """Scenes varied from a base scene: a batch's plan.

    A base scene's data and the values of dotted scene keys to vary (their product or zip), or explicit
    rows of dotted keys (a CSV plan). `cases` lists its scenes; `read` reads a TOML or CSV plan file.

    Parameters
    ----------
    base : dict
        The base scene's tables, as a scene file holds them (lengths in mm).
    vary : dict, optional
        {dotted key: list of values}, e.g. {"leg.perimeter_mm": [220, 230, 240]}.
    mode : str, optional
        "product" (every combination, default) or "zip" (the lists side by side, one length).
    rows : tuple of dict, optional
        Explicit scenes as {dotted key: value} (a CSV plan; then base holds only its folder).
    source : str, optional
        Where the plan came from, for messages.

    See Also
    --------
    batch : Solve a plan's scenes.
    Scene : One scene.

    Examples
    --------
    >>> import compfem as cf
    >>> plan = cf.Plan(base={"zone": {"preset": "ankle"}, "leg": {"perimeter_mm": 230}},
    ...                vary={"leg.perimeter_mm": [220, 240]})
    >>> plan.cases_inputs()
    [{'leg.perimeter_mm': 220}, {'leg.perimeter_mm': 240}]
    """

    base: dict
    vary: dict = field(default_factory=dict)
    mode: str = "product"
    rows: tuple = ()
    source: str = "plan"

    @classmethod
    def read(cls, path):
        """Read a plan from a TOML or CSV file.

        Parameters
        ----------
        path : str or path-like
            A TOML plan ([base], [vary], mode) or a CSV (a header of dotted scene keys, one row per scene).

        Returns
        -------
        Plan
            The checked plan.

        Raises
        ------
        InputError
            A file that cannot be read, is not UTF-8, TOML or CSV, or holds an unknown key, a value of the
            wrong kind, or no scene (the message names the file and what is wrong).
        """
        path = Path(path)
        try:
            text = path.read_bytes().decode("utf-8-sig")
        except OSError as exc:
            raise InputError(f"plan {path}: cannot be read ({exc.strerror or exc})") from None
        except UnicodeDecodeError as exc:
            raise InputError(f"plan {path}: not UTF-8 text ({exc})") from None
        if path.suffix.lower() == ".csv":
            return cls._from_csv(text, path)
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"plan {path}: not valid TOML ({exc})") from None
        unknown = set(data) - {"base", "vary", "mode"}
        if unknown:
            raise InputError(f"plan {path}: unknown key {sorted(unknown)[0]!r} (a plan has [base], [vary] and mode)")
        base, vary, mode = data.get("base", {}), data.get("vary", {}), data.get("mode", "product")
        if isinstance(base, str):  # base = "scene.toml": a scene file of its own, relative to the plan
            base = read_scene(path.parent / base)
        elif not isinstance(base, dict):
            raise InputError(f"plan {path}: base must be a [base] table of scene tables or a scene file's path, "
                             f"got {base!r}")
        else:
            base = _checked_base(base, path)
        if not isinstance(vary, dict):
            raise InputError(f"plan {path}: [vary] must be a table of dotted scene keys = lists of values")
        plan = cls(base=base, vary=vary, mode=mode, source=str(path))
        plan.check()
        return plan

    @classmethod
    def _from_csv(cls, text, path):
        reader = csv.reader(io.StringIO(text))
        try:
            header = next(reader)
        except StopIteration:
            raise InputError(f"plan {path}: empty CSV (a header of dotted scene keys, then one row per scene)") from None
        for key in header:
            check_dotted_key(key.strip(), f"plan {path}")  # a CSV plan has no base: no stocking's zones
        rows = []
        for line, cells in enumerate(reader, start=2):
            if not any(c.strip() for c in cells):
                continue
            if len(cells) != len(header):
                raise InputError(f"plan {path} line {line}: {len(cells)} cells for {len(header)} columns")
            rows.append({k.strip(): _csv_value(c) for k, c in zip(header, cells) if c.strip()})
        plan = cls(base={"_dir": str(path.parent)}, rows=tuple(rows), source=str(path))
        plan.check()
        return plan

    def check(self):
        """Check the plan's keys and values.

        Raises
        ------
        InputError
            An unknown mode or key, a value of the wrong kind, one zone's field varied twice, ragged zip
            lists, or no scene.
        """
        where = f"plan {self.source}"
        if self.mode not in MODES:
            raise InputError(f"{where}: mode must be one of {', '.join(map(repr, MODES))}, got {self.mode!r}")
        zones = self.base.get("zone") if isinstance(self.base.get("zone"), list) else None
        for key, values in self.vary.items():
            _, _, kind = check_dotted_key(key, where, zones)
            if not isinstance(values, list) or not values:
                raise InputError(f"{where}: [vary] {key!r} must be a non-empty list of values, got {values!r}")
            for value in values:
                check_value(f"{where}: [vary] {key}", kind, value)
        if zones is not None:  # zone.ankle.<key> and zone.1.<key> are one input: varied once
            seen = {}
            for key in (k for k in self.vary if k.startswith("zone.")):
                which, _, field_name = key.split(".", 1)[1].rpartition(".")
                same = seen.setdefault((_zone_position(zones, which), field_name), key)
                if same != key:
                    raise InputError(f"{where}: [vary] {same!r} and {key!r} are the same zone's {field_name}: keep one")
        for k, row in enumerate(self.rows):
            for key, value in row.items():
                _, _, kind = check_dotted_key(key, where)
                check_value(f"{where} row {k + 1}: {key}", kind, value)
        if self.mode == "zip" and len({len(v) for v in self.vary.values()}) > 1:
            lengths = ", ".join(f"{k} {len(v)}" for k, v in self.vary.items())
            raise InputError(f"{where}: mode = 'zip' needs lists of one length, got {lengths}")
        if not self.cases_inputs():
            raise InputError(f"{where}: no scene (an empty [vary] list or no CSV rows)")

    def varied_keys(self):
        """The dotted keys the plan varies, in order.

        Returns
        -------
        list of str
            its [vary] keys, or a CSV plan's columns
        """
        return list(self.vary) or list(dict.fromkeys(k for r in self.rows for k in r))

    def cases_inputs(self):
        """List the varied keys' values of each scene, in order.

        Returns
        -------
        list of dict
            {dotted key: value} per scene.
        """
        if self.rows:
            return [dict(r) for r in self.rows]
        keys = list(self.vary)
        combine = zip if self.mode == "zip" else itertools.product
        return [dict(zip(keys, values)) for values in combine(*(self.vary[k] for k in keys))] if keys else [{}]

    def cases(self):
        """List the plan's scenes as Cases.

        Returns
        -------
        list of Case
            Each with its position, the varied keys' values and its scene data.
        """
        out = []
        for index, inputs in enumerate(self.cases_inputs()):
            data = json.loads(json.dumps({k: v for k, v in self.base.items() if k != "_dir"}))
            for key, value in inputs.items():
                _set_dotted(data, key, value)
            data["_dir"] = self.base.get("_dir", ".")
            out.append(Case(index, inputs, data))
        return out


def _checked_base(base, path):
    """The [base] tables validated as a scene file's (read_scene's checks), with the plan's folder."""
    data = validate_scene_data(dict(base), f"plan {path}: [base]")
    data["_dir"] = str(Path(path).parent)
    return data


def _csv_value(cell):
    text = cell.strip()
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    if text.startswith("["):
        try:
            return json.loads(text)
        except json.JSONDecodeError:
            return text
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


# -- tasks ---------------------------------------------------------------------------------------

def scene_id(scene):
    """A short stable identifier of a scene's inputs (its tables' hash): what --resume matches rows on."""
    return hashlib.sha256(scene._key().encode()).hexdigest()[:16]


def _inputs_of(scene):
    """A scene's tables flattened to dotted keys (a yarn curve by its hash, not its data)."""
    flat = {}
    for section, table in scene.tables().items():
        if isinstance(table, dict):
            for key, value in table.items():
                if section == "yarn" and key in ("strain", "force_n"):
                    continue
                flat[f"{section}.{key}"] = json.dumps(value) if isinstance(value, (list, dict)) else value
        elif isinstance(table, list):
            flat[section] = json.dumps(table, sort_keys=True)
    return flat


def _group_key(scene):
    """Scenes with one key are one task: equal but for the leg's perimeter (its family is the same)."""
    leg = scene.leg
    if leg is None or not hasattr(leg, "with_perimeter"):
        return (scene_id(scene),)
    try:
        unit = leg.with_perimeter(100.0)
    except (InputError, NotImplementedError, AttributeError):
        return (scene_id(scene),)
    return (scene_id(scene.replace(leg=unit)),)


_KERNELS_LOADED = False
_WORKER_FABRICS = {}  # fabric tables -> Fabric: a worker keeps the last fabrics' meshes and patterns across tasks
WORKER_FABRICS_KEPT = 8


def _worker_fabric(fabric):
    key = json.dumps(fabric_key(fabric), sort_keys=True, default=str)
    kept = _WORKER_FABRICS.pop(key, fabric)
    _WORKER_FABRICS[key] = kept  # the newest last
    while len(_WORKER_FABRICS) > WORKER_FABRICS_KEPT:
        _WORKER_FABRICS.pop(next(iter(_WORKER_FABRICS)))
    return kept


def fabric_key(fabric):
    return {k: v for k, v in scene_tables(fabric, None).items() if k != "leg"}


def output_columns(scenes, chosen=None):
    """The output columns of a table of these scenes (before any solve): the observables' batch columns."""
    return observables.table_columns("batch", list(dict.fromkeys(observables.scene_kind(s) for s in scenes)), chosen)


def run_task(members, threads=1, chosen=None):
    """Solve one task: members are (position, Scene) pairs that share a group key, solved in increasing
    leg perimeter along one equilibrium path. A list of (position, row) pairs; never raises for a
    scene's own failure (its row says it). chosen: the observables of the rows (default the registry's;
    a batch passes its client's, so that a worker process reports what the client registered)."""
    global _KERNELS_LOADED
    if not _KERNELS_LOADED:  # once per process: a worker keeps them across tasks
        load_kernels()
        _KERNELS_LOADED = True
    worker = _worker_name()
    ordered = sorted(members, key=lambda m: (getattr(m[1].leg, "perimeter_mm", 0.0) or 0.0, m[0]))
    out, path = [], None
    columns = output_columns([scene for _, scene in members], chosen)
    with execution(threads=threads, progress=False, avoid_huge_page_stalls=True), warnings.catch_warnings():
        warnings.simplefilter("ignore", PlausibilityWarning)  # the row carries them
        for position, scene in ordered:
            t = time.perf_counter()
            row = dict.fromkeys(columns)
            try:
                fabric = _worker_fabric(scene.fabric)
                if path is None:
                    path, points = equilibrium_path(fabric, scene.leg, **scene.solve_keywords())
                result = solve_on(path, scene.leg, points)
                row.update(observables.table_row("batch", result, columns, chosen), status="ok", error=None)
            except ConvergenceError as exc:
                row.update(status="not_converged", error=str(exc))
                path = None  # the next scene of the task starts afresh, as it would alone after a failure
            except InputError as exc:
                row.update(status="input_error", error=str(exc))
                path = None
            except Exception as exc:  # noqa: BLE001 - a bug: one row says so, the batch goes on
                row.update(status="error", error=f"{type(exc).__name__}: {exc}")
                path = None
            row.update(wall_time_s=time.perf_counter() - t, worker=worker, provenance=provenance_label())
            out.append((position, row))
    return out


def _worker_name():
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


# -- the batch -----------------------------------------------------------------------------------

def _prepare(scenes):
    """([(position, Scene, inputs)], [(position, inputs, error) of the scenes that could not be built], the
    varied keys) from a Plan or a list of Scenes."""
    if isinstance(scenes, Plan):
        ready, failed = [], []
        for case in scenes.cases():
            try:
                ready.append((case.index, build_scene(case.data), case.inputs))
            except InputError as exc:
                failed.append((case.index, case.inputs, str(exc)))
        return ready, failed, scenes.varied_keys()
    scenes = list(scenes)
    if not scenes:
        raise InputError("batch: no scenes given")
    for k, s in enumerate(scenes):
        if not isinstance(s, Scene):
            raise InputError(f"batch: scene {k} is a {type(s).__name__}, not a compfem Scene (or give a Plan)")
    flat = [_inputs_of(s) for s in scenes]
    keys = sorted({k for f in flat for k in f})
    varied = [k for k in keys if len({json.dumps(f.get(k), sort_keys=True, default=str) for f in flat}) > 1]
    return [(k, s, {key: f.get(key) for key in varied}) for k, (s, f) in enumerate(zip(scenes, flat))], [], varied


def _columns(varied, outputs):
    # provenance: the compfem version, git commit and library versions of the process that solved the row
    return ["scene", "scene_id", "provenance", *varied, *outputs, *ROW_END]


class _Table:
    """The result rows, written whole to `out` (Parquet or CSV) at most every `every_s` seconds."""

    def __init__(self, out, columns, rows, every_s=1.0):
        self.out, self.columns, self.rows, self.every_s = out, columns, rows, every_s
        self._written = time.monotonic()

    def add(self, rows):
        self.rows += rows
        if self.out is not None and time.monotonic() - self._written >= self.every_s:
            self.write()

    def frame(self):
        import pandas as pd

        frame = pd.DataFrame(self.rows, columns=self.columns)
        return frame.sort_values("scene", kind="stable").reset_index(drop=True)

    def write(self):
        if self.out is not None:
            write_table(self.frame(), self.out)
        self._written = time.monotonic()


def write_table(frame, path):
    """Write a result table atomically: Parquet for .parquet, CSV otherwise."""
    path = Path(path)
    if path.suffix.lower() == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        tmp = path.with_name(f".{path.name}.tmp")
        try:
            pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), tmp)
            tmp.replace(path)
        finally:
            tmp.unlink(missing_ok=True)
    else:
        atomic_write(path, frame.to_csv(index=False))


def read_table(path):
    """A result table back from Parquet or CSV (a pandas DataFrame); InputError if it is not one."""
    import pandas as pd

    path = Path(path)
    try:
        frame = pd.read_parquet(path) if path.suffix.lower() == ".parquet" else pd.read_csv(path)
    except Exception as exc:  # noqa: BLE001 - pyarrow and pandas raise many kinds for a file that is not a table
        raise InputError(f"--resume {path}: not a result table ({exc})") from None
    if "scene_id" not in frame.columns or "status" not in frame.columns:
        raise InputError(f"--resume {path}: not a compfem batch table (no scene_id and status columns)")
    return frame


def check_output(out, *, resume=False, overwrite=False):
    """InputError for an output that exists without resume/overwrite, or whose folder does not exist."""
    if out is None:
        return
    out = Path(out)
    if resume and overwrite:
        raise InputError("--resume and --overwrite exclude each other: keep the rows or replace them")
    if not out.parent.is_dir():
        raise InputError(f"--out {out}: folder {out.parent} does not exist")
    if out.suffix.lower() not in (".parquet", ".csv"):
        raise InputError(f"--out {out}: a result table is .parquet or .csv")
    if out.exists() and not (resume or overwrite):
        raise InputError(f"--out {out} exists: --resume to keep its rows and run the rest, --overwrite to replace it")


def connect(client=None, workers=None, *, environ=None):
    """(a dask Client, a function that closes what was opened here): `client` an existing Client, a
    scheduler address, or None for a LocalCluster on the loopback interface (`workers` processes, one
    thread each; default one per core; `environ` their nanny's environment, default
    local_cluster_environ())."""
    import dask


    distributed = require_dask()
    if isinstance(client, distributed.Client):
        return client, lambda: None
    if isinstance(client, str):
        try:
            opened = distributed.Client(client, timeout=SCHEDULER_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--scheduler {client}: no Dask scheduler answered within {SCHEDULER_TIMEOUT_S:g} s "
                             f"({type(exc).__name__})") from None
        return opened, opened.close
    if client is not None:
        raise InputError(f"client must be a dask Client, a scheduler address or None, got {type(client).__name__}")
    n = len(os.sched_getaffinity(0)) if workers is None else check_whole("workers", workers, 1, 256)
    # The setting stays for the cluster's life, so that a worker the nanny restarts gets it too.
    setting = dask.config.set({"distributed.nanny.pre-spawn-environ":
                               local_cluster_environ() if environ is None else environ})
    cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None, silence_logs=50)
    opened = distributed.Client(cluster)

    def close():
        opened.close()
        cluster.close()
        setting.__exit__(None, None, None)

    return opened, close


def batch(scenes, client=None, *, out=None, resume=False, overwrite=False, workers=None, progress="auto"):
    """Solve many scenes on Dask (this machine's cores by default), one table row per scene.

    Scenes that differ only in the leg's perimeter are one task, solved along one equilibrium path
    in increasing perimeter (as `sweep` does). Each row holds the varied keys, the outputs of the
    observables that apply (None where the status is not "ok"), ``status`` ("ok", "input_error",
    "not_converged", or "error" for an exception compfem does not expect), ``error``,
    ``wall_time_s`` and ``worker``. See the module doc.

    Parameters
    ----------
    scenes : list of Scene or Plan
        The scenes.
    client : None or str or distributed.Client, optional
        None: a LocalCluster here (`workers` processes, one per core by default); a scheduler address
        (``"tcp://host:8786"``) or a dask Client: that cluster; "serial": in this process.
    out : str or path-like, optional
        A .parquet or .csv file the rows stream to as tasks finish (always a whole table).
    resume : bool, optional
        Keep the rows already in `out`, run only the scenes missing from it.
    overwrite : bool, optional
        Replace an existing `out` (otherwise an existing file is an error unless resume).
    workers : int, optional
        Worker processes of the local cluster (count).
    progress : str or bool, optional
        "auto" (a bar on a terminal), True or False.

    Returns
    -------
    pandas.DataFrame
        One row per scene: ``scene``, ``scene_id``, the varied keys, ``mean_pressure_kpa`` (kPa),
        ``mean_pressure_mmhg`` (mmHg), the classes, ..., ``status``, ``error``, ``wall_time_s`` (s),
        ``worker``.

    Raises
    ------
    InputError
        A plan that builds no scene, or an `out` that is not .parquet or .csv, lies in a missing folder,
    exists without resume or overwrite, or is given both.

    See Also
    --------
    Plan : Scenes varied from a base scene.
    sweep : Perimeters of one zone in this process.

    Examples
    --------
    >>> import compfem as cf
    >>> plan = cf.Plan(base={"zone": {"preset": "ankle"}, "leg": {"perimeter_mm": 230}},
    ...                vary={"leg.perimeter_mm": [220, 240]})
    >>> table = cf.batch(plan, client="serial", progress=False)
    >>> print(table[["leg.perimeter_mm", "mean_pressure_kpa", "status"]].round(2).to_string(index=False))
     leg.perimeter_mm  mean_pressure_kpa status
                  220               2.08     ok
                  240               2.29     ok
    """
    check_output(out, resume=resume, overwrite=overwrite)
    ready, failed, varied = _prepare(scenes)
    if failed and not ready:  # a plan that builds no scene is a bad plan, not a table of errors
        more = f" (and {len(failed) - 1} more)" if len(failed) > 1 else ""
        raise InputError(f"plan {scenes.source}: no scene can be built; scene {failed[0][0] + 1}: {failed[0][2]}{more}")
    chosen = observables.registered_observables()
    outputs = output_columns([scene for _, scene, _ in ready], chosen)
    columns = _columns(varied, outputs)
    done = set()
    kept = []
    if resume and out is not None and Path(out).exists():
        previous = read_table(out)
        done = set(previous["scene_id"])
        kept = [{c: r.get(c) for c in columns} for r in previous.to_dict("records")]
    rows = list(kept)
    for index, inputs, message in failed:  # no scene to hash: the inputs stand for it
        sid = hashlib.sha256(json.dumps(inputs, sort_keys=True, default=str).encode()).hexdigest()[:16]
        if sid not in done:
            rows.append({"scene": index, "scene_id": sid, "provenance": provenance_label(), **inputs,
                         **dict.fromkeys(outputs), "status": "input_error",
                         "error": message, "wall_time_s": 0.0, "worker": None})
    todo = {}
    for position, scene, inputs in ready:
        sid = scene_id(scene)
        if sid not in done:
            todo.setdefault(_group_key(scene), []).append((position, scene, inputs, sid))
    table = _Table(out, columns, rows)
    tasks = [[(pos, scene) for pos, scene, _, _ in members] for members in todo.values()]
    meta = {pos: (inputs, sid) for members in todo.values() for pos, _, inputs, sid in members}
    opened, close = (None, lambda: None) if client == "serial" or not tasks else connect(client, workers)
    bar = None
    if show_progress(progress) and tasks:
        from .solvers.progress import terminal_bar

        bar = terminal_bar(total=len(meta), unit="scene", desc="batch")

    def finished(pairs):
        new = [{"scene": pos, "scene_id": meta[pos][1], **meta[pos][0], **row} for pos, row in pairs]
        table.add(new)
        if bar is not None:
            bar.update(len(new))

    try:
        if opened is None:
            for members in tasks:
                finished(run_task(members, threads=None))
        else:
            from distributed import as_completed

            futures = [opened.submit(run_task, members, chosen=chosen, pure=False, key=f"compfem-task-{k}-{_task_token(members)}")
                       for k, members in enumerate(tasks)]
            for future in as_completed(futures):
                finished(future.result())
    finally:
        close()
        if bar is not None:
            bar.close()
        table.write()
    return table.frame()


def _task_token(members):
    return hashlib.sha256("".join(scene_id(s) for _, s in members).encode()).hexdigest()[:12]


def local_cluster_environ():
    """The environment compfem's local cluster gives its workers: Dask's nanny default without
    MALLOC_TRIM_THRESHOLD_=65536, which returns freed memory to the system at once, and made compfem's
    solves (large arrays allocated and freed each Newton iteration) about 1.5 x slower (bench_batch.py). For a
    LocalCluster of your own: dask.config.set({"distributed.nanny.pre-spawn-environ": local_cluster_environ()})."""
    import dask

    return {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ", {}).items()
            if k != "MALLOC_TRIM_THRESHOLD_"}


def worker_memory_mb(client):
    """Resident memory (MB) of each worker process of a client's cluster: {address: MB}."""
    return client.run(_rss_mb)


def _rss_mb():
    import psutil

    return psutil.Process().memory_info().rss / 2**20


def summary_line(frame, wall_s, out=None):
    """'40 scenes: 38 ok, 2 not_converged in 12.3 s; mean pressure 1.729 to 2.290 kPa = 13.0 to 17.2 mmHg ->
    results.parquet' (a batch of stockings: 'pressure at B ...')."""
    counts = frame["status"].value_counts()
    parts = ", ".join(f"{int(counts[s])} {s}" for s in STATUSES if s in counts)
    rows = frame.loc[frame["status"] == "ok"]
    ok = rows["mean_pressure_kpa"].dropna()
    # a stocking's mean_pressure_kpa is its headline, point B's: say so when every row is a stocking's
    at_B = "B.pressure_kpa" in frame and len(rows) and rows["B.pressure_kpa"].notna().all()
    span = (f"; {'pressure at B' if at_B else 'mean pressure'} {ok.min():.3f} to {ok.max():.3f} kPa = "
            f"{kpa_to_mmhg(ok.min()):.1f} to {kpa_to_mmhg(ok.max()):.1f} mmHg" if len(ok) else "")
    return f"{len(frame)} scenes: {parts} in {wall_s:.1f} s{span}" + (f" -> {out}" if out else "")
