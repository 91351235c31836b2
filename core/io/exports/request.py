"""What every exporter is given and what it gives back."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import overload

from ...calibration.result import CalibrationResult
from .cameras import Posed
from .lens_refit import DEFAULT_MAX_REFIT_PX, LensRefit


@dataclass(frozen=True)
class ExportRequest:
    """One export to do.

    Attributes
    ----------
    cameras : tuple of Posed
        The cameras, in the rig's order.
    out_path : Path
        A file or a folder (:mod:`.destination`).
    result : CalibrationResult or None
        The calibration of a single camera, for the formats that keep its figures (OpenCV's
        ``avg_reprojection_error`` and board size).
    max_refit_px : float
        The largest pixel difference a refit into a format's smaller model may introduce
        (:mod:`.lens_refit`).
    """

    cameras: tuple[Posed, ...]
    out_path: Path
    result: CalibrationResult | None = None
    max_refit_px: float = DEFAULT_MAX_REFIT_PX


@dataclass(frozen=True)
class ExportResult(Sequence[Path]):
    """The files an export wrote, and the refits it made to write them.

    It is the sequence of the files written (``[path] = export_camera(...)`` works), so
    callers that only want the files need nothing else.

    Attributes
    ----------
    files : tuple of Path
        Each written atomically, in order (two for a ROS pair, one otherwise).
    refits : tuple of LensRefit
        One for each camera whose lens the format could not hold and was refit into the
        format's model (Kalibr's ``radtan``; ROS's ``rational_polynomial`` and COLMAP's
        ``FULL_OPENCV`` for a 12-term camera); empty when every camera was written exactly.
    """

    files: tuple[Path, ...]
    refits: tuple[LensRefit, ...] = ()

    @overload
    def __getitem__(self, index: int) -> Path: ...

    @overload
    def __getitem__(self, index: slice) -> tuple[Path, ...]: ...

    def __getitem__(self, index: int | slice) -> Path | tuple[Path, ...]:
        return self.files[index]

    def __len__(self) -> int:
        return len(self.files)
