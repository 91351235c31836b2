"""``courtside demo``: the whole pipeline on the built-in demo data, headless."""

from __future__ import annotations

from pathlib import Path

from ..demo.run import run_demo
from .progress_bar import ProgressBar


def cmd_demo(args) -> int:
    bar = ProgressBar("demo")
    report = run_demo(Path(args.out), progress=bar)
    bar.close()
    print(f"report: {report}")
    return 0


def add_parser(sub) -> None:
    q = sub.add_parser("demo", help="the whole pipeline on the built-in demo data, headless")
    q.add_argument("--out", required=True, metavar="DIR")
    q.set_defaults(func=cmd_demo)
