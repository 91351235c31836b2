"""Safe access to files, below every other package: atomic writes (``atomic``), strict JSON
with the ``"format": "courtside.<kind>/1"`` check (``json_files``), and images read with
their damage checked (``images``). The file formats themselves are in ``io``."""
