"""Decomposition worker process: ``python -m setup_assist.geometry.worker``.

Reads length-prefixed pickled :class:`~setup_assist.geometry.job.MeshJob` objects on stdin,
answers on the original stdout with ``("ready", pid)`` once, then per job ``("pieces",)``
when CoACD is done and ``("done", MeshOutcome)`` / ``("unusable", msg)`` / ``("error", msg)``.
Anything else written to stdout (CoACD's C++ logging) is redirected to stderr so it cannot
corrupt the protocol. Started and killed by :mod:`setup_assist.geometry.pool` only.
"""

from __future__ import annotations

import logging
import os
import pickle
import struct
import sys

_HEADER = struct.Struct("<Q")


def _read_exact(stream, n: int) -> bytes | None:
    chunks, got = [], 0
    while got < n:
        b = stream.read(n - got)
        if not b:
            return None
        chunks.append(b)
        got += len(b)
    return b"".join(chunks)


def main() -> int:
    """Serve jobs until stdin closes."""
    from setup_assist.signals import worker_init

    worker_init()  # Ctrl-C is the parent's business (it kills us); die with the parent
    proto = os.fdopen(os.dup(1), "wb", buffering=0)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    logging.basicConfig(
        level=logging.WARNING, format="%(levelname)s: [decompose worker] %(message)s", stream=sys.stderr
    )

    import coacd  # noqa: F401 - import the heavy modules before announcing readiness
    import manifold3d  # noqa: F401
    import trimesh.proximity  # noqa: F401

    from setup_assist.geometry.job import UnusableMeshError, process_mesh
    from setup_assist.geometry.pool import send_message

    send_message(proto, ("ready", os.getpid()))
    stdin = sys.stdin.buffer
    while True:
        head = _read_exact(stdin, _HEADER.size)
        if head is None:
            return 0
        body = _read_exact(stdin, _HEADER.unpack(head)[0])
        if body is None:
            return 0
        job = pickle.loads(body)  # noqa: S301 - sent by our parent process
        try:
            out = process_mesh(job, on_pieces=lambda: send_message(proto, ("pieces",)))
            send_message(proto, ("done", out))
        except UnusableMeshError as e:
            send_message(proto, ("unusable", str(e)))
        except Exception as e:  # noqa: BLE001 - reported to the parent, which falls back to the hull
            send_message(proto, ("error", f"{type(e).__name__}: {e}"))


if __name__ == "__main__":
    sys.exit(main())
