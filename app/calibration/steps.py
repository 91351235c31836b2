"""The steps of the calibration wizard, in order, as the step list shows them."""

STEPS = ("1  Board", "2  Capture", "3  Corner review", "4  Calibrate", "5  Results",
         "6  Stereo", "7  Court", "8  Export")
