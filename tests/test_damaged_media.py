"""Damaged images and videos are refused with a clear ImageError, never a cv2 crash, a
``None`` that travels on, or a grey image taken for a real one."""

from __future__ import annotations

import re
import struct
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest

from courtside.core.errors import CourtsideError, ImageError
from courtside.core.files.images import MAX_PIXELS, header_size, read_gray, read_images
from courtside.core.review.frames import FrameReader
from courtside.core.tracking.frames import FrameStream

SIZE = (160, 120)


def _picture() -> np.ndarray:
    rng = np.random.default_rng(7)
    return rng.integers(0, 256, (SIZE[1], SIZE[0], 3), dtype=np.uint8)


def _chunk(kind: bytes, data: bytes) -> bytes:
    return (struct.pack(">I", len(data)) + kind + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))


def huge_png(width: int, height: int) -> bytes:
    """A well-formed PNG whose IHDR claims ``width`` x ``height`` (its data is tiny)."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", ihdr)
            + _chunk(b"IDAT", zlib.compress(b"\x00" * 64)) + _chunk(b"IEND", b""))


def huge_jpeg(width: int, height: int) -> bytes:
    """A real JPEG with its start-of-frame patched to claim ``width`` x ``height``."""
    _, buf = cv2.imencode(".jpg", _picture())
    data = bytearray(buf.tobytes())
    i = data.index(b"\xff\xc0")
    data[i + 5:i + 9] = struct.pack(">HH", height, width)
    return bytes(data)


def encoded(ext: str) -> bytes:
    ok, buf = cv2.imencode(ext, _picture())
    assert ok
    return buf.tobytes()


def damaged_bytes() -> dict[str, tuple[str, bytes]]:
    """One file of each kind of damage: ``{what: (file name, content)}``."""
    png, jpg = encoded(".png"), encoded(".jpg")
    return {
        "zero-byte png": ("zero.png", b""),
        "zero-byte jpg": ("zero.jpg", b""),
        "png cut at 10%": ("cut10.png", png[:len(png) // 10]),
        "png cut at 90%": ("cut90.png", png[:len(png) * 9 // 10]),
        "png without its end chunk": ("noend.png", png[:-12]),
        "jpg cut at 10%": ("cut10.jpg", jpg[:len(jpg) // 10]),
        "jpg cut at 90%": ("cut90.jpg", jpg[:len(jpg) * 9 // 10]),
        "jpg without its end marker": ("noend.jpg", jpg[:-2]),
        "png claiming 100000x100000": ("huge.png", huge_png(100_000, 100_000)),
        "png claiming 30000x30000": ("big.png", huge_png(30_000, 30_000)),
        "png claiming 0x0": ("empty.png", huge_png(0, 0)),
        "jpg claiming 65535x65535": ("huge.jpg", huge_jpeg(65_535, 65_535)),
        "text named .png": ("text.png", b"not an image at all\n"),
        "png header only": ("header.png", png[:33]),
    }


def damaged_files(folder: Path) -> dict[str, Path]:
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for what, (name, data) in damaged_bytes().items():
        (folder / name).write_bytes(data)
        out[what] = folder / name
    return out


CASES = sorted(damaged_bytes())


@pytest.mark.parametrize("what", CASES)
def test_read_gray_refuses_damaged_image(tmp_path, what):
    path = damaged_files(tmp_path)[what]
    with pytest.raises(ImageError, match=re.escape(path.name)):
        read_gray(path)


@pytest.mark.parametrize("what", ["png claiming 100000x100000", "jpg claiming 65535x65535"])
def test_huge_dimensions_are_refused_from_the_header(tmp_path, what, monkeypatch):
    """The claimed size is refused before decoding: nothing of it is ever allocated."""
    path = damaged_files(tmp_path)[what]
    w, h = header_size(path.read_bytes())
    assert w * h > MAX_PIXELS

    def no_decoding(*args, **kwargs):
        raise AssertionError("the image was decoded")

    monkeypatch.setattr(cv2, "imdecode", no_decoding)
    with pytest.raises(ImageError, match="header states"):
        read_gray(path)


def test_header_size_reads_png_jpeg_and_bmp():
    for ext in (".png", ".jpg", ".bmp"):
        assert header_size(encoded(ext)) == SIZE, ext
    assert header_size(b"GIF89a") is None


def test_read_images_names_the_damaged_one(tmp_path):
    good = tmp_path / "good.png"
    good.write_bytes(encoded(".png"))
    bad = damaged_files(tmp_path / "bad")["jpg cut at 90%"]
    with pytest.raises(ImageError, match=r"cut90\.jpg.*truncated"):
        read_images([good, bad])


def test_intact_images_still_read(tmp_path):
    for ext in (".png", ".jpg", ".bmp"):
        p = tmp_path / f"ok{ext}"
        p.write_bytes(encoded(ext))
        assert read_gray(p).shape == (SIZE[1], SIZE[0])
    padded = tmp_path / "padded.jpg"   # bytes after the end marker, as some cameras write
    padded.write_bytes(encoded(".jpg") + b"\x00" * 100)
    assert read_gray(padded).shape == (SIZE[1], SIZE[0])


def frame_folder(folder: Path, damage: bytes | None, at: int = 3, n: int = 6) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        (folder / f"frame_{i:04d}.png").write_bytes(encoded(".png"))
    if damage is not None:
        (folder / f"frame_{at:04d}.png").write_bytes(damage)
    return folder


@pytest.mark.parametrize("what", ["zero-byte png", "png cut at 90%", "png claiming 100000x100000"])
def test_frame_stream_refuses_damaged_frame(tmp_path, what):
    damage = damaged_files(tmp_path / "src")[what].read_bytes()
    with pytest.raises(ImageError, match=r"frame_0000\.png"):
        FrameStream(frame_folder(tmp_path / "a", damage, at=0))
    stream = FrameStream(frame_folder(tmp_path / "b", damage, at=3))
    with pytest.raises(ImageError, match=r"frame_0003\.png"):
        list(stream)


@pytest.mark.parametrize("what", ["zero-byte png", "png cut at 90%", "png claiming 100000x100000"])
def test_frame_reader_refuses_damaged_frame(tmp_path, what):
    damage = damaged_files(tmp_path / "src")[what].read_bytes()
    with pytest.raises(ImageError, match=r"frame_0000\.png"):
        FrameReader(frame_folder(tmp_path / "a", damage, at=0))
    with FrameReader(frame_folder(tmp_path / "b", damage, at=3)) as reader:
        assert reader.read(2) is not None
        with pytest.raises(ImageError, match=r"frame_0003\.png"):
            reader.read(3)


def write_avi(path: Path, n: int) -> Path:
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, SIZE)
    assert vw.isOpened()
    for i in range(n):
        img = np.full((SIZE[1], SIZE[0], 3), (i * 4) % 256, np.uint8)
        cv2.putText(img, str(i), (10, 80), cv2.FONT_HERSHEY_SIMPLEX, 2, (255, 255, 255), 3)
        vw.write(img)
    vw.release()
    return path


@pytest.fixture
def short_video(tmp_path) -> Path:
    """An AVI cut to 60% of its bytes: its header still says 60 frames, about 32 decode."""
    full = write_avi(tmp_path / "full.avi", 60)
    cut = tmp_path / "cut.avi"
    data = full.read_bytes()
    cut.write_bytes(data[:len(data) * 6 // 10])
    cap = cv2.VideoCapture(str(cut))
    assert cap.get(cv2.CAP_PROP_FRAME_COUNT) == 60
    cap.release()
    return cut


def test_frame_stream_reports_a_video_that_ends_early(short_video):
    # tracking keeps what it read (a long rally is not thrown away) and says what is wrong
    stream = FrameStream(short_video)
    assert len(stream) == 60
    n = sum(1 for _ in stream)
    assert 0 < n < 60
    assert re.search(r"cut\.avi ends after \d+ frames, but its header states 60",
                     stream.truncation)


def test_tracking_warns_of_a_video_that_ends_early(short_video, tmp_path):
    from courtside.core.synth.rally import courtside_rig
    from courtside.core.tracking.parallel import track_videos

    rig = courtside_rig(image_size=FrameStream(short_video).size)
    with pytest.raises(CourtsideError) as info:   # no ball in these frames: the error says so
        track_videos(rig, short_video, short_video, 30.0)
    assert "no ball" in str(info.value) and "header states 60" in str(info.value)


def test_frame_reader_refuses_video_that_ends_early(short_video):
    with pytest.raises(ImageError, match=r"ends after \d+ frames, but its header states 60"):
        FrameReader(short_video)


def test_complete_video_still_streams(tmp_path):
    video = write_avi(tmp_path / "full.avi", 20)
    assert sum(1 for _ in FrameStream(video)) == 20
    assert sum(1 for _ in FrameStream(video, offset=5)) == 15
    with FrameReader(video, offset=5) as reader:
        assert len(reader) == 15


@pytest.mark.parametrize("data", [b"", b"RIFF\x00\x00\x00\x00AVI garbage", encoded(".png")[:40]],
                         ids=["zero-byte", "garbage", "png-bytes"])
def test_unreadable_video_is_refused(tmp_path, data):
    video = tmp_path / "clip.avi"
    video.write_bytes(data)
    with pytest.raises(CourtsideError, match=r"clip\.avi"):
        FrameStream(video)
    with pytest.raises(CourtsideError, match=r"clip\.avi"):
        FrameReader(video)
