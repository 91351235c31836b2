"""Cameras and the geometry between them: the pinhole + distortion model, rigs of posed
cameras, rotations and rigid transforms, epipolar curves and triangulation."""
