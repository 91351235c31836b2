"""CALLS.jsonl: one JSON object per line, each written whole as the call is made.

Each line goes to the file in one ``write`` and is flushed to the disk before the next call,
so a session stopped at any moment (Ctrl+C, a crash, a power cut) leaves whole lines only:
a reader never meets half a call. The file is created afresh when the session starts.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from ..errors import InputFileError


class CallsFile:
    """Append-only CALLS.jsonl (see the module).

    Raises
    ------
    InputFileError
        The file cannot be created, or a line cannot be written (a full disk).
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        try:
            self._fd: int | None = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC,
                                           0o666)
        except OSError as exc:
            raise InputFileError(f"the calls file {self.path} cannot be written "
                                 f"({exc.strerror}); give a path in a writable folder") from None
        self.lines = 0

    def write(self, obj: dict[str, Any]) -> None:
        """Append one call, whole."""
        if self._fd is None:
            raise InputFileError(f"the calls file {self.path} is closed")
        data = (json.dumps(obj, separators=(", ", ": "), allow_nan=False) + "\n").encode()
        try:
            written = os.write(self._fd, data)
            if written != len(data):       # a full disk mid-line: take the part back
                end = os.lseek(self._fd, 0, os.SEEK_CUR)
                os.ftruncate(self._fd, end - written)
                os.lseek(self._fd, end - written, os.SEEK_SET)
                raise OSError(28, "No space left on device")
            os.fsync(self._fd)
        except OSError as exc:
            raise InputFileError(f"a call could not be written to {self.path} "
                                 f"({exc.strerror}); free some disk space") from None
        self.lines += 1

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> CallsFile:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
