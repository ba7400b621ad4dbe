"""compfem's version and the provenance of a run: the package's __version__, the git commit of the checkout it
runs from (if any), and the versions of the libraries its numbers depend on."""

import functools
import subprocess
from importlib import metadata
from pathlib import Path

__version__ = "0.1.0"

#: the libraries whose versions a run records (distribution names)
LIBRARIES = ("numpy", "scipy", "numba", "scikit-fem", "pyamg")


def provenance():
    """Where this process's numbers come from (computed once per process; a copy each call).

    Returns
    -------
    dict
        ``compfem_version`` (str); ``git_commit`` (the checkout's HEAD, 40 hex digits) and ``git_dirty``
        (True if tracked files differ from it), both None when compfem does not run from a git checkout
        (an installed wheel) or git is absent; ``libraries``: {name: version or None if not installed}.
    """
    record = _provenance()
    return {**record, "libraries": dict(record["libraries"])}


@functools.cache
def _provenance():
    commit, dirty = _git_state(Path(__file__).resolve().parent.parent.parent)
    libraries = {}
    for name in LIBRARIES:
        try:
            libraries[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            libraries[name] = None
    return {"compfem_version": __version__, "git_commit": commit, "git_dirty": dirty, "libraries": libraries}


def _git_state(root):
    """(HEAD commit, dirty flag) of the git checkout at `root`, or (None, None) if it is not one or git fails."""
    if not (root / ".git").exists() or not (root / "src" / "compfem").is_dir():
        return None, None
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=5, check=True).stdout.strip()
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=5, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None, None
    if len(head) != 40:
        return None, None
    return head, bool(status.strip())


def provenance_label(record=None):
    """One line of a provenance record (default: this process's), for a deck header or a table cell.

    Parameters
    ----------
    record : dict, optional
        a `provenance()` dict

    Returns
    -------
    str
        e.g. "compfem 0.1.0 (git 1a2b3c4d5e6f, dirty); numpy 2.1.3, scipy 1.14.1, numba 0.60.0, scikit-fem 10.0.2,
        pyamg 5.2.1"
    """
    p = provenance() if record is None else record
    git = (f" (git {p['git_commit'][:12]}{', dirty' if p['git_dirty'] else ''})" if p.get("git_commit")
           else " (not a git checkout)")
    libs = ", ".join(f"{k} {v or 'absent'}" for k, v in p["libraries"].items())
    return f"compfem {p['compfem_version']}{git}; {libs}"
