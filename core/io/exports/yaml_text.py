"""YAML as the ROS and Kalibr exports write and read it: plain, safe, atomic."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ...errors import FormatError
from ...files.atomic import write_text_atomic
from ...files.reading import read_text


def float_list(a: np.ndarray) -> list[float]:
    """The values of an array, flattened, as plain Python floats (YAML writes them as such).

    Parameters
    ----------
    a : array_like, any shape

    Returns
    -------
    list of float
    """
    return [float(v) for v in np.asarray(a, dtype=float).reshape(-1)]


def dump_yaml(path: Path, doc: dict, *, comments: tuple[str, ...] = ()) -> Path:
    """Write ``doc`` as block YAML (short lists in flow style), keys in their order, atomically.

    Parameters
    ----------
    path : Path
    doc : dict
        Plain Python values only (``yaml.safe_dump``).
    comments : tuple of str
        Lines written first, each as a ``# `` comment.

    Returns
    -------
    Path
        ``path``.
    """
    header = "".join(f"# {line}\n" for line in comments)
    return write_text_atomic(
        path, header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))


def load_yaml(path: str | os.PathLike, expected: str, hint: str) -> Any:
    """Parse a YAML file with PyYAML's safe loader, every failure a :class:`FormatError`.

    Parameters
    ----------
    path : str or path-like
    expected : str
        What the file should be, for messages (``"a Kalibr camchain YAML file"``).
    hint : str
        What to do, appended to messages.

    Returns
    -------
    object
        The parsed document (not yet checked).

    Raises
    ------
    InputFileError
        The file is missing or unreadable.
    FormatError
        It is not UTF-8 text, not YAML, holds a tagged value that cannot be built, or nests
        too deeply.
    """
    text = read_text(path, expected)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise FormatError(f"{path} is not valid YAML ({problem}{where}); {hint}") from exc
    except (ValueError, TypeError, OverflowError, AttributeError, KeyError,
            IndexError) as exc:  # a tagged value PyYAML's constructors cannot build
        raise FormatError(f"{path}: a value cannot be read ({exc}); {hint}") from exc
    except RecursionError as exc:
        raise FormatError(f"{path} nests lists or mappings too deeply to be {expected}; "
                          f"{hint}") from exc
