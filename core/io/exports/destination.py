"""Where an export's files go.

``out_path`` with an extension is the file written; without one, or when it is an existing
folder, it is a folder (created if missing) that receives the format's own file name
(``camera.yaml``, ``camchain.yaml``, ``cameras.txt`` ...).
"""

from __future__ import annotations

import os
import re
from pathlib import Path


def target_file(out_path: str | os.PathLike, default_name: str) -> Path:
    """The file an export writes: ``out_path`` itself, or ``default_name`` inside it.

    Parameters
    ----------
    out_path : str or path-like
        A file (it has an extension) or a folder (it exists, or has no extension).
    default_name : str
        The format's file name, used when ``out_path`` is a folder.

    Returns
    -------
    Path
    """
    out = Path(out_path)
    return out / default_name if out.is_dir() or not out.suffix else out


def safe_file_name(name: str) -> str:
    """A camera name made safe as a file name or a ROS topic (``"cam a/1"`` gives ``"cam_a_1"``).

    Parameters
    ----------
    name : str

    Returns
    -------
    str
        Letters, digits, ``.``, ``_`` and ``-`` only; ``"camera"`` when nothing is left.
    """
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "camera"
