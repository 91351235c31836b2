"""Session files (``courtside.session/1``): a whole piece of work in one JSON file.

A session holds each workspace's state as plain JSON (its settings, references to media
by paths *relative to the session file*, and every computed result, encoded by
:mod:`courtside.core.io.codec`), so that reopening needs no recomputation.

- Writes are atomic (:mod:`courtside.core.files.atomic`: temporary file, fsync, rename):
  an interrupted save leaves the previous file intact.
- ``schema`` is the layout's version. An older file is migrated forward one version at a
  time by :data:`MIGRATIONS`; a file from a newer courtside is refused, never rewritten.
- Autosave goes to a sidecar beside the session (``name.autosave.json``), or to the user
  data folder for a session not yet saved; a clean save removes it, so a sidecar that is
  newer than its session means the program stopped with unsaved work.
- The program never writes anywhere a session names: media paths are only read, and the
  only files written are the session and its sidecar.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .errors import FormatError, InputFileError
from .files.json_writing import write_json
from .files.reading import read_json

FORMAT = "courtside.session/1"
SCHEMA_VERSION = 1
AUTOSAVE_SUFFIX = ".autosave.json"
UNTITLED = "untitled"

#: ``MIGRATIONS[k]`` turns a schema-``k`` document into a schema-``k + 1`` one. Schema 1 is
#: the first layout, so there is nothing to migrate yet; each future version adds its step
#: here, with a test that opens a file of the version before.
MIGRATIONS: dict[int, Callable[[dict], dict]] = {}


@dataclass
class SessionFile:
    """A session's content.

    Attributes
    ----------
    workspaces : dict of str to dict
        Each workspace's state, as that workspace wrote it.
    path : Path or None
        Where it was loaded from or last saved (None: not saved yet).
    saved_at : float
        Unix time of the save.
    """

    workspaces: dict[str, dict] = field(default_factory=dict)
    path: Path | None = None
    saved_at: float = 0.0

    @property
    def folder(self) -> Path:
        """The folder that media paths are relative to."""
        return self.path.parent if self.path is not None else Path.cwd()


def session_to_dict(session: SessionFile) -> dict:
    return {"format": FORMAT, "schema": SCHEMA_VERSION, "saved_at": time.time(),
            "workspaces": session.workspaces}


def save_session(path: str | os.PathLike, session: SessionFile) -> Path:
    """Write the session atomically to ``path`` (and adopt that path)."""
    target = Path(path)
    write_json(target, session_to_dict(session))
    session.path = target
    session.saved_at = time.time()
    return target


def load_session(path: str | os.PathLike) -> SessionFile:
    """Read a session file, migrating an older schema forward.

    Raises
    ------
    InputFileError
        The file is missing or unreadable.
    FormatError
        It is not a session, or it comes from a newer courtside (refused, not changed).
    """
    p = Path(path)
    doc = read_json(p, "session")
    return session_from_dict(doc, p)


def session_from_dict(doc: dict, path: Path | None = None) -> SessionFile:
    where = str(path) if path is not None else "<session>"
    if doc.get("format") != FORMAT:
        raise FormatError(f"{where} is not a courtside session (format "
                          f"{doc.get('format')!r}, expected {FORMAT!r})")
    schema = doc.get("schema")
    if not isinstance(schema, int) or isinstance(schema, bool) or schema < 1:
        raise FormatError(f"{where}: 'schema' must be a positive integer, got {schema!r}")
    if schema > SCHEMA_VERSION:
        raise FormatError(f"{where} was written by a newer courtside (session schema "
                          f"{schema}; this one reads up to {SCHEMA_VERSION}); update "
                          "courtside to open it. The file was not changed.")
    while schema < SCHEMA_VERSION:
        step = MIGRATIONS.get(schema)
        if step is None:
            raise FormatError(f"{where}: no migration from session schema {schema}")
        doc = step(dict(doc))
        schema += 1
    spaces = doc.get("workspaces", {})
    if not isinstance(spaces, dict) or not all(isinstance(v, dict) for v in spaces.values()):
        raise FormatError(f"{where}: 'workspaces' must map each workspace to an object")
    saved = doc.get("saved_at", 0.0)
    try:
        saved_at = float(saved) if isinstance(saved, int | float) else 0.0
    except OverflowError:
        saved_at = 0.0
    return SessionFile(dict(spaces), path, saved_at if math.isfinite(saved_at) else 0.0)


# --- media paths ------------------------------------------------------------------------
def relative_media(path: str | os.PathLike, folder: Path) -> str:
    """``path`` as the session stores it: relative to ``folder`` when possible (so a
    session moved with its media keeps working), POSIX separators."""
    p = Path(path).resolve()
    try:
        return Path(os.path.relpath(p, folder.resolve())).as_posix()
    except ValueError:  # another drive (Windows)
        return p.as_posix()


def resolve_media(stored: str, folder: Path) -> Path:
    """The media file a stored path names (relative paths are under ``folder``).

    Raises
    ------
    FormatError
        ``stored`` is not a non-empty string.
    """
    if not isinstance(stored, str) or not stored or "\x00" in stored:
        raise FormatError(f"a media path in the session must be a non-empty string, got "
                          f"{stored!r}")
    p = Path(stored)
    return p if p.is_absolute() else (folder / p)


# --- autosave ---------------------------------------------------------------------------
def autosave_path(session_path: Path | None, data_dir: Path) -> Path:
    """Where the autosave of a session goes: beside it, or under ``data_dir`` when the
    session has not been saved yet."""
    if session_path is None:
        return data_dir / "autosave" / f"{UNTITLED}{AUTOSAVE_SUFFIX}"
    return session_path.with_name(session_path.name.removesuffix(".json") + AUTOSAVE_SUFFIX)


def write_autosave(session: SessionFile, data_dir: Path, *, at_exit: bool = False) -> Path:
    """Write the sidecar atomically (the session file itself is not touched). The sidecar
    remembers which session it belongs to, and whether it was written as the program
    closed with unsaved work (rather than by the timer before a crash)."""
    target = autosave_path(session.path, data_dir)
    doc = session_to_dict(session)
    doc["autosave_of"] = str(session.path) if session.path is not None else None
    doc["at_exit"] = bool(at_exit)
    write_json(target, doc)
    return target


def clear_autosave(session_path: Path | None, data_dir: Path) -> None:
    """Remove the sidecar after a clean save or a clean exit."""
    try:
        autosave_path(session_path, data_dir).unlink()
    except FileNotFoundError:
        pass


@dataclass(frozen=True)
class Recovery:
    """Unsaved work found at start-up."""

    autosave: Path
    session_path: Path | None   # the session it belongs to (None: never saved)
    saved_at: float
    at_exit: bool = False       # written as the program closed, not before a crash


def find_recovery(session_path: Path | None, data_dir: Path) -> Recovery | None:
    """An autosave newer than its session (or of an unsaved session), if there is one."""
    side = autosave_path(session_path, data_dir)
    if not side.is_file():
        return None
    try:
        doc = read_json(side, "session")
        session_from_dict(doc, side)
    except (FormatError, InputFileError):
        return None   # a damaged sidecar is no recovery; the session itself is intact
    t_side = side.stat().st_mtime
    if session_path is not None and session_path.is_file() and \
            session_path.stat().st_mtime >= t_side:
        return None
    of = doc.get("autosave_of")
    return Recovery(side, Path(of) if isinstance(of, str) else None, t_side,
                    doc.get("at_exit") is True)


def load_recovery(rec: Recovery) -> SessionFile:
    """The recovered session (its path is the session it belongs to, not the sidecar)."""
    doc = read_json(rec.autosave, "session")
    s = session_from_dict(doc, rec.autosave)
    s.path = rec.session_path
    return s
