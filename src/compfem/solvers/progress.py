"""Signs of life of a static solve: the estimate line before it starts and one progress bar of its load path
(the load parameter s in %, load steps, Newton iterations and the last |R|/|f|), on stderr, only where progress
shows (a terminal, or `compfem.execution(progress=True)`).

The drivers tell the bar in force what they do (`stage`, `load_step`, `newton_iteration`: no-ops without one);
`watching` opens the bar of the outermost solve, and the solves inside it (the sector that seeds a whole tube,
the gas law's solves of a bladder, a soft leg's rigid start) report to that one bar, each as a stage.
"""

import contextlib
import contextvars
import os
import shutil
import sys
import time

from ..execution import current, execution, show_progress

_BAR = contextvars.ContextVar("compfem_load_path_bar", default=None)
#: how deep inside the solves that report to the bar in force we are (a whole tube's sector seed: 2)
_DEPTH = contextvars.ContextVar("compfem_load_path_depth", default=0)
#: seconds between two redraws of the bar for Newton iterations (each load step is drawn)
REDRAW_S = 0.2
#: characters of the bar's line besides its description and postfix (": 100%|", a bar of 10, "| [00:00<00:00, ]")
BAR_TEXT_CHARS = 35
#: the terminal's size (columns, rows) where it reports none: a pty of `script` or of some CI runners reports
#: 0 x 0, and tqdm given that draws nothing at all
FALLBACK_SIZE = (80, 24)


def bar_size(file=None):
    """{"ncols": ..., "nrows": ...} for a tqdm bar on `file` (default stderr): the terminal's width less one
    and its rows, FALLBACK_SIZE where the terminal reports 0 (or nothing), so that a bar draws on any terminal."""
    columns = rows = 0
    try:
        columns, rows = os.get_terminal_size((file or sys.stderr).fileno())
    except (AttributeError, ValueError, OSError):  # no file descriptor (a StringIO), or not a terminal
        pass
    if columns <= 0 or rows <= 0:
        try:  # $COLUMNS / $LINES, then stdout's terminal
            fallback = shutil.get_terminal_size(FALLBACK_SIZE)
        except (ValueError, OSError):
            fallback = os.terminal_size(FALLBACK_SIZE)
        columns = columns if columns > 0 else fallback.columns
        rows = rows if rows > 0 else fallback.lines
    columns = columns if columns > 0 else FALLBACK_SIZE[0]
    rows = rows if rows > 0 else FALLBACK_SIZE[1]
    return {"ncols": max(columns - 1, 20), "nrows": rows}


def terminal_bar(**kwargs):
    """A tqdm bar (tqdm's keywords) sized by bar_size: it draws on a terminal that reports 0 x 0."""
    from tqdm import tqdm

    return tqdm(**bar_size(kwargs.get("file")), **kwargs)


class LoadPathBar:
    """A tqdm bar over the load parameter s (0-100 %) whose postfix counts load steps and Newton iterations."""

    def __init__(self, label, file=None):
        self.label = label
        self.steps = self.newton = 0
        self.solves = 0  # the solves inside this bar (design's, sizes'): counted from the second on
        self.residual = None
        self.announced = False  # a solve's estimate line was written above the bar
        self._drawn = 0.0
        self._stage = ""
        self.bar = terminal_bar(total=100, desc=label, unit="%", leave=False, file=file or sys.stderr,
                                bar_format="{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}{postfix}]")

    def _postfix(self):
        text = f"{self.steps} load steps, {self.newton} Newton its"
        return text + (f", |R|/|f| {self.residual:.1e}" if self.residual is not None else "")

    def stage(self, name):
        """A new load path from s = 0 (e.g. 'whole tube, 32550 DOFs')."""
        self._stage = name
        self._to(0.0)

    def _describe(self, postfix):
        """The bar's text less its postfix within the terminal's width: the label (and which of the command's
        solves), then as much of the stage as fits (tqdm would cut the line's end: the postfix)."""
        head = self.label + (f", solve {self.solves}" if self.solves > 1 else "")
        tail = f" ({self._stage})" if self._stage else ""
        room = (self.bar.ncols or 10 ** 6) - len(postfix) - BAR_TEXT_CHARS
        if len(head) + len(tail) > room:
            tail = tail[:room - len(head) - 1] + "…)" if room - len(head) >= 8 else ""
        self.bar.set_description_str(head + tail, refresh=False)
        self.bar.set_postfix_str(postfix, refresh=False)

    def load_step(self, s):
        self.steps += 1
        self._to(s)

    def newton_iteration(self, residual_ratio):
        self.newton += 1
        self.residual = residual_ratio
        if time.perf_counter() - self._drawn >= REDRAW_S:
            self._describe(self._postfix())
            self.bar.refresh()
            self._drawn = time.perf_counter()

    def _to(self, s):
        """Draw the bar at s (every load step is drawn: a path has a few, tqdm alone would skip fast ones)."""
        self.bar.n = round(100 * min(max(s, 0.0), 1.0))
        self._describe(self._postfix())
        self.bar.refresh()
        self._drawn = time.perf_counter()

    def close(self):
        self.bar.close()


def shown():
    """True where progress shows (see compfem.execution.show_progress)."""
    return show_progress()


@contextlib.contextmanager
def watching(label, estimate_line=None):
    """The bar of a solve labelled `label` for the work inside, where progress shows and no outer solve has one;
    estimate_line: printed first on stderr ("compfem: ...") where the bar shows (inside an outer bar: the first
    solve's line only, above that bar)."""
    outer = _BAR.get()
    if outer is not None:
        if estimate_line and _DEPTH.get() == 0:  # one of the command's solves (not a solve inside one): counted
            outer.solves += 1
        if estimate_line and not outer.announced:
            outer.bar.write(f"compfem: {outer.label}: {estimate_line}", file=outer.bar.fp)
            outer.announced = True
        depth = _DEPTH.set(_DEPTH.get() + 1)
        try:
            yield outer
        finally:
            _DEPTH.reset(depth)
        return
    if not shown():
        yield None
        return
    if estimate_line:
        sys.stderr.write(f"compfem: {label}: {estimate_line}\n")
        sys.stderr.flush()
    bar = LoadPathBar(label)
    bar.announced = bool(estimate_line)
    token = _BAR.set(bar)
    depth = _DEPTH.set(1 if estimate_line else 0)  # a solve's own bar: the solves inside it are its stages
    try:
        yield bar
    finally:
        _DEPTH.reset(depth)
        _BAR.reset(token)
        bar.close()


@contextlib.contextmanager
def silenced():
    """No estimate line and no bar for the work inside (a kernel warm-up: its solve is none of the user's),
    whatever the context asks and whatever bar is in force outside; the threads and wall-time limit kept."""
    token = _BAR.set(None)
    try:
        with execution(threads=current().threads, progress=False):
            yield
    finally:
        _BAR.reset(token)


def announce(line):
    """Print `line` ("compfem: ...") on stderr where progress shows and no bar is drawn yet."""
    if _BAR.get() is None and shown():
        sys.stderr.write(f"compfem: {line}\n")
        sys.stderr.flush()


def stage(name):
    bar = _BAR.get()
    if bar is not None:
        bar.stage(name)


def load_step(s):
    bar = _BAR.get()
    if bar is not None:
        bar.load_step(s)


def newton_iteration(residual_ratio):
    bar = _BAR.get()
    if bar is not None:
        bar.newton_iteration(residual_ratio)
