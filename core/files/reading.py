"""Reading courtside's files with their checks: the path, the text, the JSON and its format.

Every courtside file carries ``"format": "courtside.<kind>/1"`` (:func:`format_tag`).
:func:`read_json` refuses a file of another kind or of a newer version before anything else
is read, and refuses ``NaN`` and ``Infinity`` (which Python's :mod:`json` would otherwise
accept). :func:`require_file` and :func:`read_text` are the checks every reader starts with,
JSON or YAML (:mod:`courtside.core.io`). The fields of a parsed document are then read
through :class:`courtside.core.files.fields.Fields`.
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path
from typing import Any

from ..errors import FormatError, InputFileError

FORMAT_VERSION = 1
_KIND = re.compile(r"[a-z][a-z0-9_-]*")
_FORMAT = re.compile(r"courtside\.([a-z][a-z0-9_-]*)/(\d{1,9})")


def format_tag(kind: str) -> str:
    """The ``"format"`` value of a courtside file of ``kind``, e.g. ``"courtside.rig/1"``."""
    if not _KIND.fullmatch(kind):
        raise ValueError(f"not a file kind: {kind!r}")
    return f"courtside.{kind}/{FORMAT_VERSION}"


class _NonFinite(ValueError):
    pass


def _refuse_constant(name: str) -> float:
    raise _NonFinite(name)


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):  # 1e999 parses to inf
        raise _NonFinite(text)
    return value


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


class _DuplicateKey(ValueError):
    pass


def require_file(path: str | os.PathLike, expected: str) -> Path:
    """Check that ``path`` is an existing file, before a reader opens it.

    Parameters
    ----------
    path : str or path-like
    expected : str
        What the file should be, for the message (``"a Kalibr camchain YAML file"``).

    Returns
    -------
    Path

    Raises
    ------
    InputFileError
        The path does not exist or is a folder.
    """
    p = Path(path)
    if not p.exists():
        raise InputFileError(f"{p}: file not found; check the path (expected {expected})")
    if p.is_dir():
        raise InputFileError(f"{p} is a folder; give the path of {expected}")
    return p


def read_text(path: str | os.PathLike, expected: str) -> str:
    """Read a UTF-8 text file (a leading byte-order mark is dropped).

    Parameters
    ----------
    path : str or path-like
    expected : str
        What the file should be, for messages (``"a ROS camera_info YAML file"``).

    Returns
    -------
    str

    Raises
    ------
    InputFileError
        The file is missing, a folder, or unreadable.
    FormatError
        It is not UTF-8 text.
    """
    p = require_file(path, expected)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise InputFileError(f"{p}: cannot read the file ({exc.strerror or exc}); "
                             "check its permissions") from exc
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FormatError(f"{p} is not a text file (not UTF-8); expected {expected}") from exc


def read_json(path: str | os.PathLike, kind: str, *, format_required: bool = True) -> dict:
    """Read a courtside JSON file and check its ``"format"``.

    Parameters
    ----------
    path : str or path-like
    kind : str
        The expected kind: ``"camera"``, ``"rig"``, ``"track"`` ...
    format_required : bool
        False for a file people write by hand (``POINTS.json``), which may leave
        ``"format"`` out; a ``"format"`` that is there is checked all the same.

    Returns
    -------
    dict
        The parsed document, ``"format"`` included.

    Raises
    ------
    InputFileError
        The file is missing or cannot be read.
    FormatError
        It is not JSON, holds ``NaN``/``Infinity`` or a repeated key, is not a
        ``courtside.<kind>/1`` file, or was written by a newer courtside.
    """
    p = Path(path)
    expected = format_tag(kind)
    text = read_text(p, f"a {expected} JSON file")
    try:
        data = json.loads(text, parse_constant=_refuse_constant, parse_float=_finite_float,
                          object_pairs_hook=_unique_keys)
    except _NonFinite as exc:
        raise FormatError(f"{p} contains the non-finite number {exc}; courtside files never "
                          "hold NaN or infinity: fix the value or write the file again") from exc
    except _DuplicateKey as exc:
        raise FormatError(f"{p}: the key {exc} appears twice in one object; remove one "
                          "of them") from exc
    except json.JSONDecodeError as exc:
        raise FormatError(f"{p} is not valid JSON ({exc.msg} at line {exc.lineno}, column "
                          f"{exc.colno}); fix the file or write it again") from exc
    except ValueError as exc:  # an integer of more digits than Python converts (4300)
        raise FormatError(f"{p} holds a number too long to read ({exc}); courtside never "
                          "writes one: fix the value or write the file again") from exc
    except RecursionError as exc:
        raise FormatError(f"{p} nests lists or objects too deeply to be a {expected} "
                          "file; fix the file or write it again") from exc
    if not isinstance(data, dict):
        what = f" with \"format\": \"{expected}\"" if format_required else ""
        raise FormatError(f"{p}: expected a JSON object{what}, "
                          f"got a JSON {type(data).__name__}")
    fmt = data.get("format")
    if fmt is None and not format_required:
        return data
    if fmt is None:
        raise FormatError(f"{p} has no \"format\" field, so it is not a courtside file; "
                          f"expected \"format\": \"{expected}\"")
    m = _FORMAT.fullmatch(fmt) if isinstance(fmt, str) else None
    if m is None:
        raise FormatError(f"{p}: \"format\" is {fmt!r}, not a courtside format; "
                          f"expected \"{expected}\"")
    got_kind, version = m.group(1), int(m.group(2))
    if got_kind != kind:
        raise FormatError(f"{p} is a courtside.{got_kind} file, not a courtside.{kind} file; "
                          f"give a {expected} file here")
    if version > FORMAT_VERSION:
        raise FormatError(f"{p} is {fmt}, written by a newer courtside; this version reads "
                          f"{expected} only: update courtside to read it")
    if version != FORMAT_VERSION:
        raise FormatError(f"{p}: {fmt} is not a version courtside ever wrote; "
                          f"expected \"{expected}\"")
    return data
