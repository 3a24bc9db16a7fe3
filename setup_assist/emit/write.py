"""Write a rendered package without losing the user's work; the manifest goes last.

Per file (``files`` from :func:`setup_assist.emit.render.render_config`):

* absent → written (``created``);
* same bytes → left alone, mtime kept (``unchanged``);
* its hash equals what the manifest says we wrote last time → replaced (``updated``);
* otherwise the user edited it (or it was never ours): kept, and the new version written beside
  it as ``FILE.new`` (``kept``), unless ``force`` (``overwritten``). ``merge_paths`` (the SRDF,
  whose hand-added content is merged in before rendering) are always replaced (``merged``).

Files we wrote last time and no longer generate are removed when unedited (``removed``), kept
otherwise (``stale``). Every write is atomic (temp file + rename); the manifest, which records
the hash of every file, is written after all of them, so an interrupted run never looks complete.

**Interrupted runs.** Before the first file is written, the hash of every file this run is about
to write goes into the journal ``.setup_assist_journal.json`` (atomically); it is deleted once the
manifest is written. A run that finds a journal (the last run was killed, even with SIGKILL)
counts a file whose content has one of the journal's hashes for it as ours, like the manifest's:
it is replaced (``updated``), removed when no longer generated, and never taken for a user's
edit. A file whose content matches neither the manifest nor the journal is still the user's.
The new journal keeps the old one's hashes, so a run killed twice in a row is still recognised.

Writing holds :func:`~setup_assist.fileio.output_lock` on the package directory (a concurrent
run waits), first deletes the temp files a killed run left beside our files, and never writes
or deletes outside the package: every path must resolve inside it (a ``config -> /elsewhere``
symlink is refused), manifest entries that do not are ignored, and only regular files are
replaced or removed.
"""

from __future__ import annotations

import logging
import os
import re
import stat
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from setup_assist.emit.render import MANIFEST_NAME
from setup_assist.errors import OutputError, UsageError
from setup_assist.fileio import (
    clean_stale_temps,
    dumps_json,
    output_error,
    output_lock,
    sha256_bytes,
    sha256_file,
    write_bytes_atomic,
)
from setup_assist.names import inside, is_within, relative_path_problem
from setup_assist.signals import deferred

log = logging.getLogger(__name__)

#: The journal of the run in progress (see the module docstring).
JOURNAL_NAME = ".setup_assist_journal.json"

ACTIONS = ("created", "updated", "merged", "unchanged", "kept", "overwritten", "removed", "stale")


@dataclass(frozen=True, slots=True)
class FileAction:
    """What happened to one file; ``new_path`` is the ``FILE.new`` written for a kept file."""

    path: str
    action: str
    new_path: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        d: dict[str, Any] = {"path": self.path, "action": self.action}
        if self.new_path:
            d["new_path"] = self.new_path
        return d


@dataclass(frozen=True)
class WriteReport:
    """Result of :func:`write_config`."""

    root: Path
    actions: tuple[FileAction, ...]
    manifest: dict[str, Any]

    def by_action(self, action: str) -> tuple[str, ...]:
        """Paths with ``action``."""
        return tuple(a.path for a in self.actions if a.action == action)


def read_manifest(root: str | Path) -> dict[str, Any] | None:
    """The manifest of a package we generated, or None (absent, unreadable or not ours).

    The manifest is untrusted input: ``files`` and ``pending_new`` keep only entries that are
    plain relative paths inside ``root`` with a SHA-256 (others are dropped with a warning), and
    a manifest that is not a regular file inside ``root`` is ignored.
    """
    p = Path(root) / MANIFEST_NAME
    from setup_assist.errors import SetupAssistError
    from setup_assist.readers import read_json_file

    try:
        if not p.is_file() or not is_within(p, root):
            return None
        data = read_json_file(p, what="manifest")
    except OSError as e:
        log.warning("ignoring unreadable manifest %s: %s", p, e)
        return None
    except SetupAssistError as e:
        log.warning("ignoring unreadable manifest %s", e)
        return None
    if not isinstance(data, dict):
        log.warning("ignoring manifest %s: not a JSON object", p)
        return None
    for key in ("files", "pending_new"):
        data[key] = _entries(root, data.get(key), key, p)
    for key in ("fingerprints", "srdf_generated"):
        if key in data and not isinstance(data[key], dict):
            log.warning("ignoring %s.%s: not a JSON object", p, key)
            del data[key]
    gen = data.get("srdf_generated")
    if gen is not None:  # {kind: {element name: hash}}: anything else would crash the SRDF merge
        clean = {
            k: {n: h for n, h in v.items() if isinstance(n, str) and isinstance(h, str)}
            for k, v in gen.items()
            if isinstance(k, str) and isinstance(v, dict)
        }
        if clean != gen:
            log.warning("ignoring malformed entries of %s.srdf_generated", p)
        data["srdf_generated"] = clean
    return data


_SHA_RE = re.compile(r"^[0-9a-f]{64}$")


def _entries(root: str | Path, raw: object, key: str, mpath: Path) -> dict[str, str]:
    """``{relative path: sha256}`` of a manifest section, without the entries we never wrote."""
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        log.warning("ignoring %s.%s: not a JSON object", mpath, key)
        return {}
    out: dict[str, str] = {}
    for rel, h in raw.items():
        why = relative_path_problem(rel)
        if why is None and (not isinstance(h, str) or not _SHA_RE.match(h)):
            why = "no SHA-256"
        if why is None and not is_within(Path(root) / rel, root):
            why = "resolves outside the package"
        if why is None and rel == MANIFEST_NAME:
            why = "the manifest itself"
        if why:
            log.warning("%s: ignoring %s entry %r (%s): it is never written or deleted", mpath, key, rel, why)
            continue
        out[rel] = h
    return out


def check_output_dir(root: Path) -> None:
    """Refuse an output path that is a file (or under one)."""
    for p in (root, *root.parents):
        if p.exists():
            if not p.is_dir():
                what = "exists and is not a directory" if p == root else f"lies under {p}, which is not a directory"
                raise UsageError(f"output path {root} {what}")
            return


def _regular(path: Path) -> bool:
    """Whether ``path`` is a regular file (symlinks followed); special files are refused."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return False
    except OSError as e:
        raise output_error(path, e) from None
    if not stat.S_ISREG(st.st_mode):
        raise OutputError("refused: not a regular file (only regular files are read back and replaced)", path=str(path))
    return True


def write_config(
    root: str | Path,
    files: Mapping[str, str | bytes],
    manifest: dict[str, Any],
    *,
    previous: Mapping[str, Any] | None = None,
    force: bool = False,
    merge_paths: Iterable[str] = (),
) -> WriteReport:
    """Write ``files`` under ``root`` (rules in the module docstring), then the manifest.

    Args:
        root: Package directory (created if needed).
        files: ``{relative path: text}`` (bytes for binary files, e.g. vendored meshes).
        manifest: Manifest content; ``files`` and ``pending_new`` are filled in here.
        previous: The manifest of the last run, as :func:`read_manifest` returns it (None:
            nothing here is ours).
        force: Overwrite files the user edited.
        merge_paths: Paths always replaced because their old content was merged in.

    Raises:
        OutputError: a path resolves outside ``root`` (a directory symlink pointing out), a
            special file is in the way, or the OS refused a write.
    """
    root = Path(root)
    check_output_dir(root)
    with output_lock(root), deferred():  # Ctrl-C waits until the package and its manifest are written
        return _write_locked(root, files, manifest, previous, force, set(merge_paths))


def read_journal(root: str | Path) -> dict[str, dict[str, set[str]]]:
    """``{"files": {rel: hashes}, "pending_new": {rel: hashes}}`` an interrupted run was writing.

    Untrusted like the manifest: only plain relative paths inside ``root`` with SHA-256 hashes are
    kept; an absent, unreadable or malformed journal is empty.
    """
    from setup_assist.errors import SetupAssistError
    from setup_assist.readers import read_json_file

    out: dict[str, dict[str, set[str]]] = {"files": {}, "pending_new": {}}
    p = Path(root) / JOURNAL_NAME
    try:
        if not p.is_file() or not is_within(p, root):
            return out
        data = read_json_file(p, what="journal")
    except (OSError, SetupAssistError) as e:
        log.warning("ignoring unreadable journal %s: %s", p, e)
        return out
    if not isinstance(data, dict):
        return out
    for key in out:
        raw = data.get(key)
        if not isinstance(raw, dict):
            continue
        for rel, hs in raw.items():
            if not isinstance(hs, list):
                continue
            ok = {h for h in hs if isinstance(h, str) and _SHA_RE.match(h)}
            if ok and _entries(root, {rel: next(iter(ok))}, key, p):
                out[key][rel] = ok
    return out


def _journal_text(journal: dict[str, dict[str, set[str]]]) -> bytes:
    return dumps_json({k: {r: sorted(h) for r, h in sorted(v.items())} for k, v in journal.items()}).encode("utf-8")


def _write_locked(
    root: Path,
    files: Mapping[str, str],
    manifest: dict[str, Any],
    previous: Mapping[str, Any] | None,
    force: bool,
    merge: set[str],
) -> WriteReport:
    prev_files = _entries(root, (previous or {}).get("files"), "files", root / MANIFEST_NAME)
    prev_new = _entries(root, (previous or {}).get("pending_new"), "pending_new", root / MANIFEST_NAME)
    for rel in [*files, MANIFEST_NAME, JOURNAL_NAME]:  # before anything is written: every path is ours to write
        inside(root, rel, what="generated file")
    _clean_temps(root, [*files, *(r + ".new" for r in files), MANIFEST_NAME, JOURNAL_NAME])
    journal = read_journal(root)  # what a killed run wrote (or was about to)
    ours_files = {rel: {h} for rel, h in prev_files.items()}
    for rel, hs in journal["files"].items():
        ours_files.setdefault(rel, set()).update(hs)
    ours_new = {rel: {h} for rel, h in prev_new.items()}
    for rel, hs in journal["pending_new"].items():
        ours_new.setdefault(rel, set()).update(hs)
    # decide every file first (nothing written yet), so the journal can list what will be written
    plan: list[tuple[str, bytes, str, str]] = []  # (rel, data, hash, action)
    hashes: dict[str, str] = {}
    pending: dict[str, str] = {}
    for rel in files:
        text = files[rel]
        data = text if isinstance(text, bytes) else text.encode("utf-8")
        h = sha256_bytes(data)
        hashes[rel] = h
        path = root / rel
        if not _regular(path):
            plan.append((rel, data, h, "created"))
            continue
        cur = sha256_file(path)
        if cur == h:
            action = "unchanged"
        elif rel in merge:
            action = "merged"
        elif cur in ours_files.get(rel, ()):
            action = "updated"
        elif force:
            action = "overwritten"
        else:
            action = "kept"
            pending[rel + ".new"] = h
        plan.append((rel, data, h, action))
    writes = [(rel, h, action) for rel, _, h, action in plan if action not in ("unchanged",)]
    if writes:
        new_journal = {k: {r: set(hs) for r, hs in v.items()} for k, v in journal.items()}
        for rel, h, action in writes:
            if action == "kept":
                new_journal["pending_new"].setdefault(rel + ".new", set()).add(h)
            else:
                new_journal["files"].setdefault(rel, set()).add(h)
        write_bytes_atomic(root / JOURNAL_NAME, _journal_text(new_journal), within=root)
    actions: list[FileAction] = []
    for rel, data, h, action in plan:
        path = root / rel
        if action == "kept":
            new_rel = rel + ".new"
            new_path = root / new_rel
            if not _regular(new_path) or sha256_file(new_path) != h:
                write_bytes_atomic(new_path, data, within=root)
            actions.append(FileAction(rel, "kept", new_rel))
            continue
        if action != "unchanged":
            write_bytes_atomic(path, data, within=root)
        actions.append(FileAction(rel, action))
    for rel, hs in sorted(ours_files.items()):
        if rel in files:
            continue
        path = root / rel
        if not path.is_file() or path.is_symlink():  # a link is never ours: we write regular files
            continue
        if sha256_file(path) in hs:
            _unlink(path)
            actions.append(FileAction(rel, "removed"))
        elif rel in prev_files:
            actions.append(FileAction(rel, "stale"))
    for rel, hs in sorted(ours_new.items()):
        path = root / rel
        if rel not in pending and path.is_file() and not path.is_symlink() and sha256_file(path) in hs:
            _unlink(path)  # a FILE.new we wrote that is no longer needed
    manifest = dict(manifest)
    manifest["files"] = dict(sorted(hashes.items()))
    manifest["pending_new"] = dict(sorted(pending.items()))
    mpath = root / MANIFEST_NAME
    text = dumps_json(manifest).encode("utf-8")
    if not _regular(mpath) or mpath.stat().st_size != len(text) or mpath.read_bytes() != text:
        write_bytes_atomic(mpath, text, within=root)
    jpath = root / JOURNAL_NAME
    if jpath.is_file() and not jpath.is_symlink():
        _unlink(jpath)  # the manifest now records every file: the run is complete
    return WriteReport(root, tuple(actions), manifest)


def _unlink(path: Path) -> None:
    try:
        path.unlink()
    except FileNotFoundError:
        pass
    except OSError as e:
        raise output_error(path, e) from None


def _clean_temps(root: Path, rels: Iterable[str]) -> None:
    """Delete temp files a killed run left beside the files we are about to write."""
    by_dir: dict[Path, set[str]] = {}
    for rel in rels:
        p = root / rel
        by_dir.setdefault(p.parent, set()).add(p.name)
    for d, names in sorted(by_dir.items()):
        if d.is_dir() and is_within(d, root):
            for name in clean_stale_temps(d, names):
                log.info("removed %s, left by an interrupted run", d / name)
