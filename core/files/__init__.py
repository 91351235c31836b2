"""Safe access to files, below every other package: atomic writes (``atomic``), files read
with their checks, strict JSON with the ``"format": "courtside.<kind>/1"`` check among them
(``reading``), JSON written as courtside writes it (``json_writing``), checked fields of a
parsed document (``fields``), and images read with their damage checked (``images``). The
file formats themselves are in ``io``."""
