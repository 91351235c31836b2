"""Camera and stereo calibration: Zhang's closed form, LM refinement, model selection,
control-point refinement, stereo and rig consistency."""
