"""The built-in demo: a rendered scene with known truth, cached, run through every stage
(calibration, court registration, the rally and its review, a beacon comparison), and
written as one HTML report. Feature packages never import the demo."""
