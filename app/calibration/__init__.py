"""The Calibration workspace: a wizard from the board to the exported calibration."""
