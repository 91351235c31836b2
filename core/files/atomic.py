"""Atomic file writes: a reader sees the old file or the new one, never half of either.

Every write goes to a temporary file in the target's own folder (so the final rename
never crosses a file system), is flushed and ``fsync``-ed, and is then renamed onto the
target with :func:`os.replace`, which is atomic on POSIX and Windows. The folder is
``fsync``-ed afterwards so the rename itself survives a power cut. If anything fails on
the way, the temporary file is removed and the previous file is left as it was.

A process killed mid-write (``kill -9``, a power cut) cannot remove its temporary file:
it stays beside the target as ``.<name>.<random>.tmp<ext>``, hidden, never read. The next
successful write of the same target removes those older than ``STALE_TEMP_S``;
:func:`remove_stale_temps` cleans a whole folder (on opening a session, say).
"""

from __future__ import annotations

import contextlib
import glob
import os
import stat
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from ..errors import CourtsideError


def _current_umask() -> int:
    try:  # Linux shows it without changing it
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0)
    os.umask(mask)
    return mask


# Read once, at import: elsewhere os.umask can only be read by setting it, not thread-safe.
_UMASK = _current_umask()


def _suffix(target: Path) -> str:
    """The target's extension, kept on the temporary file (``.yaml``, ``.yml.gz`` ...)."""
    suffixes = target.suffixes
    if len(suffixes) >= 2 and suffixes[-1] == ".gz":
        return "".join(suffixes[-2:])
    return suffixes[-1] if suffixes else ""


def _create_temp(target: Path) -> Path:
    """Create an empty temporary file beside ``target`` with the mode ``target`` will get."""
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(
            dir=target.parent, prefix=f".{target.name}.", suffix=f".tmp{_suffix(target)}"
        )
        os.close(fd)
    except OSError as exc:
        raise CourtsideError(
            f"cannot write {target}: {exc.strerror or exc}; check that the folder "
            f"{target.parent} can be created and written to"
        ) from exc
    tmp = Path(name)
    # mkstemp makes the file private (0600); give it the mode the target has, or would
    # have if created by open().
    try:
        mode = stat.S_IMODE(target.stat().st_mode)
    except OSError:
        mode = 0o666 & ~_UMASK
    with contextlib.suppress(OSError):
        os.chmod(tmp, mode)
    return tmp


def _fsync_path(path: Path) -> None:
    """Flush a closed file's data to disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder: Path) -> None:
    """Flush a folder's entries (the rename) to disk, where the platform allows it."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:  # Windows cannot open folders; its rename is durable already
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _commit(tmp: Path, target: Path, *, fsync: bool) -> None:
    """``fsync`` the temporary file (unless its writer did) and rename it onto the target."""
    try:
        if fsync:
            _fsync_path(tmp)
        os.replace(tmp, target)
    except OSError as exc:
        raise CourtsideError(
            f"cannot write {target}: {exc.strerror or exc}; check that it is not a folder "
            f"and that {target.parent} is writable"
        ) from exc
    _fsync_dir(target.parent)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[Path]:
    """Let another writer (``cv2.FileStorage``, ``numpy.save`` ...) write a file atomically.

    Parameters
    ----------
    path : str or path-like
        The file to create or replace. Its folder is created if missing.

    Yields
    ------
    Path
        An empty temporary file in the same folder, with the same extension as ``path``
        (so writers that pick their format from the name pick the right one). Write to
        it and close it inside the block.

    Notes
    -----
    The temporary file is renamed onto ``path`` only when the block ends without an
    exception; otherwise it is removed, the exception propagates and ``path`` is untouched.

    Examples
    --------
    >>> with atomic_output("out/camera.yaml") as tmp:  # doctest: +SKIP
    ...     fs = cv2.FileStorage(str(tmp), cv2.FILE_STORAGE_WRITE) ...
    fs.write("camera_matrix", K) ...     fs.release()
    """
    with _atomic(Path(path), fsync=True) as tmp:
        yield tmp


STALE_TEMP_S = 60.0   # a temporary file older than this belongs to no live writer


def remove_stale_temps(folder: str | os.PathLike, prefix: str | None = None, *,
                       older_than_s: float = STALE_TEMP_S) -> list[Path]:
    """Remove the temporary files that interrupted atomic writes left in ``folder``.

    Parameters
    ----------
    folder : str or path-like
    prefix : str, optional
        The name of one target (``"session.json"``): only its temporary files
        (``.session.json.XXXXXXXX.tmp*``) are removed. All of the folder's when omitted.
    older_than_s : float
        Only files last modified this many seconds ago or earlier are removed, so that a
        write in progress in another thread or process keeps its file. 0 removes all.

    Returns
    -------
    list of Path
        The files removed. Files that cannot be removed are left, silently.
    """
    # _create_temp's names: "." + target name + "." + mkstemp's 8 random characters + ".tmp"
    pattern = f".{glob.escape(prefix) if prefix else '*'}.{'?' * 8}.tmp*"
    now = time.time()
    removed = []
    for path in Path(folder).glob(pattern):
        try:
            if not path.is_file() or now - path.stat().st_mtime < older_than_s:
                continue
            path.unlink()
        except OSError:
            continue
        removed.append(path)
    return removed


@contextlib.contextmanager
def _atomic(target: Path, *, fsync: bool) -> Iterator[Path]:
    tmp = _create_temp(target)
    try:
        yield tmp
        _commit(tmp, target, fsync=fsync)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    remove_stale_temps(target.parent, target.name)


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically.

    Parameters
    ----------
    path : str or path-like
        The file to create or replace. Its folder is created if missing.
    data : bytes

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    CourtsideError
        The file or its folder cannot be written (permissions, a full disk ...). The
        previous file, if any, is left as it was.
    """
    target = Path(path)
    with _atomic(target, fsync=False) as tmp:
        try:
            with open(tmp, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
        except OSError as exc:
            raise CourtsideError(
                f"cannot write {target}: {exc.strerror or exc}; check the free space "
                f"and the permissions of {target.parent}"
            ) from exc
    return target


def write_text_atomic(path: str | os.PathLike, text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically, without newline translation.

    Parameters
    ----------
    path : str or path-like
        The file to create or replace. Its folder is created if missing.
    text : str
    encoding : str
        ``"utf-8"`` unless told otherwise.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    CourtsideError
        The file or its folder cannot be written.
    """
    return write_bytes_atomic(path, text.encode(encoding))
