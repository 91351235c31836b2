"""``courtside export``: a rig or camera in another tool's format."""

from __future__ import annotations

import json
from pathlib import Path

from ..io.camera_file import load_camera
from ..io.exports import export_camera, export_rig
from ..io.rig_file import load_rig


def cmd_export(args) -> int:
    src = Path(args.source)
    kind = None
    try:
        with open(src, encoding="utf-8") as fh:
            kind = json.load(fh).get("format")
    except (OSError, ValueError, AttributeError):
        kind = None  # load_rig below reports what is wrong with the file
    if kind == "courtside.camera/1":
        written = export_camera(load_camera(src), args.to, args.out)
    else:
        written = export_rig(load_rig(src), args.to, args.out)
    for p in written:
        print(f"wrote {p}")
    return 0


def add_parser(sub) -> None:
    q = sub.add_parser("export", help="export a rig or camera to another tool's format")
    q.add_argument("source", metavar="RIG.json", help="a courtside.rig/1 or camera/1 file")
    q.add_argument("--to", required=True, choices=("opencv", "ros", "kalibr", "colmap"))
    q.add_argument("--out", required=True, metavar="PATH")
    q.set_defaults(func=cmd_export)
