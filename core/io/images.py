"""Reading calibration images: files or folders, checked for corruption and mixed sizes."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import cv2
import numpy as np

from ..errors import ImageError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm", ".webp")
MAX_PIXELS = 200_000_000


def expand_image_paths(items: Iterable[str | Path]) -> list[Path]:
    """Expand files and folders into a sorted list of image files.

    A folder contributes its image files (by suffix), sorted by name; a file is taken as
    given. Raises :class:`ImageError` for a missing path or when no image is found.
    """
    out: list[Path] = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            files = sorted(f for f in p.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
            if not files:
                raise ImageError(f"folder {p} holds no images ({', '.join(IMAGE_SUFFIXES)})")
            out.extend(files)
        elif p.is_file():
            out.append(p)
        else:
            raise ImageError(f"{p} does not exist; check the path")
    if not out:
        raise ImageError("no images given; pass image files or folders of images")
    return out


def read_gray(path: str | Path) -> np.ndarray:
    """Read one image as 8-bit grayscale, shape (H, W).

    Raises
    ------
    ImageError
        When the file is missing, empty, truncated or not an image.
    """
    p = Path(path)
    try:
        data = np.fromfile(p, dtype=np.uint8)
    except OSError as exc:
        raise ImageError(f"cannot read {p}: {exc.strerror or exc}") from None
    if data.size == 0:
        raise ImageError(f"{p} is empty (0 bytes); re-copy or re-capture it")
    img = cv2.imdecode(data, cv2.IMREAD_GRAYSCALE)
    if img is None or img.size == 0:
        raise ImageError(f"{p} is not a readable image (corrupt or unsupported format)")
    if img.size > MAX_PIXELS:
        raise ImageError(f"{p} is {img.shape[1]}x{img.shape[0]}, too large to calibrate with")
    return img


def read_images(paths: Sequence[str | Path]) -> list[np.ndarray]:
    """Read images that must all share one size.

    Raises
    ------
    ImageError
        When any image is unreadable, or the sizes differ (the message lists them).
    """
    images = [read_gray(p) for p in paths]
    check_same_size(images, [str(p) for p in paths])
    return images


def check_same_size(images: Sequence[np.ndarray], names: Sequence[str]) -> tuple[int, int]:
    """Return the common ``(width, height)`` or raise :class:`ImageError` naming the odd ones."""
    sizes = [(im.shape[1], im.shape[0]) for im in images]
    if not sizes:
        raise ImageError("no images given")
    first = sizes[0]
    odd = [f"{Path(n).name} ({w}x{h})" for n, (w, h) in zip(names, sizes, strict=True)
           if (w, h) != first]
    if odd:
        raise ImageError(
            f"images have mixed sizes: {Path(names[0]).name} is {first[0]}x{first[1]} but "
            f"{', '.join(odd[:5])}{' ...' if len(odd) > 5 else ''}; calibrate one camera at one "
            "resolution at a time"
        )
    return first
