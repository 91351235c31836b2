"""The demo report's page and how it is written: the HTML around the sections, and the
files put into the output folder all at once, or not at all."""

from __future__ import annotations

import contextlib
import html
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from ..errors import CourtsideError

# --- the report page -----------------------------------------------------------------------------
_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2em auto;
       max-width: 1100px; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.7em; margin-bottom: 0.2em; }
h2 { margin-top: 2.2em; border-bottom: 2px solid #ccd; }
h3 { margin-top: 1.4em; }
table { border-collapse: collapse; margin: 0.6em 0 1em; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.35em 0.6em; vertical-align: top; text-align: left; }
th { background: #f0f3f7; }
td.num { font-family: ui-monospace, Consolas, monospace; white-space: nowrap; }
.err { font-size: 0.85em; color: #555; } .best { font-weight: bold; color: #1a6e1a; }
.outside { color: #c00000; } .diff { background: #fff2a8; }
.ok { color: #1a6e1a; font-weight: bold; } .bad { color: #c00000; font-weight: bold; }
.box { background: #f6f8fa; border: 1px solid #dde3ea; padding: 0.6em 1em; border-radius: 6px; }
figure { margin: 1.2em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { color: #555; font-size: 0.92em; } .small { color: #666; font-size: 0.88em; }
"""


def report_page(summary: dict, sections: list[str]) -> str:
    """The whole ``report.html``: an overview table, the sections, the files."""
    reg, rally, bea = summary["registration"], summary["rally"], summary["beacons"]
    refined = summary["methods"]["refined"]
    cams = list(reg["camera_error_mm"])
    tmb = bea["table"]["tmb-dv-hop"]["25"]["mean_error_r"]
    dv = bea["table"]["dv-hop"]["25"]["mean_error_r"]
    side = "outside" if rally["true_margin_mm"] < 0 else "inside"
    overview = [
        ("1. Stereo calibration", "calibration",
         f"refined left camera fx error {refined['left']['error_vs_truth']['fx']:+.3f} px; "
         f"baseline {1000 * refined['stereo']['baseline_m']:.1f} mm "
         f"(true {1000 * summary['ground_truth']['stereo']['baseline_m']:.1f} mm); bumped "
         f"pair found: {'yes' if summary['rig_check']['refined']['bumped_found'] else 'no'}"),
        ("2. Court registration", "registration",
         f"{reg['rms_px']:.2f} px RMS over {len(reg['keypoints'])} keypoints per camera; "
         "camera positions off by "
         + " and ".join(f"{reg['camera_error_mm'][c]:.1f} mm" for c in cams)),
        ("3. Disputed bounce", "rally",
         f"bounce {abs(rally['true_margin_mm']):.1f} mm {side} the "
         f"{rally['line'].replace('_', ' ')}; called {rally['call']} by "
         f"{rally['margin_mm']:+.1f} mm ± {rally['sigma_mm']:.1f} mm"
         + (", too close to call" if rally["too_close"] else "")
         + f"; the call is {'right' if rally['call'] == rally['true_call'] else 'WRONG'}"),
        ("4. Beacon localization", "beacons",
         f"at R = 25 m, TMB-DV-Hop {tmb:.3f} R against DV-Hop {dv:.3f} R"),
    ]
    rows = "".join(f'<tr><td><a href="#{a}">{html.escape(t)}</a></td><td>{html.escape(s)}</td>'
                   "</tr>" for t, a, s in overview)
    files = "".join(f'<li><a href="{html.escape(f)}">{html.escape(f)}</a></li>'
                    for f in summary["files"])
    t = summary["timings_s"]
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>courtside demo: calibration, court registration, a disputed bounce, beacons</title>
<style>{_CSS}</style></head><body>
<h1>courtside demo: the whole pipeline on rendered data</h1>
<p class="small">courtside {html.escape(summary["courtside_version"])}. All data are rendered
with known ground truth; every number below can be checked against it, and
<a href="summary.json">summary.json</a> holds them all.</p>
<table><tr><th>section</th><th>in one line</th></tr>{rows}</table>
{"".join(sections)}
<h2 id="files">Files</h2><ul>{files}</ul>
<p class="small">Timings: {html.escape(", ".join(f"{k} {v:.1f} s" for k, v in t.items()))}.</p>
</body></html>
"""


def publish(out_dir: Path, write: Callable[[Path], list[str]]) -> Path:
    """Write the report into a temporary folder beside ``out_dir``, then move it in.

    ``write(folder)`` writes every file into ``folder`` and returns their names, the one
    that marks a complete report (``report.html``) last. A new ``out_dir`` appears in one
    rename; into an existing one the files are renamed one by one, that last file last.
    On any failure nothing of this run is left in ``out_dir`` or beside it.

    Returns
    -------
    Path
        ``out_dir / <the last name>``.
    """
    out_dir = Path(out_dir)
    parent = out_dir.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".tmp", dir=parent))
    except OSError as exc:
        raise CourtsideError(f"cannot write the demo report into {parent}: "
                             f"{exc.strerror or exc}; check that the folder is writable"
                             ) from exc
    try:
        names = write(tmp)
        if not out_dir.exists():
            os.replace(tmp, out_dir)
        else:
            for name in names:
                os.replace(tmp / name, out_dir / name)
    except OSError as exc:
        raise CourtsideError(f"cannot write the demo report into {out_dir}: "
                             f"{exc.strerror or exc}; check the free space and permissions"
                             ) from exc
    finally:
        with contextlib.suppress(OSError):
            shutil.rmtree(tmp, ignore_errors=True)
    return out_dir / names[-1]


__all__ = ["publish", "report_page"]
