"""The application's resources, shipped as package data: the icon, the Qt style sheet, the
freedesktop ``.desktop`` entry, the demo manifest and the palette that the widgets and the
HTML report share.

:func:`read_json` reads one of them; it is here, in the one package that both ``core`` and
``widgets`` may import, so that the palette is read by one function.
"""

from __future__ import annotations

import json
from importlib import resources


def read_json(name: str) -> dict:
    """The JSON resource ``name`` (``"palette.json"``, ``"demo.json"``), parsed.

    Parameters
    ----------
    name : str

    Returns
    -------
    dict
    """
    return json.loads(resources.files(__name__).joinpath(name).read_text(encoding="utf-8"))
