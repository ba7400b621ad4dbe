"""Signs of life of a static solve: the estimate line before it starts and one progress bar of its load path
(the load parameter s in %, load steps, Newton iterations and the last |R|/|f|), on stderr, only where progress
shows (a terminal, or `compfem.execution(progress=True)`).

The drivers tell the bar in force what they do (`stage`, `load_step`, `newton_iteration`: no-ops without one);
`watching` opens the bar of the outermost solve, and the solves inside it (the sector that seeds a whole tube,
the gas law's solves of a bladder, a soft leg's rigid start) report to that one bar, each as a stage.
"""

import contextlib
import contextvars
import sys
import time

from ..execution import show_progress

_BAR = contextvars.ContextVar("compfem_load_path_bar", default=None)
#: seconds between two redraws of the bar for Newton iterations (each load step is drawn)
REDRAW_S = 0.2


class LoadPathBar:
    """A tqdm bar over the load parameter s (0-100 %) whose postfix counts load steps and Newton iterations."""

    def __init__(self, label, file=None):
        from tqdm import tqdm

        self.label = label
        self.steps = self.newton = 0
        self.residual = None
        self.announced = False  # a solve's estimate line was written above the bar
        self._drawn = 0.0
        self.bar = tqdm(total=100, desc=label, unit="%", leave=False, file=file or sys.stderr,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}{postfix}]")

    def _postfix(self):
        text = f"{self.steps} load steps, {self.newton} Newton its"
        return text + (f", |R|/|f| {self.residual:.1e}" if self.residual is not None else "")

    def stage(self, name):
        """A new load path from s = 0 (e.g. 'whole tube, 32550 DOFs')."""
        self.bar.set_description_str(f"{self.label} ({name})", refresh=False)
        self._to(0.0)

    def load_step(self, s):
        self.steps += 1
        self._to(s)

    def newton_iteration(self, residual_ratio):
        self.newton += 1
        self.residual = residual_ratio
        if time.perf_counter() - self._drawn >= REDRAW_S:
            self.bar.set_postfix_str(self._postfix(), refresh=False)
            self.bar.refresh()
            self._drawn = time.perf_counter()

    def _to(self, s):
        """Draw the bar at s (every load step is drawn: a path has a few, tqdm alone would skip fast ones)."""
        self.bar.n = round(100 * min(max(s, 0.0), 1.0))
        self.bar.set_postfix_str(self._postfix(), refresh=False)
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
        if estimate_line and not outer.announced:
            outer.bar.write(f"compfem: {outer.label}: {estimate_line}", file=outer.bar.fp)
            outer.announced = True
        yield outer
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
    try:
        yield bar
    finally:
        _BAR.reset(token)
        bar.close()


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
