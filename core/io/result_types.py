"""The result types a session file may hold, each under a stable type tag.

A stored result names its type by a tag such as ``"calibration-result/1"``, never by the
Python module that defines it, so modules can move without breaking saved files. Only the
types registered here can be built from a file (:mod:`courtside.core.io.codec`).

``LEGACY_TAGS`` maps the ``module:qualname`` names that courtside 0.1 wrote before the
``courtside`` namespace (``"core.calibration.result:CalibrationResult"``) onto today's tags,
so those files open exactly, computed results included. A tag's ``/1`` is the version of
that type's fields: a type whose fields change gets a new tag and keeps a reader for the old.
"""

from __future__ import annotations

from ..beacons.experiments import TrialOutcome
from ..beacons.spec import RunSpec
from ..board.detection import Detection
from ..board.spec import BoardSpec
from ..calibration.board_warp import BoardWarp
from ..calibration.residual_structure import ModelCheck, ResidualField
from ..calibration.result import CalibrationResult, Intrinsics3Sigma, ViewReport
from ..calibration.split_halves import SplitHalvesReport
from ..calibration.stereo import PairConsistency, StereoCalibration
from ..geometry.camera import CameraModel
from ..geometry.rig import (
    CameraRegistration,
    FlaggedPair,
    LineWidth,
    PosedCamera,
    RegistrationReport,
    Rig,
    StereoReport,
)
from ..tracking.line_call import LineCall
from ..tracking.pipeline import BounceCall, Gap, SyncEstimate, Track, TrackPoint

#: tag -> (type, the ``module:qualname`` that courtside 0.1 wrote for it; "" for types added
#: since)
_REGISTRY: dict[str, tuple[type, str]] = {
    "board-spec/1": (BoardSpec, "core.board_spec:BoardSpec"),
    "corner-detection/1": (Detection, "core.board:Detection"),
    "camera-model/1": (CameraModel, "core.camera:CameraModel"),
    "intrinsics-3sigma/1": (Intrinsics3Sigma, "core.calibration.result:Intrinsics3Sigma"),
    "view-report/1": (ViewReport, "core.calibration.result:ViewReport"),
    "calibration-result/1": (CalibrationResult, "core.calibration.result:CalibrationResult"),
    "board-warp/1": (BoardWarp, ""),
    "residual-field/1": (ResidualField, ""),
    "model-check/1": (ModelCheck, ""),
    "split-halves-report/1": (SplitHalvesReport,
                              "core.calibration.split_halves:SplitHalvesReport"),
    "pair-consistency/1": (PairConsistency, "core.calibration.stereo:PairConsistency"),
    "stereo-calibration/1": (StereoCalibration, "core.calibration.stereo:StereoCalibration"),
    "posed-camera/1": (PosedCamera, "core.rig:PosedCamera"),
    "flagged-pair/1": (FlaggedPair, "core.rig:FlaggedPair"),
    "stereo-report/1": (StereoReport, "core.rig:StereoReport"),
    "rig/1": (Rig, "core.rig:Rig"),
    "line-width/1": (LineWidth, ""),
    "camera-registration/1": (CameraRegistration, ""),
    "registration-report/1": (RegistrationReport, ""),
    "line-call/1": (LineCall, "core.tracking.line_call:LineCall"),
    "track-point/1": (TrackPoint, "core.tracking.pipeline:TrackPoint"),
    "bounce-call/1": (BounceCall, "core.tracking.pipeline:BounceCall"),
    "track-gap/1": (Gap, "core.tracking.pipeline:Gap"),
    "track/1": (Track, "core.tracking.pipeline:Track"),
    "track-sync/1": (SyncEstimate, ""),
    "beacon-run-spec/1": (RunSpec, "core.beacons.spec:RunSpec"),
    "beacon-trial/1": (TrialOutcome, "core.beacons.experiments:TrialOutcome"),
}

#: tag -> type: the only types a file can build.
RESULT_TYPES: dict[str, type] = {tag: cls for tag, (cls, _) in _REGISTRY.items()}
#: type -> tag, for writing.
TAG_OF: dict[type, str] = {cls: tag for tag, cls in RESULT_TYPES.items()}
#: ``module:qualname`` written by courtside 0.1 -> tag.
LEGACY_TAGS: dict[str, str] = {legacy: tag for tag, (_, legacy) in _REGISTRY.items() if legacy}
