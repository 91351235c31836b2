"""Where the application keeps what is the user's: the data folder (autosaves, the log) and
the settings (window size, splitters, recent files), one set per user.

``COURTSIDE_DATA_DIR`` moves both: the data go to that folder and the settings to
``courtside/courtside.ini`` in it (the tests point it at a temporary folder, so they never
touch the user's own settings).
"""

from __future__ import annotations

import os
from pathlib import Path

from PySide6.QtCore import QSettings

ORGANIZATION = "courtside"
APPLICATION = "courtside"
DATA_DIR_ENV = "COURTSIDE_DATA_DIR"


def data_dir() -> Path:
    """The user's data folder (autosaves of unsaved sessions, the log file)."""
    env = os.environ.get(DATA_DIR_ENV)
    if env:
        return Path(env)
    from platformdirs import user_data_dir

    return Path(user_data_dir(APPLICATION, ORGANIZATION))


def user_settings() -> QSettings:
    """The user's settings: organization and application "courtside", in the platform's
    place, or in ``$COURTSIDE_DATA_DIR/courtside/courtside.ini`` when that is set."""
    env = os.environ.get(DATA_DIR_ENV)
    if not env:
        return QSettings(ORGANIZATION, APPLICATION)
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, env)
    return QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope, ORGANIZATION,
                     APPLICATION)
