"""Refuse a collision matrix that cannot fit in memory, before it starts.

The main phase evaluates every still-active shape pair on a chunk of samples at a time, in each
worker process; its peak memory grows with ``pairs × samples per chunk × workers``. Measured on
chains of 200 and 500 links (20k and 125k pairs, ``benchmarks/bench_hostile.py``-style runs):
about 30-50 bytes per pair and sample, on top of a few hundred MB for the interpreter and
libraries. A robot whose estimate exceeds the memory available (``MemAvailable``, or the
process's address-space limit when lower) is refused with the figures, instead of exhausting the
machine part-way through.
"""

from __future__ import annotations

import resource

from setup_assist.collision.shapes import CollisionSetupError

#: Estimated peak bytes per (shape pair × sample of a chunk × worker).
BYTES_PER_PAIR_SAMPLE = 40
#: Estimated memory of the process before the matrix (interpreter, numpy, coal, the model) [bytes].
BASE_BYTES = 300 << 20
GiB = 1 << 30


def available_memory() -> int | None:
    """Bytes this process may still use: ``MemAvailable`` (Linux), or the ``RLIMIT_AS`` soft limit if lower."""
    avail = None
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError):
        pass
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY and soft > 0:
        avail = soft if avail is None else min(avail, soft)
    return avail


def estimate_bytes(n_pairs: int, chunk: int, jobs: int) -> int:
    """Estimated peak memory of a collision matrix run [bytes]."""
    return BASE_BYTES + BYTES_PER_PAIR_SAMPLE * int(n_pairs) * int(chunk) * max(1, int(jobs))


def check_pair_budget(n_pairs: int, chunk: int, jobs: int, available: int | None = None) -> None:
    """Raise if the run would need more memory than is available.

    Raises:
        CollisionSetupError: with the pair count, the estimate and what is available.
    """
    avail = available_memory() if available is None else available
    need = estimate_bytes(n_pairs, chunk, jobs)
    if avail is not None and need > avail:
        raise CollisionSetupError(
            f"{n_pairs:,} link pairs would need about {need / GiB:.1f} GiB ({jobs} worker(s), chunks of {chunk} "
            f"samples), but {avail / GiB:.1f} GiB is available; refusing before memory runs out. "
            + ("Use --jobs 1, " if jobs > 1 else "")
            + "give fewer links collision geometry, or run on a machine with more memory"
        )
