"""Writing courtside's JSON files: indented, matrix rows on one line, atomically.

:func:`dumps_json` is the text courtside writes (numpy scalars and arrays converted, NaN and
infinity refused); :func:`write_json` puts it in place through
:mod:`courtside.core.files.atomic`, so a failed write leaves the previous file as it was.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from .atomic import write_text_atomic


def _scalar_json(value: Any) -> str:
    if isinstance(value, np.generic):
        value = value.item()
    if value is not None and not isinstance(value, str | bool | int | float):
        raise TypeError(f"cannot store a {type(value).__name__} in JSON")
    return json.dumps(value, allow_nan=False, ensure_ascii=False)


def _is_container(value: Any) -> bool:
    return isinstance(value, Mapping | list | tuple | np.ndarray)


def _encode(value: Any, level: int) -> str:
    """JSON with objects and nested lists indented, lists of scalars on one line."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    pad, inner = "  " * level, "  " * (level + 1)
    if isinstance(value, Mapping):
        if not value:
            return "{}"
        items = []
        for key, item in value.items():
            if not isinstance(key, str):
                raise TypeError(f"JSON object keys must be strings, got {key!r}")
            items.append(f"{inner}{json.dumps(key, ensure_ascii=False)}: "
                         f"{_encode(item, level + 1)}")
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list | tuple):
        if not any(_is_container(v) for v in value):
            return "[" + ", ".join(_scalar_json(v) for v in value) + "]"
        return "[\n" + ",\n".join(inner + _encode(v, level + 1) for v in value) + "\n" + pad + "]"
    return _scalar_json(value)


def dumps_json(obj: Mapping) -> str:
    """Serialize a document as courtside writes it: indented, matrix rows on one line.

    Raises
    ------
    ValueError
        A value is NaN or infinite.
    TypeError
        A value is not JSON data (numpy scalars and arrays are converted).
    """
    return _encode(obj, 0) + "\n"


def write_json(path: str | os.PathLike, obj: Mapping) -> Path:
    """Write a document as JSON, atomically.

    Parameters
    ----------
    path : str or path-like
        The file to create or replace; its folder is created if missing.
    obj : mapping
        JSON data; numpy scalars and arrays are converted to numbers and lists.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    FormatError
        A value is NaN or infinite; nothing is written.
    CourtsideError
        The file cannot be written; the previous file is left as it was.
    """
    p = Path(path)
    try:
        text = dumps_json(obj)
    except ValueError as exc:
        raise FormatError(f"cannot write {p}: a value is NaN or infinite ({exc}); "
                          "the result being saved is degenerate, compute it again") from exc
    return write_text_atomic(p, text)
