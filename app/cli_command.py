"""``courtside gui``: the desktop application's command, registered with the command line
through the ``courtside.commands`` entry-point group (``core`` never imports ``app``).

This module imports no Qt, so that ``courtside --help`` stays quick; the application is
imported when the command runs.
"""

from __future__ import annotations

import argparse

from courtside.core.errors import CourtsideError


def cli_gui(args: argparse.Namespace) -> int:
    """Run the desktop application on ``args.session`` (None: the demo)."""
    try:
        from .main import main as gui_main
    except ImportError as exc:
        raise CourtsideError(f"the desktop application cannot start: {exc}; run "
                             "`make demo` to install what it needs") from None
    return gui_main(args.session)


def add_parser(sub) -> None:
    q = sub.add_parser("gui", help="the desktop application (no argument: the demo session)")
    q.add_argument("session", nargs="?", metavar="SESSION",
                   help="a session file, or a folder of calibration images to open")
    q.set_defaults(func=cli_gui)
