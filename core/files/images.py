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


_PNG = b"\x89PNG\r\n\x1a\n"
_PNG_END = b"IEND\xaeB`\x82"
_JPEG_SOF = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}
_TAIL = 1 << 16   # where a complete file's end marker must be (some writers pad after it)


def _jpeg_size(data: bytes) -> tuple[int, int] | None:
    """Width and height from the first start-of-frame segment, or None when none is found."""
    i = 2
    while i + 9 <= len(data):
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker == 0xFF:                 # fill byte
            i += 1
            continue
        if marker in (0x01, *range(0xD0, 0xD8)):  # markers without a length
            i += 2
            continue
        length = int.from_bytes(data[i + 2:i + 4], "big")
        if marker in _JPEG_SOF:
            return (int.from_bytes(data[i + 7:i + 9], "big"),
                    int.from_bytes(data[i + 5:i + 7], "big"))
        if marker == 0xDA or length < 2:   # scan data before any frame header
            return None
        i += 2 + length
    return None


def header_size(data: bytes) -> tuple[int, int] | None:
    """The ``(width, height)`` a PNG, JPEG or BMP header states, read without decoding.

    Returns None for other formats (OpenCV then applies its own pixel limit).
    """
    if data.startswith(_PNG) and data[12:16] == b"IHDR" and len(data) >= 24:
        return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    if data.startswith(b"\xff\xd8"):
        return _jpeg_size(data)
    if data.startswith(b"BM") and len(data) >= 26:
        w = int.from_bytes(data[18:22], "little", signed=True)
        h = int.from_bytes(data[22:26], "little", signed=True)
        return abs(w), abs(h)
    return None


def decode_image(path: str | Path, flags: int = cv2.IMREAD_COLOR) -> np.ndarray:
    """Read and decode one image file, refusing damaged ones with a clear message.

    The header is checked before anything is decoded: a file that claims more than
    ``MAX_PIXELS`` pixels (or zero) is refused without allocating them. A PNG without its
    ``IEND`` chunk or a JPEG without its end-of-image marker is refused as truncated, even
    where the decoder would fill the missing rows with grey.

    Parameters
    ----------
    path : str or Path
    flags : int
        ``cv2.IMREAD_COLOR`` (BGR, shape (H, W, 3)) or ``cv2.IMREAD_GRAYSCALE`` (H, W).

    Returns
    -------
    ndarray of uint8

    Raises
    ------
    ImageError
        The file is missing, empty, truncated, too large, or not an image.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ImageError(f"cannot read {p}: {exc.strerror or exc}; check the path and its "
                         "permissions") from None
    if not raw:
        raise ImageError(f"{p} is empty (0 bytes); re-copy or re-capture it")
    size = header_size(raw)
    if size is not None:
        w, h = size
        if w <= 0 or h <= 0:
            raise ImageError(f"{p}: its header states a size of {w}x{h}; the file is "
                             "corrupt: re-copy or re-capture it")
        if w * h > MAX_PIXELS:
            raise ImageError(f"{p}: its header states {w}x{h} pixels, more than courtside "
                             f"reads ({MAX_PIXELS:,}); the file is corrupt or not a camera "
                             "image: re-copy it, or scale it down")
    if raw.startswith(_PNG) and _PNG_END not in raw[-_TAIL:]:
        raise ImageError(f"{p} is a truncated PNG (its end chunk is missing); re-copy or "
                         "re-capture it")
    if raw.startswith(b"\xff\xd8") and b"\xff\xd9" not in raw[-_TAIL:]:
        raise ImageError(f"{p} is a truncated JPEG (its end-of-image marker is missing); "
                         "re-copy or re-capture it")
    try:
        img = cv2.imdecode(np.frombuffer(raw, dtype=np.uint8), flags)
    except cv2.error as exc:  # OpenCV's own limits (CV_IO_MAX_IMAGE_PIXELS ...)
        reason = " ".join(str(exc).split()).split("error: ", 1)[-1]
        raise ImageError(f"{p} cannot be decoded ({reason}); the file is corrupt or too "
                         "large: re-copy or re-capture it") from None
    if img is None or img.size == 0:
        raise ImageError(f"{p} is not a readable image (corrupt, truncated or of an "
                         "unsupported format); re-copy or re-capture it")
    if img.shape[0] * img.shape[1] > MAX_PIXELS:
        raise ImageError(f"{p} is {img.shape[1]}x{img.shape[0]}, too large to work with; "
                         "scale it down")
    return img


def read_gray(path: str | Path) -> np.ndarray:
    """Read one image as 8-bit grayscale, shape (H, W).

    Raises
    ------
    ImageError
        When the file is missing, empty, truncated, too large or not an image (see
        :func:`decode_image`).
    """
    return decode_image(path, cv2.IMREAD_GRAYSCALE)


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
