"""Atomic file output: write to a temporary file beside the target, then rename."""

import os
import tempfile
from pathlib import Path


def atomic_write(path, text):
    """Write `text` to `path` so that a failure leaves no half-written file."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual permissions
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_figure(path, draw):
    """Call draw(tmp_path) to write a PNG beside `path`, then rename it into place; nothing is left on failure."""
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp.png")
    try:
        draw(tmp)
        tmp.replace(target)
    finally:
        tmp.unlink(missing_ok=True)
