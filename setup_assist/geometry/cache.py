"""On-disk cache of mesh decompositions, keyed by mesh content + options + CoACD version.

One ``.npz`` file per key (``<dir>/decompose/<key[:2]>/<key>.npz``) holding the pieces and a
JSON ``meta`` record. Files are written atomically (temp file + rename), so several
processes can share a cache directory: a reader sees a complete entry or none, and two
writers of the same key write identical content.
"""

from __future__ import annotations

import io
import json
import logging
import os
from pathlib import Path

import numpy as np

from setup_assist.fileio import dumps_json, write_bytes_atomic
from setup_assist.geometry.fidelity import Fidelity
from setup_assist.geometry.hull import ConvexPiece
from setup_assist.geometry.job import MeshOutcome
from setup_assist.model.types import frozen_array

log = logging.getLogger(__name__)

#: Bump when the cached content or its meaning changes.
CACHE_FORMAT = 1


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/setup_assist`` (``~/.cache/setup_assist`` when unset)."""
    base = os.environ.get("XDG_CACHE_HOME")
    root = Path(base) if base else Path.home() / ".cache"
    return root / "setup_assist"


class DecompositionCache:
    """Cache of :class:`MeshOutcome` by key.

    Args:
        directory: Cache root (``decompose/`` is created inside it).
    """

    def __init__(self, directory: str | Path):
        self.root = Path(directory) / "decompose"

    def path(self, key: str) -> Path:
        """File of ``key``."""
        return self.root / key[:2] / f"{key}.npz"

    def get(self, key: str) -> MeshOutcome | None:
        """The cached outcome, or None (missing or unreadable: a corrupt entry is a miss)."""
        p = self.path(key)
        if not p.is_file():
            return None
        try:
            with np.load(p, allow_pickle=False) as z:
                meta = json.loads(bytes(z["meta"]).decode("utf-8"))
                if meta.get("key") != key or meta.get("format") != CACHE_FORMAT:
                    return None
                pieces = tuple(
                    ConvexPiece(frozen_array(z[f"v{i}"]), frozen_array(z[f"f{i}"], np.int64))
                    for i in range(int(meta["n_pieces"]))
                )
            return MeshOutcome(
                method=meta["method"],
                pieces=pieces,
                fallback=meta["fallback"],
                fallback_kind=meta["fallback_kind"],
                notes=tuple(tuple(n) for n in meta["notes"]),  # type: ignore[misc]
                faces=int(meta["faces"]),
                faces_decomposed=meta["faces_decomposed"],
                watertight=bool(meta["watertight"]),
                fidelity=Fidelity.from_dict(meta["fidelity"]),
                coacd_s=float(meta["coacd_s"]),
                budget_s=meta["budget_s"],
            )
        except Exception as e:  # noqa: BLE001 - any damage to an entry means "recompute"
            log.warning("ignoring unreadable cache entry %s: %s", p, e)
            return None

    def put(self, key: str, outcome: MeshOutcome) -> None:
        """Store ``outcome`` under ``key`` (atomic; a failure to write only logs a warning)."""
        meta = {
            "format": CACHE_FORMAT,
            "key": key,
            "method": outcome.method,
            "n_pieces": len(outcome.pieces),
            "fallback": outcome.fallback,
            "fallback_kind": outcome.fallback_kind,
            "notes": [list(n) for n in outcome.notes],
            "faces": outcome.faces,
            "faces_decomposed": outcome.faces_decomposed,
            "watertight": outcome.watertight,
            "fidelity": outcome.fidelity.to_dict(),
            "coacd_s": outcome.coacd_s,
            "budget_s": outcome.budget_s,
        }
        arrays: dict[str, np.ndarray] = {"meta": np.frombuffer(dumps_json(meta).encode("utf-8"), dtype=np.uint8)}
        for i, p in enumerate(outcome.pieces):
            arrays[f"v{i}"] = np.asarray(p.vertices, dtype=np.float64)
            arrays[f"f{i}"] = np.asarray(p.faces, dtype=np.int64)
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        try:
            write_bytes_atomic(self.path(key), buf.getvalue())
        except OSError as e:
            log.warning("cannot write decomposition cache entry %s: %s", self.path(key), e)
