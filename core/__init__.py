"""courtside's headless engine: numpy arrays in, frozen dataclasses out, no Qt.

The packages, from the bottom up (a package imports only those above it in this list):

- ``errors``, ``progress``: the error classes users see; progress and cancel callbacks.
- ``files``: atomic writes, strict JSON with the format check, images read safely.
- ``geometry``: the camera model, rigs of posed cameras, rotations, epipolar curves,
  triangulation.
- ``board``: the checkerboard's specification and its corner detection.
- ``calibration``: Zhang's closed form, bundle adjustment with uncertainties, the default
  and refined pipelines, stereo calibration, rectification.
- ``capture``: live capture sources, coverage, guidance and auto-capture.
- ``court``: the ITF court model and registering cameras to it.
- ``tracking``: ball detection, stereo association, flight fits, bounces and line calls.
- ``live``: live line calling, two cameras' frames as they arrive, a process per camera.
- ``beacons``: sensor networks and the DV-Hop family of range-free localization.
- ``synth``: renderers with known ground truth (checkerboards, rallies), separate from the
  models that are fitted to what they render.
- ``io``: courtside's file formats, the exports to other tools, and the result codec.
- ``session_file``: the session file (``courtside.session/1``).
- ``review``: what the review workspace shows: frames, overlays, close-ups, health, exports.
- ``report``: the paper's tables as text, figures, and the HTML report page.
- ``demo``: the built-in demo, every stage on rendered data. No feature package imports it.
- ``cli``: the ``courtside`` command line, one module per command.
"""

__version__ = "0.1.0"
