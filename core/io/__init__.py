"""Reading and writing calibration files: courtside's own JSON formats and the exports.

- :mod:`.atomic`: atomic writes (temporary file, ``fsync``, rename), for every file written.
- :mod:`.json_files`: the ``"format": "courtside.<kind>/1"`` check and checked fields.
- :mod:`.camera_file`: ``courtside.camera/1``, one calibrated camera.
- :mod:`.rig_file`: ``courtside.rig/1``, posed cameras and the stereo report.
- :mod:`.exports`: OpenCV FileStorage, ROS ``camera_info``, Kalibr camchain and COLMAP
  ``cameras.txt``, written and read back.
- :mod:`.images`: calibration images from files or folders (imported from there, not here).
"""

from .atomic import atomic_output, write_bytes_atomic, write_text_atomic
from .camera_file import camera_to_dict, load_camera, save_camera
from .exports import (
    EXPORT_FORMATS,
    export_camera,
    export_rig,
    import_colmap_cameras,
    import_kalibr_yaml,
    import_opencv_yaml,
    import_ros_yaml,
)
from .json_files import read_json, write_json
from .rig_file import load_rig, rig_to_dict, save_rig

__all__ = [
    "EXPORT_FORMATS",
    "atomic_output",
    "camera_to_dict",
    "export_camera",
    "export_rig",
    "import_colmap_cameras",
    "import_kalibr_yaml",
    "import_opencv_yaml",
    "import_ros_yaml",
    "load_camera",
    "load_rig",
    "read_json",
    "rig_to_dict",
    "save_camera",
    "save_rig",
    "write_bytes_atomic",
    "write_json",
    "write_text_atomic",
]
