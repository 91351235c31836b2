"""Calibration in other tools' formats, each with that ecosystem's own field names.

========  =========================================  ==========================================
format    file                                       holds
========  =========================================  ==========================================
opencv    FileStorage YAML (``cv2.FileStorage``)     one camera: ``image_width``,
                                                     ``image_height``, ``camera_matrix``,
                                                     ``distortion_coefficients``; a pair:
                                                     ``M1 D1 M2 D2 R T E F``, the rectification
                                                     ``R1 R2 P1 P2 Q`` and ``image_width_1``,
                                                     ``image_height_1``, ``image_width_2``,
                                                     ``image_height_2``
ros       ``camera_info`` YAML, one file a camera    for a pair, the rectification and
                                                     projection matrices of
                                                     ``cv2.stereoRectify``
kalibr    camchain YAML                              ``cam0``, ``cam1`` ...: ``pinhole`` with
                                                     its distortion; ``T_cn_cnm1`` for cam1 on
colmap    ``cameras.txt``                            one line a camera (no poses)
========  =========================================  ==========================================

Each lens model becomes:

================  ============  =====================  ===============  ================
lens model        opencv        ros                    kalibr           colmap
================  ============  =====================  ===============  ================
pinhole-opencv5   5 terms       plumb_bob              radtan (k3       OPENCV, or
                                                       refit)           FULL_OPENCV (k3)
pinhole-opencv8   8 terms       rational_polynomial    radtan (refit)   FULL_OPENCV
pinhole-opencv12  12 terms      rational_polynomial    radtan (refit)   FULL_OPENCV
                                (refit)                                 (refit)
fisheye-kb4       4 terms,      equidistant            equidistant      OPENCV_FISHEYE
                  ``fisheye``
================  ============  =====================  ===============  ================

"Refit" is done only where the camera has a non-zero term the format's model lacks
(:mod:`.lens_refit`): the model is fitted again over the camera's whole image, the largest
pixel difference it introduces reported in :attr:`ExportResult.refits` and as a comment in
the file, and the export refused when that exceeds ``max_refit_px`` (0.05 px by default).

One module a format (:mod:`.opencv`, :mod:`.ros`, :mod:`.kalibr`, :mod:`.colmap`), each with
its writer and its reader; :mod:`.formats` holds the entry points :func:`export_rig` and
:func:`export_camera`, which hand each writer an :class:`ExportRequest` and return its
:class:`ExportResult`.

Where files go (:mod:`.destination`): ``out_path`` with an extension is the file written
(for ``ros`` and a rig, the stem: ``calib.yaml`` gives ``calib_left.yaml`` and
``calib_right.yaml``). ``out_path`` without an extension, or an existing folder, is a folder
(created if missing) that receives ``camera.yaml`` / ``stereo.yaml`` (opencv),
``<camera name>.yaml`` (ros), ``camchain.yaml`` (kalibr) or ``cameras.txt`` (colmap).

Stereo extrinsics are the pose of the second camera from the first (``R``, ``T`` with
``x_2 = R x_1 + T``), whatever the rig's world frame; importing a stereo file gives a rig in
the frame of its first camera. Neither Kalibr nor COLMAP has skew, nor ROS for a fisheye
(``cv2.fisheye`` reads none from K): such cameras are refused rather than exported wrong.
COLMAP puts the centre of the top-left pixel at (0.5, 0.5) where OpenCV and courtside put it
at (0, 0): its principal point is shifted by half a pixel on the way out and back on the
way in.
"""

from .colmap import import_colmap_cameras
from .formats import EXPORT_FORMATS, export_camera, export_rig
from .kalibr import import_kalibr_yaml, refit_radtan
from .lens_refit import DEFAULT_MAX_REFIT_PX, FormatLens, LensRefit, refit_lens
from .opencv import import_opencv_yaml
from .request import ExportRequest, ExportResult
from .ros import import_ros_yaml

RadtanRefit = LensRefit  # the name courtside.core.io has exported since the k3 refit

__all__ = [
    "DEFAULT_MAX_REFIT_PX",
    "EXPORT_FORMATS",
    "ExportRequest",
    "ExportResult",
    "FormatLens",
    "LensRefit",
    "RadtanRefit",
    "export_camera",
    "export_rig",
    "import_colmap_cameras",
    "import_kalibr_yaml",
    "import_opencv_yaml",
    "import_ros_yaml",
    "refit_lens",
    "refit_radtan",
]
