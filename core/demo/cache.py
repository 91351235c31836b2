"""The demo's data, rendered once and cached in the user's cache folder: a cache entry is
complete or absent (built in a temporary folder beside it, then renamed into place)."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import platformdirs

from .. import synth
from ..errors import CourtsideError
from ..files.images import read_images
from ..files.reading import read_json
from ..progress import Cancelled, Progress, check, report
from .scene import CAMERAS, DemoScene

STALE_TEMP_S = 3600.0


def default_cache_dir() -> Path:
    """The user's cache folder for courtside (``platformdirs.user_cache_dir``)."""
    return Path(platformdirs.user_cache_dir("courtside"))


@contextlib.contextmanager
def build_lock(root: Path, name: str):
    """Hold ``root/.name.lock`` exclusively while one process builds a cache entry: a second
    courtside (another window, a test worker) that wants the same entry waits, then finds it
    built, instead of building it again beside the first. Where ``fcntl`` is missing (not a
    POSIX system) there is no lock, and two builders each build their own copy, as before.
    """
    try:
        import fcntl
    except ImportError:        # pragma: no cover - Windows
        yield
        return
    root.mkdir(parents=True, exist_ok=True)
    with open(root / f".{name}.lock", "a+b") as handle:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


def capture_complete(folder: Path) -> bool:
    try:
        doc = json.loads((folder / "ground_truth.json").read_text(encoding="utf-8"))
        names = [v["image"] for side in CAMERAS for v in doc[side]["views"]]
    except (OSError, ValueError, KeyError, TypeError):
        return False
    return all((folder / n).is_file() for n in names)


def remove_tree(folder: Path, root: Path) -> None:
    """Move a folder aside (one atomic rename) and delete it."""
    try:
        trash = Path(tempfile.mkdtemp(prefix=".demo-trash-", suffix=".tmp", dir=root))
    except OSError:
        return
    with contextlib.suppress(OSError):
        os.replace(folder, trash / folder.name)
    shutil.rmtree(trash, ignore_errors=True)


def remove_stale_temps(root: Path, prefix: str = ".demo-") -> None:
    """Delete temporary folders that interrupted runs left behind (older than an hour):
    those named ``<prefix>*.tmp`` in ``root``."""
    now = time.time()
    for p in root.glob(f"{prefix}*.tmp"):
        with contextlib.suppress(OSError):
            if now - p.stat().st_mtime > STALE_TEMP_S:
                shutil.rmtree(p, ignore_errors=True)


def demo_data(scene: DemoScene, cache_dir: Path | None = None, *, refresh: bool = False,
              progress: Progress | None = None,
              cancelled: Cancelled | None = None) -> tuple[Path, bool]:
    """The folder holding the scene's rendered images, rendering them if not cached.

    The images are written by :func:`courtside.core.synth.write_stereo_capture` into a temporary
    folder beside the cache entry and renamed into place, so an interrupted run never
    leaves a half-written cache. The rendering itself (a few seconds) cannot be
    interrupted; ``cancelled`` is checked before and after it.

    Parameters
    ----------
    scene : DemoScene
    cache_dir : Path, optional
        The cache root (default :func:`default_cache_dir`); the data go to
        ``demo-<scene.key>/`` in it.
    refresh : bool
        Render again even if the cache holds the data.

    Returns
    -------
    folder : Path
    cached : bool
        Whether the data were already in the cache.
    """
    root = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    final = root / f"demo-{scene.key}"
    if not refresh and capture_complete(final):
        return final, True
    check(cancelled)
    report(progress, 0.0, f"rendering the {scene.n_pairs} demo pairs (first run only)")
    stereo = synth.render_stereo_capture(
        scene.left, scene.right, scene.R_right_left, scene.t_right_left, scene.board,
        scene.n_pairs, seed=scene.seed, bumped_pairs=scene.bumped_pairs,
        bump_rotation_deg=scene.bump_rotation_deg)
    check(cancelled)
    try:
        root.mkdir(parents=True, exist_ok=True)
        remove_stale_temps(root)
        tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".tmp", dir=root))
    except OSError as exc:
        raise CourtsideError(f"cannot write the demo data into {root}: {exc.strerror or exc}; "
                             "check that the cache folder is writable") from exc
    try:
        synth.write_stereo_capture(stereo, tmp)
        (tmp / "parameters.json").write_text(json.dumps(scene.parameters(), indent=1))
        if final.exists():
            remove_tree(final, root)
        try:
            os.replace(tmp, final)
        except OSError:
            if not capture_complete(final):  # not another run's finished copy: a real error
                raise
    except OSError as exc:
        raise CourtsideError(f"cannot write the demo data into {final}: "
                             f"{exc.strerror or exc}; check the free space and permissions"
                             ) from exc
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    report(progress, 1.0, "demo pairs rendered and cached")
    return final, False


@dataclass(frozen=True)
class DemoCapture:
    """The demo's rendered pairs, read back from the cache, with their ground truth."""

    left_images: list[np.ndarray]
    right_images: list[np.ndarray]
    left_names: list[str]
    right_names: list[str]
    truth: dict  # the parsed ground_truth.json


def load_capture(folder: Path) -> DemoCapture:
    truth = read_json(folder / "ground_truth.json", "synthetic-stereo")
    names = {s: [v["image"] for v in truth[s]["views"]] for s in CAMERAS}
    return DemoCapture(read_images([folder / n for n in names["left"]]),
                    read_images([folder / n for n in names["right"]]),
                    names["left"], names["right"], truth)
