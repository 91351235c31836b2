"""What every benchmark shares: its targets and their verdict, its figures file and its
one-line result.

A benchmark makes one :class:`Bench`, records the figures it measured
(:meth:`Bench.figure`) and checks each of its targets (:meth:`Bench.target`), then ends
with ``return bench.finish()``. ``finish`` writes ``bench-out/NAME.json`` (NAME is the
script's stem, ``NAME-VARIANT.json`` for a partial run; written atomically), prints the final
line

    RESULT NAME: key=figure unit (target <= limit) PASS; ... => PASS

and returns the exit code: 0 when every target measured was met, 1 when one was missed or
could not be measured (a NaN, no value). A target left out on purpose (an option such as
``--skip-large``) is recorded as skipped, and neither passes nor fails.
"""

from __future__ import annotations

import argparse
import json
import math
import operator
import platform
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from courtside.core.files.atomic import write_text_atomic

OUT = Path(__file__).resolve().parents[2] / "bench-out"   # the project's bench-out/
FORMAT = "courtside.bench/1"
_OPS = {"<=": operator.le, ">=": operator.ge}


@dataclass(frozen=True)
class Target:
    """One target of a benchmark and the figure measured for it.

    Attributes
    ----------
    key : str
        Short name of the figure, as in the result line (``refined_s``).
    what : str
        What the figure is, in words.
    value : float or None
        The figure; None when it could not be measured, or was skipped.
    op : {"<=", ">="}
    limit : float
    unit : str
    status : {"PASS", "FAIL", "SKIP"}
    """

    key: str
    what: str
    value: float | None
    op: str
    limit: float
    unit: str
    status: str

    def line(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        head = (f"{self.key} not run" if self.status == "SKIP"
                else f"{self.key}={_fmt(self.value)}{unit}")
        return f"{head} (target {self.op} {_fmt(self.limit)}{unit}) {self.status}"


def _fmt(v: float | None) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "none"
    return f"{v:.4g}"


def _plain(value):
    """``value`` as JSON data: numpy scalars and arrays as numbers and lists, NaN and
    infinities as null."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


class Bench:
    """The figures and targets of one benchmark run.

    Parameters
    ----------
    script : str
        The benchmark's ``__file__``; its stem names the result and the figures file.
    options : argparse.Namespace, optional
        The command-line options, recorded in the figures file.
    variant : str, optional
        Names a partial run's figures file, ``NAME-VARIANT.json``, so that it does not
        overwrite a full run's.
    """

    def __init__(self, script: str, options: argparse.Namespace | None = None,
                 variant: str | None = None) -> None:
        self.name = Path(script).stem
        self.file_stem = f"{self.name}-{variant}" if variant else self.name
        self.options = dict(vars(options)) if options is not None else {}
        self.figures: dict[str, object] = {}
        self.targets: list[Target] = []
        self._t0 = time.perf_counter()

    def figure(self, key: str, value):
        """Record a figure without a target (a reference's, a ratio, a count); returns it."""
        self.figures[key] = value
        return value

    def target(self, key: str, what: str, value: float | None, op: str, limit: float,
               unit: str = "") -> bool:
        """Check a figure against its target and record both.

        Parameters
        ----------
        key : str
            Short name (no spaces) for the result line and the figures file.
        what : str
            What the figure is, in words.
        value : float or None
            The figure; None or NaN (not measured) misses the target.
        op : {"<=", ">="}
            The figure must be at most (``<=``) or at least (``>=``) the limit.
        limit : float
        unit : str

        Returns
        -------
        bool
            Whether the target was met.
        """
        if op not in _OPS:
            raise ValueError(f"target {key}: op must be one of {sorted(_OPS)}, not {op!r}")
        v = None if value is None else float(value)
        met = v is not None and math.isfinite(v) and bool(_OPS[op](v, limit))
        self.targets.append(Target(key, what, v, op, float(limit), unit,
                                   "PASS" if met else "FAIL"))
        return met

    def skip(self, key: str, what: str, op: str, limit: float, unit: str, why: str) -> None:
        """Record a target that this run leaves out on purpose (``why``: the option)."""
        self.targets.append(Target(key, f"{what} (not run: {why})", None, op, float(limit),
                                   unit, "SKIP"))

    @property
    def passed(self) -> bool:
        return all(t.status != "FAIL" for t in self.targets)

    def result_line(self) -> str:
        parts = "; ".join(t.line() for t in self.targets) or "no target"
        return f"RESULT {self.name}: {parts} => {'PASS' if self.passed else 'FAIL'}"

    def finish(self) -> int:
        """Write ``bench-out/NAME.json`` (or the variant's), print the targets and the
        result line.

        Returns
        -------
        int
            The exit code: 0 when no target was missed, else 1.
        """
        if not self.targets:
            raise RuntimeError(f"benchmark {self.name} checked no target")
        seconds = time.perf_counter() - self._t0
        doc = {"format": FORMAT, "bench": self.name, "passed": self.passed,
               "seconds": seconds, "options": self.options,
               "targets": [asdict(t) for t in self.targets], "figures": self.figures,
               "python": sys.version.split()[0], "machine": platform.machine()}
        path = write_text_atomic(OUT / f"{self.file_stem}.json",
                                 json.dumps(_plain(doc), indent=1, allow_nan=False) + "\n")
        print(f"\ntargets ({seconds:.0f} s; figures in {path.relative_to(OUT.parent)})")
        for t in self.targets:
            print(f"  {t.status}  {t.what}: {t.line()}")
        print(self.result_line(), flush=True)
        return 0 if self.passed else 1
