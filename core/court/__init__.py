"""The tennis court: the ITF line model and keypoints (``model``), and posing cameras in
the court frame (``registration``)."""
