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
ros       ``camera_info`` YAML, one file a camera    ``plumb_bob``; for a pair, the
                                                     rectification and projection matrices of
                                                     ``cv2.stereoRectify``
kalibr    camchain YAML                              ``cam0``, ``cam1`` ...: ``pinhole`` /
                                                     ``radtan`` (k3 refit away); ``T_cn_cnm1``
                                                     for cam1 on
colmap    ``cameras.txt``                            one ``OPENCV`` line a camera, or
                                                     ``FULL_OPENCV`` with k3 (no poses)
========  =========================================  ==========================================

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
the frame of its first camera. Kalibr's ``radtan`` has no ``k3``: a camera with k3 is refit
into it over its whole image (:mod:`.radtan_refit`) and refused when that moves a pixel by
more than ``max_refit_px`` (0.05 px by default). Neither Kalibr nor COLMAP has skew: cameras
with skew are refused rather than exported wrong. COLMAP puts the centre of the top-left
pixel at (0.5, 0.5) where OpenCV and courtside put it at (0, 0): its principal point is
shifted by half a pixel on the way out and back on the way in.
"""

from .colmap import import_colmap_cameras
from .formats import EXPORT_FORMATS, export_camera, export_rig
from .kalibr import import_kalibr_yaml
from .opencv import import_opencv_yaml
from .radtan_refit import DEFAULT_MAX_REFIT_PX, RadtanRefit, refit_radtan
from .request import ExportRequest, ExportResult
from .ros import import_ros_yaml

__all__ = [
    "DEFAULT_MAX_REFIT_PX",
    "EXPORT_FORMATS",
    "ExportRequest",
    "ExportResult",
    "RadtanRefit",
    "export_camera",
    "export_rig",
    "import_colmap_cameras",
    "import_kalibr_yaml",
    "import_opencv_yaml",
    "import_ros_yaml",
    "refit_radtan",
]
