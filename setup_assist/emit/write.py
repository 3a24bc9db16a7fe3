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
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from setup_assist.emit.render import MANIFEST_NAME
from setup_assist.errors import UsageError
from setup_assist.fileio import dumps_json, sha256_bytes, sha256_file, write_bytes_atomic

log = logging.getLogger(__name__)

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
    """The manifest of a package we generated, or None (absent or unreadable)."""
    from setup_assist.errors import SetupAssistError
    from setup_assist.readers import read_json_file

    p = Path(root) / MANIFEST_NAME
    if not p.is_file():
        return None
    try:
        data = read_json_file(p, what="manifest")
    except SetupAssistError as e:
        log.warning("ignoring unreadable manifest %s", e)
        return None
    if not isinstance(data, dict):
        log.warning("ignoring manifest %s: not a JSON object", p)
        return None
    for key in ("files", "pending_new"):  # {relative path: sha256}, or the manifest is not ours
        v = data.get(key, {})
        if v is not None and not (isinstance(v, dict) and all(isinstance(x, str) for kv in v.items() for x in kv)):
            log.warning("ignoring manifest %s: '%s' is not a mapping of paths to hashes", p, key)
            return None
    return data


def check_output_dir(root: Path) -> None:
    """Refuse an output path that is a file."""
    if root.exists() and not root.is_dir():
        raise UsageError(f"output path {root} exists and is not a directory")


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
        previous: The manifest of the last run (None: nothing here is ours).
        force: Overwrite files the user edited.
        merge_paths: Paths always replaced because their old content was merged in.
    """
    root = Path(root)
    check_output_dir(root)
    prev_files: Mapping[str, str] = (previous or {}).get("files", {}) or {}
    prev_new: Mapping[str, str] = (previous or {}).get("pending_new", {}) or {}
    merge = set(merge_paths)
    actions: list[FileAction] = []
    hashes: dict[str, str] = {}
    pending: dict[str, str] = {}
    for rel in files:
        text = files[rel]
        data = text if isinstance(text, bytes) else text.encode("utf-8")
        h = sha256_bytes(data)
        hashes[rel] = h
        path = root / rel
        if not path.exists():
            write_bytes_atomic(path, data)
            actions.append(FileAction(rel, "created"))
            continue
        cur = sha256_file(path)
        if cur == h:
            actions.append(FileAction(rel, "unchanged"))
        elif rel in merge:
            write_bytes_atomic(path, data)
            actions.append(FileAction(rel, "merged"))
        elif prev_files.get(rel) == cur:
            write_bytes_atomic(path, data)
            actions.append(FileAction(rel, "updated"))
        elif force:
            write_bytes_atomic(path, data)
            actions.append(FileAction(rel, "overwritten"))
        else:
            new_rel = rel + ".new"
            new_path = root / new_rel
            if not new_path.exists() or sha256_file(new_path) != h:
                write_bytes_atomic(new_path, data)
            pending[new_rel] = h
            actions.append(FileAction(rel, "kept", new_rel))
    for rel, h in prev_files.items():
        if rel in files:
            continue
        path = root / rel
        if not path.exists():
            continue
        if sha256_file(path) == h:
            path.unlink()
            actions.append(FileAction(rel, "removed"))
        else:
            actions.append(FileAction(rel, "stale"))
    for rel, h in prev_new.items():
        path = root / rel
        if rel not in pending and path.is_file() and sha256_file(path) == h:
            path.unlink()  # a FILE.new we wrote that is no longer needed
    manifest = dict(manifest)
    manifest["files"] = dict(sorted(hashes.items()))
    manifest["pending_new"] = dict(sorted(pending.items()))
    mpath = root / MANIFEST_NAME
    text = dumps_json(manifest).encode("utf-8")
    if not mpath.is_file() or mpath.stat().st_size != len(text) or mpath.read_bytes() != text:
        write_bytes_atomic(mpath, text)
    return WriteReport(root, tuple(actions), manifest)
