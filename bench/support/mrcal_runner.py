"""mrcal as the calibration benchmarks' reference: ``mrcal-calibrate-cameras`` on given corners.

mrcal (D. Kogan) is Debian's ``mrcal`` and ``python3-mrcal``, for the system Python; the
benchmarks run in the project's virtual environment, so mrcal runs as its own command on a
corners cache (mrcal's ``vnl`` format: ``filename x y level`` per corner, row by row), with
its board-warp fit on (its default). Where it is not installed, :func:`available` is False
and the benchmarks say so.
"""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

TOOL = "mrcal-calibrate-cameras"
_WARP = re.compile(r"calobject_warp\s*=\s*\[\s*([-+0-9.eE]+)[\s,]+([-+0-9.eE]+)\s*\]")


def available() -> bool:
    return shutil.which(TOOL) is not None


def calibrate(corners: list[np.ndarray], cols: int, rows: int, square_m: float,
              image_size: tuple[int, int], focal_px: float, lensmodel: str = "LENSMODEL_OPENCV5",
              warp: bool = True, timeout_s: float = 600.0) -> dict | None:
    """Calibrate one camera with mrcal on ``corners`` (per view, shape (cols * rows, 2), in
    the board's row-by-row order).

    Returns
    -------
    dict or None
        ``{"fx", "fy", "cx", "cy", "dist": [...], "warp_m": [wx, wy] or None, "rms_px"}``;
        None when mrcal fails.
    """
    with tempfile.TemporaryDirectory(prefix="mrcal-") as tmp:
        d = Path(tmp)
        lines = ["# filename x y level"]
        for k, c in enumerate(corners):
            for x, y in np.asarray(c, float):
                lines.append(f"view{k:03d}.png {x:.6f} {y:.6f} 0")
        (d / "corners.vnl").write_text("\n".join(lines) + "\n")
        cmd = [TOOL, "--corners-cache", str(d / "corners.vnl"), "--lensmodel", lensmodel,
               "--focal", f"{focal_px:.3f}", "--object-spacing", f"{square_m:.9g}",
               "--object-width-n", str(cols), "--object-height-n", str(rows),
               "--imagersize", str(image_size[0]), str(image_size[1]),
               "--outdir", str(d)]
        if not warp:
            cmd.append("--skip-calobject-warp-solve")
        cmd.append("view*.png")
        try:
            run = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s,
                                 check=False)
        except subprocess.TimeoutExpired:
            return None
        model = d / "camera-0.cameramodel"
        if run.returncode != 0 or not model.exists():
            return None
        text = "\n".join(line for line in model.read_text().splitlines()
                         if not line.lstrip().startswith("#"))
        doc = ast.literal_eval(text.strip())
        intr = [float(v) for v in doc["intrinsics"]]
        m = _WARP.search(run.stdout + run.stderr)
        rms = re.search(r"RMS reprojection error:\s*([0-9.eE+-]+)", run.stdout)
        return {"fx": intr[0], "fy": intr[1], "cx": intr[2], "cy": intr[3], "dist": intr[4:],
                "warp_m": [float(m.group(1)), float(m.group(2))] if m else None,
                "rms_px": float(rms.group(1)) if rms else float("nan")}
