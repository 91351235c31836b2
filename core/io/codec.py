"""Results as JSON: core's dataclasses, numpy arrays and plain values, both ways, so that a
session can hold every computed result and reopen without recomputing.

Safe by construction (no pickle, no ``eval``, no import driven by the file): a dataclass is
stored under its stable type tag (:mod:`courtside.core.io.result_types`), and decoding
instantiates only the registered types, through their own constructor (which validates its
fields), and only plain JSON values otherwise. Files written by courtside 0.1 name their
types ``module:qualname``; those names are read through the legacy alias table.

Non-finite floats are written as the strings ``"nan"``, ``"inf"`` and ``"-inf"`` inside
tagged numbers, so the file stays strict JSON.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from .result_types import LEGACY_TAGS, RESULT_TYPES, TAG_OF

_TYPE = "__dataclass__"
_ARRAY = "__ndarray__"
_TUPLE = "__tuple__"
_FLOAT = "__float__"
_PATH = "__path__"
_DICT = "__dict__"   # a dict whose keys are not all strings
_ALLOWED_DTYPES = {"float64", "float32", "int64", "int32", "int16", "uint16", "uint8", "bool"}


def _is_default(value: Any, default: Any) -> bool:
    """Whether a field holds its default (an array never equals a scalar default)."""
    if value is default:
        return True
    if isinstance(value, np.ndarray) or isinstance(default, np.ndarray):
        return False
    return bool(value == default)


def to_jsonable(obj: Any) -> Any:
    """Encode ``obj`` (registered result types, arrays, tuples, dicts, scalars) as JSON
    values.

    Raises
    ------
    FormatError
        For a value that has no JSON form here (an open file, a callable ...).
    """
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        f = float(obj)
        return f if math.isfinite(f) else {_FLOAT: repr(f)}
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        if obj.dtype.name not in _ALLOWED_DTYPES:
            raise FormatError(f"cannot store an array of dtype {obj.dtype}")
        flat = [to_jsonable(v) for v in obj.ravel().tolist()]
        return {_ARRAY: flat, "dtype": obj.dtype.name, "shape": list(obj.shape)}
    if isinstance(obj, Path):
        return {_PATH: str(obj)}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        tag = TAG_OF.get(type(obj))
        if tag is None:
            raise FormatError(f"cannot store {type(obj).__qualname__}: it is not a registered "
                              "result type (courtside.core.io.result_types)")
        fields = {f.name: to_jsonable(getattr(obj, f.name))
                  for f in dataclasses.fields(obj) if f.init and not (
                      f.metadata.get("omit_if_default")
                      and _is_default(getattr(obj, f.name), f.default))}
        return {_TYPE: tag, "fields": fields}
    if isinstance(obj, tuple):
        return {_TUPLE: [to_jsonable(v) for v in obj]}
    if isinstance(obj, list):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, dict):
        if all(isinstance(k, str) for k in obj):
            if any(k.startswith("__") and k.endswith("__") for k in obj):
                return {_DICT: [[k, to_jsonable(v)] for k, v in obj.items()]}
            return {k: to_jsonable(v) for k, v in obj.items()}
        return {_DICT: [[to_jsonable(k), to_jsonable(v)] for k, v in obj.items()]}
    raise FormatError(f"cannot store a value of type {type(obj).__name__}")


def from_jsonable(doc: Any, *, where: str = "result") -> Any:
    """Decode what :func:`to_jsonable` wrote.

    Raises
    ------
    FormatError
        For anything it would not have written: an unknown or non-core type, a bad array,
        fields a dataclass does not accept, or values its constructor refuses.
    """
    if doc is None or isinstance(doc, bool | int | str):
        return doc
    if isinstance(doc, float):
        return doc
    if isinstance(doc, list):
        return [from_jsonable(v, where=where) for v in doc]
    if not isinstance(doc, dict):
        raise FormatError(f"{where}: unexpected value of type {type(doc).__name__}")
    if _FLOAT in doc:
        text = doc[_FLOAT]
        if text not in ("nan", "inf", "-inf"):
            raise FormatError(f"{where}: bad non-finite number {text!r}")
        return float(text)
    if _PATH in doc:
        if not isinstance(doc[_PATH], str):
            raise FormatError(f"{where}: a path must be a string")
        return Path(doc[_PATH])
    if _TUPLE in doc:
        if not isinstance(doc[_TUPLE], list):
            raise FormatError(f"{where}: a tuple must hold a list")
        return tuple(from_jsonable(v, where=where) for v in doc[_TUPLE])
    if _DICT in doc:
        items = doc[_DICT]
        if not isinstance(items, list) or not all(isinstance(i, list) and len(i) == 2
                                                  for i in items):
            raise FormatError(f"{where}: a keyed mapping must be a list of pairs")
        out = {}
        for k, v in items:
            key = from_jsonable(k, where=where)
            try:
                hash(key)
            except TypeError:
                raise FormatError(f"{where}: a mapping key must be a plain value") from None
            out[key] = from_jsonable(v, where=where)
        return out
    if _ARRAY in doc:
        return _array(doc, where)
    if _TYPE in doc:
        return _dataclass(doc, where)
    return {k: from_jsonable(v, where=f"{where}.{k}") for k, v in doc.items()}


def _array(doc: dict, where: str) -> np.ndarray:
    dtype, shape, flat = doc.get("dtype"), doc.get("shape"), doc[_ARRAY]
    if not isinstance(dtype, str) or dtype not in _ALLOWED_DTYPES or \
            not isinstance(shape, list) or not isinstance(flat, list):
        raise FormatError(f"{where}: a stored array needs a known dtype, a shape and values")
    if not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in shape):
        raise FormatError(f"{where}: an array shape must be non-negative integers")
    if len(shape) > 32 or math.prod(shape) != len(flat):
        raise FormatError(f"{where}: an array of {len(shape)} dimensions and "
                          f"{math.prod(shape) if len(shape) <= 32 else 'too many'} elements "
                          f"cannot hold {len(flat)} values")
    values = [from_jsonable(v, where=where) for v in flat]
    if not all(isinstance(v, int | float) for v in values):
        raise FormatError(f"{where}: array values must be numbers")
    try:
        return np.array(values, dtype=dtype).reshape(shape)
    except (ValueError, OverflowError) as exc:
        raise FormatError(f"{where}: bad array values ({exc})") from None


def _dataclass(doc: dict, where: str) -> Any:
    name, fields = doc.get(_TYPE), doc.get("fields")
    if not isinstance(name, str) or not isinstance(fields, dict):
        raise FormatError(f"{where}: a stored result needs a type tag and its fields")
    cls = RESULT_TYPES.get(LEGACY_TAGS.get(name, name))
    if cls is None:
        raise FormatError(f"{where}: {name[:80]!r} is not one of courtside's result types "
                          "(a file from another version of courtside?)")
    kwargs = {k: from_jsonable(v, where=f"{where}.{k}") for k, v in fields.items()}
    try:
        return cls(**kwargs)
    except Exception as exc:  # the constructor's own validation
        raise FormatError(f"{where}: a stored {cls.__qualname__} is invalid ({exc})") from None
