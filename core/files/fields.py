"""Checked, typed access to the fields of a parsed document (JSON or YAML).

:class:`Fields` reads each field in the type courtside uses, or raises a
:class:`~courtside.core.errors.FormatError` naming the file and the field, so every bad
field of a file (:mod:`courtside.core.io`, :mod:`courtside.core.beacons.result`) is
reported by its name.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from typing import Any, NoReturn

import numpy as np

from ..errors import FormatError


def _list_shape(value: Any, budget: list[int], depth: int = 0) -> tuple[int, ...] | None:
    """The shape of regular nested lists, ``()`` for a scalar, ``None`` when ragged.

    A YAML file can make a list that holds itself, or that repeats one alias so often
    that it expands to billions of items: the walk gives up past a few levels and a few
    thousand items (``budget``) and calls the list ragged.
    """
    if not isinstance(value, list | tuple | np.ndarray):
        return ()
    budget[0] -= len(value)
    if depth >= 8 or budget[0] < 0:
        return None
    shapes = {_list_shape(v, budget, depth + 1) for v in value}
    if len(shapes) > 1 or None in shapes:
        return None
    return (len(value), *(shapes.pop() if shapes else ()))


def _describe(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, list | tuple | np.ndarray):
        shape = _list_shape(value, [10_000])
        if shape is None:
            return "a ragged list"
        return f"a list of shape {shape}" if len(shape) > 1 else f"a list of {len(value)}"
    if isinstance(value, Mapping):
        return f"a mapping of {len(value)} fields"
    if isinstance(value, int) and abs(value) >= 10 ** 30:
        return "a number too large for a float"
    text = repr(value)
    return f"{type(value).__name__} {text if len(text) <= 40 else text[:37] + '...'}"


#: The lens models a camera file may name, with their number of distortion coefficients
#: (OpenCV's order; ``cv2.fisheye``'s for Kannala-Brandt). Files without a model are the first.
LENS_MODELS: tuple[tuple[str, int], ...] = (
    ("pinhole-opencv5", 5), ("pinhole-opencv8", 8), ("pinhole-opencv12", 12),
    ("fisheye-kb4", 4))


class Fields:
    """Checked access to the fields of one parsed document (a JSON or YAML mapping).

    Each accessor returns the value in the type courtside uses, or raises
    :class:`FormatError` with a message naming the file and the field
    (``"rig.json: field 'cameras[1].R' is not a rotation ...; <hint>"``).

    Parameters
    ----------
    data : mapping
    source : str or path-like
        The file, named in messages.
    hint : str
        What the user can do, appended to every message.
    prefix : str
        Path of this mapping inside the document (``"cameras[1]."``).
    numeric_strings : bool
        Accept numbers written as strings. PyYAML's YAML 1.1 resolver reads ``1e-05``
        (no dot) as a string, and other tools' YAML holds such numbers.
    """

    def __init__(self, data: Any, source: str | os.PathLike, *, hint: str = "",
                 prefix: str = "", numeric_strings: bool = False) -> None:
        self.source = str(source)
        self.hint = hint
        self.prefix = prefix
        self.numeric_strings = numeric_strings
        if not isinstance(data, Mapping):
            where = f"field '{prefix[:-1]}'" if prefix else "the document"
            raise FormatError(f"{self.source}: {where} must be a mapping of fields, got "
                              f"{_describe(data)}{self._tail()}")
        self.data = data

    def _tail(self) -> str:
        return f"; {self.hint}" if self.hint else ""

    def fail(self, key: str, problem: str) -> NoReturn:
        """Raise a FormatError about field ``key``."""
        raise FormatError(f"{self.source}: field '{self.prefix}{key}' {problem}{self._tail()}")

    def has(self, key: str) -> bool:
        return key in self.data and self.data[key] is not None

    def raw(self, key: str) -> Any:
        """The value of a required field, unchecked."""
        if key not in self.data:
            self.fail(key, "is missing")
        return self.data[key]

    def _child(self, data: Any, prefix: str) -> Fields:
        return Fields(data, self.source, hint=self.hint, prefix=prefix,
                      numeric_strings=self.numeric_strings)

    def sub(self, key: str) -> Fields:
        """A nested mapping."""
        return self._child(self.raw(key), f"{self.prefix}{key}.")

    def items(self, key: str, *, min_len: int = 0) -> list[Fields]:
        """A list of mappings."""
        value = self.raw(key)
        if not isinstance(value, list | tuple):
            self.fail(key, f"must be a list, got {_describe(value)}")
        if len(value) < min_len:
            self.fail(key, f"must hold at least {min_len} entries, got {len(value)}")
        return [self._child(v, f"{self.prefix}{key}[{i}].") for i, v in enumerate(value)]

    def string(self, key: str, *, optional: bool = False) -> str | None:
        """A non-empty string (``None`` when optional and absent or null)."""
        if optional and not self.has(key):
            return None
        value = self.raw(key)
        if not isinstance(value, str) or not value:
            self.fail(key, f"must be a non-empty string, got {_describe(value)}")
        return value

    def strings(self, key: str) -> tuple[str, ...]:
        """An optional list of strings (empty when absent)."""
        if not self.has(key):
            return ()
        value = self.raw(key)
        if not isinstance(value, list | tuple) or not all(isinstance(v, str) for v in value):
            self.fail(key, f"must be a list of strings, got {_describe(value)}")
        return tuple(value)

    def boolean(self, key: str) -> bool:
        value = self.raw(key)
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false, got {_describe(value)}")
        return value

    def _as_number(self, value: Any) -> float | None:
        if isinstance(value, bool):
            return None
        if isinstance(value, int | float | np.integer | np.floating):
            try:
                return float(value)
            except OverflowError:  # an integer beyond the float range: not finite
                return math.inf if value > 0 else -math.inf
        if self.numeric_strings and isinstance(value, str):
            try:
                return float(value)
            except ValueError:
                return None
        return None

    def number(self, key: str, *, minimum: float | None = None, positive: bool = False,
               optional: bool = False, default: float | None = None) -> float | None:
        """A finite number, optionally ``>= minimum`` or ``> 0``."""
        if optional and not self.has(key):
            return default
        value = self.raw(key)
        x = self._as_number(value)
        if x is None:
            self.fail(key, f"must be a number, got {_describe(value)}")
        if not math.isfinite(x):
            self.fail(key, f"must be finite, got {x}")
        if positive and x <= 0:
            self.fail(key, f"must be positive, got {x:g}")
        if minimum is not None and x < minimum:
            self.fail(key, f"must be at least {minimum:g}, got {x:g}")
        return x

    def integer(self, key: str, *, minimum: int | None = None, optional: bool = False,
                default: int | None = None) -> int | None:
        """A whole number (``640`` or ``640.0``), optionally ``>= minimum``."""
        if optional and not self.has(key):
            return default
        value = self.raw(key)
        x = self._as_number(value)
        if x is None or not math.isfinite(x) or x != int(x):
            self.fail(key, f"must be a whole number, got {_describe(value)}")
        if minimum is not None and x < minimum:
            self.fail(key, f"must be at least {minimum}, got {int(x)}")
        return int(x)

    def array(self, key: str, shape: Sequence[int]) -> np.ndarray:
        """A finite float array of ``shape`` (``-1`` for any length) from nested lists."""
        value = self.raw(key)
        expect = "x".join("N" if n < 0 else str(n) for n in shape)
        kind = "list" if len(shape) == 1 else "array"

        def walk(v: Any, depth: int) -> Any:
            if depth == len(shape):
                x = self._as_number(v)
                if x is None:
                    raise ValueError(f"it holds {_describe(v)}")
                return x
            if isinstance(v, np.ndarray):
                v = v.tolist()
            if not isinstance(v, list | tuple) or (shape[depth] >= 0 and len(v) != shape[depth]):
                raise ValueError(f"got {_describe(value)}")
            return [walk(x, depth + 1) for x in v]

        try:
            arr = np.array(walk(value, 0), dtype=float)
        except ValueError as exc:
            self.fail(key, f"must be a {expect} {kind} of numbers, {exc}")
        if not np.all(np.isfinite(arr)):
            self.fail(key, "contains NaN or infinity")
        return arr

    def image_size(self, key: str) -> tuple[int, int]:
        """``[width, height]``, both positive whole numbers."""
        value = self.raw(key)
        if (not isinstance(value, list | tuple) or len(value) != 2
                or any(self._as_number(v) is None for v in value)):
            self.fail(key, f"must be [width, height] in pixels, got {_describe(value)}")
        w, h = (self._as_number(v) for v in value)
        if not (math.isfinite(w) and math.isfinite(h) and w == int(w) and h == int(h)):
            self.fail(key, f"must hold whole numbers of pixels, got {list(value)}")
        if w <= 0 or h <= 0:
            self.fail(key, f"must be positive, got {int(w)}x{int(h)}")
        return int(w), int(h)

    def camera_matrix(self, key: str) -> np.ndarray:
        """A 3x3 ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]`` with positive focal lengths."""
        return self.check_camera_matrix(key, self.array(key, (3, 3)))

    def check_camera_matrix(self, key: str, K: np.ndarray) -> np.ndarray:
        """Check that the 3x3 array ``K`` read from field ``key`` is a camera matrix."""
        if np.any(np.abs(K[1:, :].ravel()[[0, 3, 4]]) > 1e-12) or abs(K[2, 2] - 1.0) > 1e-12:
            self.fail(key, f"must have the form [[fx, s, cx], [0, fy, cy], [0, 0, 1]], got "
                      f"{K.tolist()}")
        if K[0, 0] <= 0 or K[1, 1] <= 0:
            self.fail(key, f"must have positive focal lengths, got fx={K[0, 0]:g}, "
                      f"fy={K[1, 1]:g}")
        return K

    def model_dist(self, model: str, key: str = "dist_coeffs") -> np.ndarray:
        """The distortion coefficients of the lens ``model`` (:meth:`lens_model`)."""
        d = self.array(key, (-1,))
        if len(d) != dict(LENS_MODELS)[model]:
            self.fail(key, f"holds {len(d)} coefficients, but the {model!r} model has "
                      f"{dict(LENS_MODELS)[model]}, in OpenCV's order")
        return d

    def lens_model(self, key: str = "model", dist_key: str = "dist_coeffs") -> str:
        """The camera's lens model named in field ``key`` (absent: ``"pinhole-opencv5"``),
        checked against the coefficients in ``dist_key``.

        Raises
        ------
        FormatError
            An unknown model name, or coefficients that do not match the model.
        """
        name = self.string(key, optional=True) or LENS_MODELS[0][0]
        known = dict(LENS_MODELS)
        if name not in known:
            self.fail(key, f"names an unknown lens model {name!r}; expected one of "
                      f"{', '.join(repr(m) for m, _ in LENS_MODELS)}")
        if self.has(dist_key):
            n = len(self.array(dist_key, (-1,)))
            if n != known[name]:
                self.fail(dist_key, f"holds {n} coefficients, but the {name!r} model has "
                          f"{known[name]}, in OpenCV's order")
        return name

    def rotation(self, key: str, *, tol: float = 1e-6) -> np.ndarray:
        """A 3x3 rotation: orthonormal within ``tol`` with determinant +1."""
        return self.check_rotation(key, self.array(key, (3, 3)))

    def check_rotation(self, key: str, R: np.ndarray, *, tol: float = 1e-6) -> np.ndarray:
        """Check that the array ``R`` read from field ``key`` is a rotation; return it."""
        err = float(np.max(np.abs(R @ R.T - np.eye(3))))
        if err > tol:
            self.fail(key, f"is not a rotation: R @ R.T differs from the identity by {err:.2g}")
        if np.linalg.det(R) < 0:
            self.fail(key, "is a reflection (determinant -1), not a rotation")
        return R
