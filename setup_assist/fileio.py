"""Every file we write goes through here: atomic writes, user-named outputs, locks, hashing.

* :func:`write_bytes_atomic` (temp file beside the target + ``os.replace``) for files we own,
  confined to a directory with ``within``; only regular files are replaced.
* :func:`write_output` for paths the user named (``-``, ``/dev/stdout``, ``/dev/null``, FIFOs
  and symlinks behave as a shell redirection would).
* :func:`output_lock` and :func:`clean_stale_temps` for a package directory.

OS errors become :class:`~setup_assist.errors.OutputError` (exit 1 or 2, never 3). The rules
are documented in ``docs/untrusted-input.md``.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import functools
import hashlib
import json
import os
import re
import stat
import sys
import tempfile
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from setup_assist.errors import OutputError
from setup_assist.names import is_within
from setup_assist.readers import file_kind

#: Our temp files: ``.NAME.XXXXXXXX.tmp`` beside ``NAME`` (8 characters from mkstemp).
_TMP_RE = re.compile(r"^\.(?P<stem>.+)\.[a-z0-9_]{8}\.tmp$")
#: Bytes of ``NAME`` kept in a temp file's name (so a 245-byte name still gets a temp file).
_TMP_STEM_MAX = 200

#: Where the user means a stream, not a file.
_STREAMS = {"-": 1, "/dev/stdout": 1, "/dev/stderr": 2, "/dev/fd/1": 1, "/dev/fd/2": 2}

_HINTS = {
    errno.ENOSPC: "no space left on the device: free some space and re-run",
    errno.EDQUOT: "disk quota exceeded: free some space and re-run",
    errno.EROFS: "the file system is read-only: choose an output on a writable file system",
    errno.EACCES: "permission denied: choose an output you may write",
    errno.EPERM: "operation not permitted: choose an output you may write",
    errno.EISDIR: "it is a directory: name a file",
    errno.ENOTDIR: "a part of the path is a file, not a directory",
    errno.ENAMETOOLONG: "a name in the path is too long (file names are limited to 255 bytes)",
    errno.ENOENT: "a directory on the way does not exist",
    errno.ELOOP: "too many levels of symbolic links",
    errno.EEXIST: "something that is not a directory is in the way",
}
#: errno values that are the machine's state (exit 1), not a bad path (exit 2).
_ENVIRONMENT = {errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG}


def output_error(path: str | Path, e: OSError) -> OutputError:
    """An :class:`OutputError` for an ``OSError`` raised while writing ``path``."""
    hint = _HINTS.get(e.errno or 0, e.strerror or str(e))
    return OutputError(f"cannot write: {hint}", path=str(path), exit_code=1 if e.errno in _ENVIRONMENT else 2)


def write_bytes_atomic(path: str | Path, data: bytes, *, within: str | Path | None = None) -> None:
    """Write ``data`` to ``path`` so readers see either the old or the new file, never half.

    Only a regular file is ever replaced: a symlink gets its referent written (the link is
    kept); a directory, device, FIFO or socket at ``path`` is refused. With ``within``, the
    file (after following symlinks, also of its directories) must lie inside that directory.

    Raises:
        OutputError: the write failed (message with the reason; exit 1 for a full disk, else 2),
            or ``path`` is not a regular file or lies outside ``within``.
    """
    path = Path(path)
    try:
        _write_atomic(path, data, within)
    except OSError as e:
        raise output_error(path, e) from None


def _write_atomic(path: Path, data: bytes | Iterable[bytes], within: str | Path | None) -> None:
    if within is not None and not is_within(path, within):
        raise OutputError(
            f"refused: resolves to {os.path.realpath(path)}, outside {os.path.realpath(within)} (a symlink in the "
            "output points out of it); replace the link with a directory, or write to the other place directly",
            path=str(path),
        )
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    try:
        st = os.stat(target)
    except FileNotFoundError:
        st = None
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise OutputError(
            f"refused: {(file_kind(st.st_mode) or 'a special file')} is in the way, and only regular files are written",
            path=str(path),
            exit_code=1 if within is not None else 2,  # in a package: its content; else the path named
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _locked_temp(target)
    try:
        # mkstemp creates 0600 files: give the new file the mode an ordinary open() would
        # (or keep the mode of the file it replaces)
        mode = st.st_mode & 0o7777 if st is not None else 0o666 & ~_umask()
        os.fchmod(fd, mode)
        if isinstance(data, bytes | bytearray | memoryview):
            _write_all(fd, data)
        else:
            for block in data:
                _write_all(fd, block)
        os.fsync(fd)
        os.close(fd)
        fd = -1
        os.replace(tmp, target)
    except BaseException:
        if fd >= 0:
            os.close(fd)
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _locked_temp(target: Path) -> tuple[int, str]:
    """A new temp file beside ``target``, held under an exclusive ``flock`` until it is closed.

    The lock tells :func:`clean_stale_temps` that a live writer owns the file (the kernel drops
    it when the writer dies, even by SIGKILL). A cleaner that took the lock in the instant
    between ``mkstemp`` and ``flock`` may have deleted the file: then take another.
    """
    stem = target.name.encode("utf-8", "surrogateescape")[:_TMP_STEM_MAX].decode("utf-8", "ignore")
    while True:
        fd, tmp = tempfile.mkstemp(prefix=f".{stem}.", suffix=".tmp", dir=target.parent)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
        except OSError:  # a file system without flock: no cleaner can take it either
            return fd, tmp
        if os.fstat(fd).st_nlink > 0:
            return fd, tmp
        os.close(fd)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def writes_stdout(dest: str | Path) -> bool:
    """Whether :func:`write_output` sends ``dest`` to standard output."""
    return _STREAMS.get(str(dest)) == 1


def write_output(dest: str | Path, data: str | bytes | Iterable[str]) -> None:
    """Write a user-named output (``--json``, ``--junit``, ``--fix``, ``--report``, ``-o FILE``).

    * ``-``, ``/dev/stdout``, ``/dev/stderr``: written to that stream;
    * an existing FIFO or character device (``/dev/null``, a pipe from ``>(...)``): written into,
      never replaced;
    * a symlink: its referent is written (atomically when it is a regular file or absent);
    * otherwise the file is replaced atomically. Directories and block devices are refused.

    ``data`` may be an iterable of text pieces (:func:`iter_json`): then a file or FIFO is
    written piece by piece, and the whole text is never held in memory (a stream named ``-``
    still gets it in one write).

    Raises:
        OutputError: as :func:`write_bytes_atomic`.
    """
    if not isinstance(data, str | bytes) and str(dest) in _STREAMS:
        data = "".join(data)
    raw = data.encode("utf-8") if isinstance(data, str) else data if isinstance(data, bytes) else _blocks(data)
    name = str(dest)
    try:
        if name in _STREAMS:
            stream = sys.stdout if _STREAMS[name] == 1 else sys.stderr
            stream.write(raw.decode("utf-8", "replace") if isinstance(data, bytes) else data)
            stream.flush()
            return
        try:
            st = os.stat(name)
        except FileNotFoundError:
            st = None
        if st is not None and (stat.S_ISFIFO(st.st_mode) or stat.S_ISCHR(st.st_mode)):
            with open(name, "wb", buffering=0) as f:  # a stream: write into it, never replace it
                for block in [raw] if isinstance(raw, bytes) else raw:
                    _write_all(f.fileno(), block)
            return
        if st is not None and not stat.S_ISREG(st.st_mode):
            raise OutputError(
                f"refused: {(file_kind(st.st_mode) or 'a special file')} is in the way, and only regular files are written",
                path=name,
                exit_code=2,
            )
        target = Path(os.path.realpath(name)) if os.path.islink(name) else Path(name)
        clean_stale_temps(target.parent, [target.name])  # left by a run killed while writing this output
        _write_atomic(Path(name), raw, None)
    except BrokenPipeError:
        raise  # the reader of a pipe went away (`| head`): the CLI ends quietly, as for stdout
    except OSError as e:
        raise output_error(name, e) from None


def clean_stale_temps(directory: str | Path, names: Iterable[str]) -> list[str]:
    """Delete our temp files for ``names`` in ``directory`` (left by a killed run); return them.

    Only ``.NAME.XXXXXXXX.tmp`` regular files (never through a symlink) whose ``NAME`` is one of
    ``names`` (or its truncation) and that no live writer holds (see :func:`_locked_temp`) are
    deleted, and only in ``directory`` itself. Safe without :func:`output_lock`: a concurrent run's
    temp file is locked by it and kept.
    """
    d = Path(directory)
    stems = {n.encode("utf-8", "surrogateescape")[:_TMP_STEM_MAX].decode("utf-8", "ignore") for n in names}
    removed = []
    try:
        entries = list(os.scandir(d))
    except OSError:
        return removed
    for e in entries:
        m = _TMP_RE.match(e.name)
        if m and m.group("stem") in stems and e.is_file(follow_symlinks=False) and _unlink_unheld(e.path):
            removed.append(e.name)
    return removed


def _unlink_unheld(path: str) -> bool:
    """Unlink the regular file ``path`` if no process holds a ``flock`` on it (not following links)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_NOCTTY | os.O_CLOEXEC)
    except OSError:
        return False
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False  # a live writer's
        except OSError:
            pass  # no flock on this file system: the caller's directory lock is all there is
        now = os.stat(path, follow_symlinks=False)
        if (now.st_dev, now.st_ino) != (st.st_dev, st.st_ino):
            return False  # replaced meanwhile
        os.unlink(path)
        return True
    except OSError:
        return False
    finally:
        os.close(fd)


@contextlib.contextmanager
def output_lock(directory: str | Path, *, timeout_s: float | None = None) -> Iterator[None]:
    """Hold an exclusive ``flock`` on ``directory`` (created if needed) while writing into it.

    A second run writing into the same directory waits (one message on stderr) until the first
    is done, at most ``timeout_s`` seconds (default ``$SETUP_ASSIST_LOCK_TIMEOUT`` or 600),
    then gives up. The lock is on the directory itself: no lock file is left behind, and the
    kernel releases it when the holder dies (even by SIGKILL).

    If the block fails (an exception, Ctrl-C) and leaves the directory empty, the directories this
    call created (``directory`` and missing parents) are removed again: a run refused for bad
    input leaves no empty output behind. A directory that existed before is never removed.

    Raises:
        OutputError: the directory cannot be created/opened, or the wait timed out (exit 1).
    """
    d = Path(directory)
    key = os.path.realpath(d)
    if key in _HELD:  # re-entrant within one process (generate holds it around write_config)
        _HELD[key] += 1
        try:
            yield
        finally:
            _HELD[key] -= 1
        return
    if timeout_s is None:
        try:
            timeout_s = float(os.environ.get("SETUP_ASSIST_LOCK_TIMEOUT", "600"))
        except ValueError:
            timeout_s = 600.0
    created: list[Path] = []
    fd = _open_dir(d, created)
    try:
        deadline = time.monotonic() + timeout_s
        told = False
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                if _same_dir(fd, d):
                    break
                # the run we waited for failed and removed the directory it had created: again
                fcntl.flock(fd, fcntl.LOCK_UN)
                os.close(fd)
                fd = -1
                fd = _open_dir(d, created)
                continue
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    raise OutputError(
                        f"another setup-assist run is still writing into this directory after {timeout_s:g} s; "
                        "wait for it to finish (or stop it) and re-run",
                        path=str(d),
                    ) from None
                if not told:
                    sys.stderr.write(f"waiting for another setup-assist run writing into {d} ...\n")
                    told = True
                time.sleep(0.1)
        _HELD[key] = 1
        try:
            yield
        except BaseException:
            _remove_empty(created)
            raise
        finally:
            del _HELD[key]
    finally:
        # unlock explicitly: forked pool workers share the open file description, and a close here
        # alone would leave the directory locked until the last of them exits
        if fd >= 0:
            with contextlib.suppress(OSError):
                fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)


def _open_dir(d: Path, created: list[Path]) -> int:
    """Create ``d`` (noting in ``created`` the directories this made, deepest first) and open it."""
    missing = []
    p = Path(os.path.abspath(d))
    while not os.path.lexists(p) and p != p.parent:
        missing.append(p)
        p = p.parent
    try:
        d.mkdir(parents=True, exist_ok=True)
        fd = os.open(d, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    except OSError as e:
        raise output_error(d, e) from None
    created.extend(m for m in missing if m not in created)
    return fd


def _same_dir(fd: int, d: Path) -> bool:
    """Whether ``d`` still names the directory open as ``fd``."""
    try:
        a, b = os.fstat(fd), os.stat(d)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def _remove_empty(dirs: list[Path]) -> None:
    """``rmdir`` each of ``dirs`` (deepest first) that is empty; stop at the first that is not."""
    for p in dirs:
        try:
            os.rmdir(p)  # only ever removes an empty directory
        except OSError:
            return


_HELD: dict[str, int] = {}


@functools.lru_cache(maxsize=1)
def _umask() -> int:
    """The process umask, read once (reading it means setting it, which is not thread-safe)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: str | Path, text: str, *, within: str | Path | None = None) -> None:
    """Write UTF-8 ``text`` atomically (newlines as given); see :func:`write_bytes_atomic`."""
    write_bytes_atomic(path, text.encode("utf-8"), within=within)


def dumps_json(obj: Any) -> str:
    """Deterministic JSON text: sorted keys, 2-space indent, trailing newline."""
    return json.dumps(obj, indent=2, sort_keys=True, allow_nan=False, default=_json_default) + "\n"


def iter_json(obj: Any) -> Iterator[str]:
    """The text of :func:`dumps_json`, in pieces (for :func:`write_output`): same bytes, but a
    740 MB report is never one string (nor its list of pieces, nor its UTF-8 copy)."""
    enc = json.JSONEncoder(indent=2, sort_keys=True, allow_nan=False, default=_json_default)
    yield from enc.iterencode(obj)
    yield "\n"


def _blocks(pieces: Iterable[str], size: int = 1 << 20) -> Iterator[bytes]:
    """UTF-8 blocks of about ``size`` bytes from many small text pieces."""
    buf: list[str] = []
    n = 0
    for p in pieces:
        buf.append(p)
        n += len(p)
        if n >= size:
            yield "".join(buf).encode("utf-8")
            buf, n = [], 0
    if buf:
        yield "".join(buf).encode("utf-8")


def _json_default(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_json_atomic(path: str | Path, obj: Any) -> None:
    """Write ``obj`` as deterministic JSON, atomically."""
    write_text_atomic(path, dumps_json(obj))


def sha256_bytes(data: bytes) -> str:
    """Hex SHA-256 of ``data``."""
    return hashlib.sha256(data).hexdigest()


#: What :func:`sha256_file` returns for anything but a regular file (never equal to a digest).
NOT_A_FILE = "not-a-regular-file"


def sha256_file(path: str | Path) -> str:
    """Hex SHA-256 of a regular file's bytes; :data:`NOT_A_FILE` for a FIFO, device or socket
    (opened without blocking and never read, so ``/dev/zero`` is never hashed)."""
    import stat

    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        return NOT_A_FILE
    with os.fdopen(fd, "rb") as f:
        h = hashlib.sha256()
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
