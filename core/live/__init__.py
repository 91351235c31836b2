"""Live line calling: two cameras' frames as they arrive, each bounce called within a
fraction of a second, everything recorded for challenges.

- ``quick_bounce``: the fast placement of a bounce for the provisional call.
- ``caller``: pairing, association and the provisional and final calls (pure, no threads).
- ``sources``: cameras, video files and frame folders, paced like a camera.
- ``recording``: the footage and its timestamps, in a ring of segments.
- ``session``: one detector process per camera and one caller process, kept alive for the
  match, with only candidates and calls between them.
"""
