"""``courtside export``: a rig or camera in another tool's format."""

from __future__ import annotations

import json
from pathlib import Path

from ..io.camera_file import load_camera
from ..io.exports import DEFAULT_MAX_REFIT_PX, EXPORT_FORMATS, export_camera, export_rig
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
        written = export_camera(load_camera(src), args.to, args.out,
                                max_refit_px=args.max_refit_px)
    else:
        written = export_rig(load_rig(src), args.to, args.out, max_refit_px=args.max_refit_px)
    for refit in written.refits:
        print(f"{args.to}: {refit.summary()}")
    for p in written:
        print(f"wrote {p}")
    return 0


def add_parser(sub) -> None:
    q = sub.add_parser("export", help="export a rig or camera to another tool's format")
    q.add_argument("source", metavar="RIG.json", help="a courtside.rig/1 or camera/1 file")
    q.add_argument("--to", required=True, choices=EXPORT_FORMATS)
    q.add_argument("--out", required=True, metavar="PATH")
    q.add_argument("--max-refit-px", type=float, default=DEFAULT_MAX_REFIT_PX, metavar="PX",
                   help="the largest pixel difference allowed where a format lacks a "
                        "camera's lens model and it is refit over the whole image (kalibr's "
                        "radtan has no k3 and no rational terms; ros and colmap have no thin "
                        "prism); a camera beyond it is refused "
                        f"(default {DEFAULT_MAX_REFIT_PX})")
    q.set_defaults(func=cmd_export)
