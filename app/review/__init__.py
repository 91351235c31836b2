"""The stereo review workspace: player, epipolar tool, bounce review and 3D path."""
