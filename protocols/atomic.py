"""Crash-safe file writing: atomic whole-file replacement and an fsynced event log.

The rule of the suite (docs/architecture.md): a whole file is written to a temporary
name in the same folder, fsynced, and renamed over the target, so a reader
sees either the old file or the new one, never half of one. A log that grows
during a session is append-only and fsynced after every event.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from protocols.errors import RecordError

__all__ = ["EventLog", "atomic_write_bytes", "atomic_write_text", "fsync_dir", "read_event_log",
           "staged_directory"]


def fsync_dir(path: str | Path) -> None:
    """Flush a directory entry (a rename or a new file) to disk."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def staged_directory(out: str | Path, merge: bool = False) -> Iterator[Path]:
    """Build a folder's files in a staging folder beside ``out``, then put them in place.

    Yields a fresh, empty staging folder in ``out``'s parent (same file system,
    so renames are atomic). When the block ends without an error, every file
    in it is fsynced and the staging folder is installed: if ``out`` does not
    exist it is renamed to ``out``; otherwise ``merge=False`` swaps the whole
    folder (``out`` is the old folder or the new one, never a mix) and
    ``merge=True`` moves the staged files into ``out`` one by one (each
    replaced atomically, other files of ``out`` kept). On an error nothing of
    the staging folder remains and ``out`` is untouched.

    Parameters
    ----------
    out : path
        The folder to write.
    merge : bool
        Move the files into an existing ``out`` instead of replacing it.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> with staged_directory(root / "report") as tmp:
    ...     _ = (tmp / "a.txt").write_text("new")
    >>> sorted(p.name for p in (root / "report").iterdir()), len(list(root.iterdir()))
    (['a.txt'], 1)
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.tmp-"))
    try:
        yield staging
        for path in sorted(staging.rglob("*")):
            if path.is_file():
                with open(path, "rb") as handle:
                    os.fsync(handle.fileno())
        os.chmod(staging, 0o777 & ~_umask())
        if not out.exists():
            os.replace(staging, out)
        elif merge:
            for source in sorted(staging.rglob("*")):
                if source.is_file():
                    target = out / source.relative_to(staging)
                    target.parent.mkdir(parents=True, exist_ok=True)
                    os.replace(source, target)
                    fsync_dir(target.parent)
        else:
            old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
            os.replace(out, old / out.name)
            os.replace(staging, out)
            shutil.rmtree(old, ignore_errors=True)
        fsync_dir(out.parent)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically: temp file, fsync, rename, fsync dir.

    If anything fails before the rename, ``path`` keeps its old content and the
    temporary file is removed.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> atomic_write_bytes(d / "a.txt", b"hello").read_bytes()
    b'hello'
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    tmp = Path(tmp_name)
    try:
        # mkstemp creates 0600; give the file the permissions a plain open() would
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    fsync_dir(path.parent)
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically (see :func:`atomic_write_bytes`)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


class EventLog:
    """Append-only JSON-lines log, fsynced after every event.

    Each event is one line of JSON. ``append`` returns only after the line is
    on disk, so an event that was acknowledged survives a crash or a kill.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "events.jsonl"
    >>> with EventLog(p) as log:
    ...     _ = log.append({"event": "key", "key": "1"})
    >>> [e["key"] for e in read_event_log(p)]
    ['1']
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        existed = self.path.exists()
        if existed:
            _drop_torn_tail(self.path)
        self._handle = open(self.path, "ab")  # noqa: SIM115 - closed in close()
        if not existed:
            fsync_dir(self.path.parent)
        self._seq = sum(1 for _ in read_event_log(self.path)) if existed else 0

    def append(self, event: dict[str, Any]) -> dict[str, Any]:
        """Write one event (a JSON-serialisable dict) and fsync; return it with its ``seq``."""
        record = {"seq": self._seq, **event}
        line = json.dumps(record, ensure_ascii=False, sort_keys=False, allow_nan=False)
        self._handle.write(line.encode("utf-8") + b"\n")
        self._handle.flush()
        os.fsync(self._handle.fileno())
        self._seq += 1
        return record

    def close(self) -> None:
        if not self._handle.closed:
            self._handle.close()

    def __enter__(self) -> EventLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _drop_torn_tail(path: Path) -> None:
    """Cut a last line without its newline (a write a crash interrupted) off the log.

    Without this, the next append would be glued to the torn line and corrupt
    the log; the torn line was never acknowledged, so nothing is lost.
    """
    with open(path, "r+b") as handle:
        size = handle.seek(0, os.SEEK_END)
        if size == 0:
            return
        handle.seek(size - 1)
        if handle.read(1) == b"\n":
            return
        # find the last newline, reading backwards in blocks
        end, keep = size, 0
        while end > 0:
            start = max(0, end - 65536)
            handle.seek(start)
            block = handle.read(end - start)
            cut = block.rfind(b"\n")
            if cut >= 0:
                keep = start + cut + 1
                break
            end = start
        handle.truncate(keep)
        handle.flush()
        os.fsync(handle.fileno())


def read_event_log(path: str | Path) -> Iterator[dict[str, Any]]:
    """Yield the events of a log written by :class:`EventLog`.

    A last line without its newline is what a crash mid-write leaves; it is
    skipped, since :meth:`EventLog.append` never acknowledged it. A malformed
    line anywhere else is a corrupt log and raises :class:`RecordError`.
    """
    path = Path(path)
    data = path.read_bytes()
    lines = data.split(b"\n")
    complete, tail = lines[:-1], lines[-1]
    del tail  # an unterminated tail was never acknowledged
    for number, raw in enumerate(complete, start=1):
        if not raw.strip():
            continue
        try:
            event = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise RecordError([f"{path}: line {number}: not a JSON event ({exc})"]) from None
        except RecursionError:
            raise RecordError([f"{path}: line {number}: not a JSON event (nested too deeply)"]
                              ) from None
        if not isinstance(event, dict):
            raise RecordError([f"{path}: line {number}: an event must be a JSON object"])
        yield event
