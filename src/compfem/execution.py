"""What the caller decides for the whole process, not the library: how many threads the compiled kernels
use and whether long work shows a progress bar.

    with compfem.execution(threads=1, progress=False):   # e.g. in a Dask worker with one thread
        compfem.solve(scene)

    with compfem.execution(max_wall_time_s=600):         # stop long work cleanly (WallTimeExceeded)
        compfem.design(stocking, leg, targets)

Without a context: COMPFEM_THREADS (environment) or every core numba has, and a progress bar when
stderr is a terminal. The threads are never more than the cores numba was started with.

`execution(avoid_huge_page_stalls=True)` also turns numpy's huge-page advice off while the context lasts
(where the kernel would stall on it, see `avoid_huge_page_stalls`); the CLI and the batch workers ask for
it, `import compfem` changes nothing process-wide.
"""

import contextlib
import contextvars
import os
import sys
import threading
import time
from dataclasses import dataclass, replace
from pathlib import Path

from .errors import InputError, WallTimeExceeded, check_positive, check_whole

_CURRENT = contextvars.ContextVar("compfem_execution", default=None)


@dataclass(frozen=True)
class Execution:
    """threads: compiled-kernel threads (None: COMPFEM_THREADS or all); progress: "auto", True or False;
    max_wall_time_s: the wall-time limit (s) long work inside stops at (WallTimeExceeded), deadline_s: when,
    on time.perf_counter's clock (None: no limit)."""

    threads: int | None = None
    progress: object = "auto"
    max_wall_time_s: float | None = None
    deadline_s: float | None = None

    def __post_init__(self):
        if self.threads is not None:
            object.__setattr__(self, "threads", check_whole("threads", self.threads, 1))
        if self.progress not in ("auto", True, False):
            raise InputError(f"progress must be 'auto', True or False, got {self.progress!r}")


def current():
    """The Execution in force: the innermost `execution` context, else the environment's."""
    found = _CURRENT.get()
    if found is not None:
        return found
    env = os.environ.get("COMPFEM_THREADS", "").strip()
    if env:
        try:
            return Execution(threads=int(env))
        except ValueError:
            raise InputError(f"COMPFEM_THREADS must be a whole number >= 1, got {env!r}") from None
    return Execution()


def _limited(chosen, max_wall_time_s):
    """`chosen` (an Execution) with the wall-time limit of max_wall_time_s seconds from now added, the enclosing
    context's limit kept where it comes first (an inner context never lifts a limit)."""
    outer = _CURRENT.get()
    if max_wall_time_s is not None:
        seconds = check_positive("max_wall_time_s", max_wall_time_s, upper=1e7, unit="s")
        deadline = time.perf_counter() + seconds
        if outer is None or outer.deadline_s is None or deadline < outer.deadline_s:
            return replace(chosen, max_wall_time_s=seconds, deadline_s=deadline)
    if outer is not None and outer.deadline_s is not None:
        return replace(chosen, max_wall_time_s=outer.max_wall_time_s, deadline_s=outer.deadline_s)
    return chosen


@contextlib.contextmanager
def execution(threads=None, progress="auto", avoid_huge_page_stalls=False, max_wall_time_s=None):
    """Set, for the work inside a with block, compfem's kernel threads, progress bars and wall-time limit.

    Without a context: COMPFEM_THREADS (environment) or every core numba has, and a progress bar when
    stderr is a terminal. The threads are never more than the cores numba was started with.

    Parameters
    ----------
    threads : int, optional
        Compiled-kernel threads (count, >= 1); None: COMPFEM_THREADS or all.
    progress : str or bool, optional
        "auto" (a bar when stderr is a terminal), True or False.
    avoid_huge_page_stalls : bool, optional
        True: numpy's huge-page advice is off inside it where the kernel would stall on it
        (process-wide, until the last such context ends, then as before); False leaves numpy's
        setting alone.
    max_wall_time_s : float, optional
        A static solve, design or size check inside stops with WallTimeExceeded (a ConvergenceError)
        at the first Newton iteration past this many seconds from now (s); an enclosing context's
        earlier limit holds.

    Yields
    ------
    Execution
        The settings in force.

    Raises
    ------
    InputError
        threads not a whole number >= 1, an unknown progress, avoid_huge_page_stalls not a bool, or
        max_wall_time_s outside (0, 1e7] s.

    Examples
    --------
    >>> import compfem as cf
    >>> with cf.execution(threads=1, progress=False) as settings:
    ...     res = cf.solve(cf.Fabric.paper("ankle"), cf.Cylinder(perimeter_mm=230))
    >>> settings.threads
    1
    """
    if avoid_huge_page_stalls not in (True, False):
        raise InputError(f"avoid_huge_page_stalls must be True or False, got {avoid_huge_page_stalls!r}")
    token = _CURRENT.set(_limited(Execution(threads, progress), max_wall_time_s))
    holding = avoid_huge_page_stalls is True and _hold_huge_page_advice_off()
    try:
        yield _CURRENT.get()
    finally:
        _CURRENT.reset(token)
        if holding:
            _release_huge_page_advice()


#: where Linux's transparent huge pages are compacted synchronously for a region that asks for them
THP_DEFRAG = Path("/sys/kernel/mm/transparent_hugepage/defrag")
STALLING_DEFRAG_MODES = ("always", "madvise", "defer+madvise")


def _multiarray():
    import numpy

    return getattr(getattr(numpy, "_core", None), "multiarray", None)


def _huge_page_advice():
    """numpy's huge-page advice (True: on), None where this numpy does not say."""
    get = getattr(_multiarray(), "_get_madvise_hugepage", None)
    return None if get is None else bool(get())


def _set_huge_page_advice(on):
    set_ = getattr(_multiarray(), "_set_madvise_hugepage", None)
    if set_ is not None and on is not None:
        set_(on)


def avoid_huge_page_stalls(defrag_file=None):
    """Turn off numpy's huge-page advice for its large arrays where the kernel would then compact memory
    synchronously on the first touch of each one (copies of a 160 MB array: bench_components.txt), unless
    NUMPY_MADVISE_HUGEPAGE says otherwise. Process-wide, for a program's entry point (the CLI, a batch
    worker, a benchmark); defrag_file: THP_DEFRAG by default. True if it was turned off."""
    if "NUMPY_MADVISE_HUGEPAGE" in os.environ:
        return False
    try:
        text = (THP_DEFRAG if defrag_file is None else defrag_file).read_text()
    except OSError:
        return False
    mode = text[text.find("[") + 1:text.find("]")] if "[" in text else ""
    advise = getattr(_multiarray(), "_set_madvise_hugepage", None)
    if mode not in STALLING_DEFRAG_MODES or advise is None:
        return False
    advise(False)
    return True


_avoid_huge_page_stalls = avoid_huge_page_stalls  # for execution(), whose keyword has the same name
# contexts that hold the advice off (threads of one worker may each be in one) and the advice before the first
_HUGE_PAGE_LOCK = threading.Lock()
_huge_page_holders = 0
_advice_before_holders = None


def _hold_huge_page_advice_off():
    """Turn the advice off (where it stalls) for one more context; False if nothing was changed."""
    global _huge_page_holders, _advice_before_holders
    with _HUGE_PAGE_LOCK:
        if _huge_page_holders == 0:
            before = _huge_page_advice()
            if not _avoid_huge_page_stalls():
                return False
            _advice_before_holders = before
        _huge_page_holders += 1
        return True


def _release_huge_page_advice():
    """One context fewer; the last one puts the advice back as it was."""
    global _huge_page_holders
    with _HUGE_PAGE_LOCK:
        _huge_page_holders -= 1
        if _huge_page_holders == 0:
            _set_huge_page_advice(_advice_before_holders)


@contextlib.contextmanager
def wall_time_limit(max_wall_time_s):
    """The context in force with a wall-time limit of max_wall_time_s seconds from now (None: as it is)."""
    if max_wall_time_s is None:
        yield
        return
    token = _CURRENT.set(_limited(current(), max_wall_time_s))
    try:
        yield
    finally:
        _CURRENT.reset(token)


def check_wall_time(what="the solve"):
    """WallTimeExceeded if the context's wall-time limit has passed (a few hundred ns when it has not)."""
    found = _CURRENT.get()
    if found is not None and found.deadline_s is not None and time.perf_counter() > found.deadline_s:
        raise WallTimeExceeded(f"{what} stopped at its wall-time limit of {found.max_wall_time_s:g} s "
                               "(max_wall_time_s, --max-wall-time): no result")


def kernel_threads(available):
    """Threads for a compiled kernel: the caller's choice, at most the `available` (numba's) threads."""
    chosen = current().threads
    return available if chosen is None else min(chosen, available)


def show_progress(progress="auto"):
    """True if a progress bar should show: an explicit True/False wins, "auto" defers to the context
    (whose "auto" means: stderr is a terminal)."""
    if progress == "auto":
        progress = current().progress
    return sys.stderr.isatty() if progress == "auto" else progress is True
