"""A writer killed with SIGKILL at a random moment never leaves a partial file.

A child process writes a large JSON document again and again through
:func:`courtside.core.files.json_writing.write_json` (and so
:mod:`courtside.core.files.atomic`); the test kills it with SIGKILL after a random delay and
then reads the target. It must be absent (no write has finished yet) or a complete, valid
document no older than the last one seen: one of the documents written, never half of one.
Temporary files left by the kills are counted and then removed by
:func:`courtside.core.files.atomic.remove_stale_temps`.

``COURTSIDE_KILL_ITERATIONS`` sets the number of kills (60 by default).
"""

from __future__ import annotations

import hashlib
import json
import os
import random
import signal
import time
from pathlib import Path

import pytest

from courtside.core.files.atomic import STALE_TEMP_S, remove_stale_temps, write_text_atomic
from courtside.core.files.json_writing import write_json

ITERATIONS = int(os.environ.get("COURTSIDE_KILL_ITERATIONS", "60"))
BLOB_BYTES = 4 << 20      # each document is about 4 MB: the write itself takes a while
pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork (POSIX)")


def _document(generation: int) -> dict:
    rng = random.Random(generation)
    blob = rng.randbytes(BLOB_BYTES // 2).hex()
    return {"format": "courtside.killtest/1", "generation": generation,
            "sha256": hashlib.sha256(blob.encode("ascii")).hexdigest(),
            "rows": [[generation, k, k * 0.5] for k in range(200)], "blob": blob}


def _writer(target: Path, first_generation: int, ready_fd: int) -> None:
    """The child: write generations first_generation, first_generation + 1 ... forever."""
    docs = [_document(first_generation + k) for k in range(2)]  # build before 'ready'
    os.write(ready_fd, b"r")
    os.close(ready_fd)
    g = 0
    while True:
        doc = docs[g % 2]
        doc["generation"] = first_generation + g
        write_json(target, doc)
        g += 1


def _check(target: Path) -> int | None:
    """The generation of the complete document at ``target``; None when there is none.

    Raises AssertionError for a partial or corrupt file.
    """
    if not target.exists():
        return None
    text = target.read_text(encoding="utf-8")
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise AssertionError(f"partial file: {len(text)} characters, {exc}") from None
    blob = doc["blob"]
    assert len(blob) == BLOB_BYTES, "the blob is cut short"
    assert hashlib.sha256(blob.encode("ascii")).hexdigest() == doc["sha256"], "corrupt blob"
    assert len(doc["rows"]) == 200
    return int(doc["generation"])


def _temps(folder: Path) -> list[Path]:
    return sorted(folder.glob(".*.tmp*"))


def test_sigkill_mid_write_never_leaves_a_partial_file(tmp_path):
    target = tmp_path / "session.json"
    rng = random.Random(20260806)
    lost, seen, last_generation, mid_write, temps_left = 0, 0, -1, 0, 0
    problems = []
    start = time.monotonic()
    for i in range(ITERATIONS):
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:   # the child never returns into pytest
            try:
                os.close(r)
                _writer(target, (i + 1) * 1_000_000, w)
            finally:
                os._exit(0)
        os.close(w)
        os.read(r, 1)   # wait until the child is about to write
        os.close(r)
        time.sleep(rng.uniform(0.0, 0.25))
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        temps = len(_temps(tmp_path))
        mid_write += temps > temps_left  # this kill came between a temp file and its rename
        temps_left = temps
        try:
            generation = _check(target)
        except AssertionError as exc:
            lost += 1
            problems.append(f"iteration {i}: {exc}")
            continue
        if generation is None:
            if seen:
                lost += 1
                problems.append(f"iteration {i}: the file written before has gone")
            continue
        seen += 1
        if generation < last_generation:
            problems.append(f"iteration {i}: generation {generation} is older than "
                            f"{last_generation}, seen before")
        last_generation = generation
    elapsed = time.monotonic() - start
    left = _temps(tmp_path)
    report = (f"{ITERATIONS} kills in {elapsed:.1f} s: {lost} files lost, target valid "
              f"after {seen} kills, {mid_write} kills between the temporary file's "
              f"creation and its rename, {len(left)} temporary files left")
    print(report)   # shown with -s; the figures for the closing note
    assert not problems, report + "\n" + "\n".join(problems)
    assert lost == 0
    assert seen > 0, "no write ever finished: the kills came too early to test anything"
    # the documented clean-up removes what the kills left
    assert len(remove_stale_temps(tmp_path, "session.json", older_than_s=0)) == len(left)
    assert _temps(tmp_path) == []
    assert _check(target) == last_generation


def _stale(folder: Path, name: str, age_s: float) -> Path:
    p = folder / f".{name}.{int(age_s):08d}.tmp.json"  # mkstemp's 8 random characters
    p.write_text('{"half": ', encoding="utf-8")
    t = time.time() - age_s
    os.utime(p, (t, t))
    return p


def test_next_write_removes_stale_temporary_files(tmp_path):
    old = _stale(tmp_path, "session.json", STALE_TEMP_S + 5)
    fresh = _stale(tmp_path, "session.json", 1)        # maybe a live writer's: kept
    other = _stale(tmp_path, "rig.json", STALE_TEMP_S + 5)  # another target's: kept
    write_text_atomic(tmp_path / "session.json", "{}\n")
    assert not old.exists() and fresh.exists() and other.exists()
    assert (tmp_path / "session.json").read_text() == "{}\n"


def test_remove_stale_temps_cleans_a_folder_and_spares_other_files(tmp_path):
    stale = [_stale(tmp_path, n, STALE_TEMP_S + 5) for n in ("a.json", "b.yaml", "c.txt")]
    keep = [tmp_path / "a.json", tmp_path / ".hidden.tmp", tmp_path / "notes.tmp.txt"]
    for p in keep:
        p.write_text("x")
    assert sorted(remove_stale_temps(tmp_path)) == sorted(stale)
    assert all(p.exists() for p in keep)
    assert remove_stale_temps(tmp_path / "missing") == []


def test_the_writer_child_runs_standalone(tmp_path):
    """The child's document is what the checks expect (a sanity check of the test)."""
    target = tmp_path / "t.json"
    write_json(target, _document(7))
    assert _check(target) == 7
