"""The ``courtside`` command line. Bad input prints one line to stderr and exits 2.

Each command is a module of this package with an ``add_parser(subparsers)`` function. The
desktop application's ``gui`` command is not known here: it is registered by the
application through the ``courtside.commands`` entry-point group, so that ``core`` never
imports the application.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from importlib.metadata import entry_points

from .. import __version__
from ..errors import CourtsideError
from . import beacons, calibrate, demo, export, live, register_court, stereo_calibrate, track

COMMANDS = (calibrate, stereo_calibrate, export, register_court, demo, track, live, beacons)
ENTRY_POINT_GROUP = "courtside.commands"

DESCRIPTION = """\
courtside: electronic line calling for tennis on binocular stereo vision.

Calibrate each courtside camera and the stereo pair from checkerboard photos (every value
with its 3-sigma uncertainty, a default and a refined solution), register the cameras to
the court, track the ball in two videos and call each bounce IN or OUT with its margin and
uncertainty, export calibrations to OpenCV, ROS, Kalibr and COLMAP, and compare range-free
sensor-network localization (the DV-Hop family). `courtside gui` opens the desktop
application; `courtside demo` runs the whole pipeline on built-in data.
"""


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="courtside", description=DESCRIPTION,
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="`courtside COMMAND --help` describes each command.")
    p.add_argument("--version", action="version", version=f"courtside {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(sub)
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        ep.load()(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CourtsideError as exc:
        sys.stderr.write(f"\ncourtside: error: {exc}\n" if sys.stderr.isatty()
                         else f"courtside: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("courtside: interrupted; nothing was written\n")
        return 130


if __name__ == "__main__":
    sys.exit(main())
