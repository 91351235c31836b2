"""Files a widget exports, written atomically: :func:`write_atomic`."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def write_atomic(path: str | os.PathLike, write: Callable[[str], object]) -> Path:
    """Call ``write(temporary_path)``, then move the file onto ``path``.

    The temporary file sits beside ``path`` with the same suffix (exporters choose the
    format from it), so a crash never leaves a half-written file under the final name.

    Parameters
    ----------
    path : path-like
    write : callable
        Writes the file at the path it is given.

    Returns
    -------
    Path
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}",
                               dir=target.parent)
    os.close(fd)
    try:
        write(tmp)
        if not os.path.exists(tmp) or os.path.getsize(tmp) == 0:
            raise OSError(f"nothing was written for {target}")
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return target


__all__ = ["write_atomic"]
