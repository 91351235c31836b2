"""The tennis court and posing cameras on it.

- ``model``: the ITF lines and keypoints, and the line-call margin.
- ``clicked_pose``: a camera's pose from clicked keypoints, and the click test.
- ``line_pixels``, ``line_support``, ``court_finder``: finding the court in an image with no
  clicks (Farin et al. 2004).
- ``line_edges``, ``edge_measurement``, ``line_profile``, ``line_problem``, ``line_fit``:
  refining a pose on the painted lines, and measuring their widths.
- ``rig_fusion``: pose changes in sigmas, and the fusion with a stereo calibration.
- ``installation``: registering every camera of an installation.
- ``registration``: a calibrated stereo rig posed on clicked keypoints alone.
"""
