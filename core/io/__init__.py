"""courtside's file formats and the exports to other tools (the safe file primitives they
are written with are in :mod:`courtside.core.files`).

- :mod:`.camera_file`: ``courtside.camera/1``, one calibrated camera.
- :mod:`.rig_file`: ``courtside.rig/1``, posed cameras and the stereo report.
- :mod:`.exports`: OpenCV FileStorage, ROS ``camera_info``, Kalibr camchain and COLMAP
  ``cameras.txt``, written and read back, one module a format.
- :mod:`.track_file`: ``courtside.track/1``, a tracked rally and its calls.
- :mod:`.codec` and :mod:`.result_types`: computed results as JSON, under stable type tags,
  for session files.
"""

from .camera_file import camera_to_dict, load_camera, save_camera
from .exports import (
    DEFAULT_MAX_REFIT_PX,
    EXPORT_FORMATS,
    ExportResult,
    RadtanRefit,
    export_camera,
    export_rig,
    import_colmap_cameras,
    import_kalibr_yaml,
    import_opencv_yaml,
    import_ros_yaml,
)
from .rig_file import load_rig, rig_to_dict, save_rig

__all__ = [
    "DEFAULT_MAX_REFIT_PX",
    "EXPORT_FORMATS",
    "ExportResult",
    "RadtanRefit",
    "camera_to_dict",
    "export_camera",
    "export_rig",
    "import_colmap_cameras",
    "import_kalibr_yaml",
    "import_opencv_yaml",
    "import_ros_yaml",
    "load_camera",
    "load_rig",
    "rig_to_dict",
    "save_camera",
    "save_rig",
]
