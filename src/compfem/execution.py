"""What the caller decides for the whole process, not the library: how many threads the compiled kernels
use and whether long work shows a progress bar.

    with compfem.execution(threads=1, progress=False):   # e.g. in a Dask worker with one thread
        compfem.solve(scene)

Without a context: COMPFEM_THREADS (environment) or every core numba has, and a progress bar when
stderr is a terminal. The threads are never more than the cores numba was started with.
"""

import contextlib
import contextvars
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError, check_whole

_CURRENT = contextvars.ContextVar("compfem_execution", default=None)


@dataclass(frozen=True)
class Execution:
    """threads: compiled-kernel threads (None: COMPFEM_THREADS or all); progress: "auto", True or False."""

    threads: int | None = None
    progress: object = "auto"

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


@contextlib.contextmanager
def execution(threads=None, progress="auto"):
    """Context in which compfem uses `threads` kernel threads and shows progress bars as asked."""
    token = _CURRENT.set(Execution(threads, progress))
    try:
        yield _CURRENT.get()
    finally:
        _CURRENT.reset(token)


#: where Linux's transparent huge pages are compacted synchronously for a region that asks for them
THP_DEFRAG = Path("/sys/kernel/mm/transparent_hugepage/defrag")
STALLING_DEFRAG_MODES = ("always", "madvise", "defer+madvise")


def avoid_huge_page_stalls(defrag_file=THP_DEFRAG):
    """Turn off numpy's huge-page advice for its large arrays where the kernel would then compact memory
    synchronously on the first touch of each one (copies of a 160 MB array: bench_components.txt), unless
    NUMPY_MADVISE_HUGEPAGE says otherwise. True if it was turned off."""
    if "NUMPY_MADVISE_HUGEPAGE" in os.environ:
        return False
    try:
        text = defrag_file.read_text()
    except OSError:
        return False
    mode = text[text.find("[") + 1:text.find("]")] if "[" in text else ""
    import numpy

    advise = getattr(getattr(getattr(numpy, "_core", None), "multiarray", None), "_set_madvise_hugepage", None)
    if mode not in STALLING_DEFRAG_MODES or advise is None:
        return False
    advise(False)
    return True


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
