"""The calibration target: the checkerboard's specification (``spec``) and the detection
of its inner corners in images (``detection``)."""
