"""Refuse a collision matrix that cannot fit in memory, before it starts.

The engine evaluates a chunk of samples in slices of at most
:attr:`~setup_assist.collision.engine.Engine.SLICE_CELLS` (sample, shape pair) cells, so the
working set of the sampling no longer grows with the samples per chunk. What remains grows with
the number of link pairs ``P``: the pair tables, the verdicts, the separating-axis cache, and
one witness configuration (8 bytes per joint) for every pair seen colliding. Measured with
``benchmarks/bench_memory.py`` (chains of 100-1,000 links, ``--jobs 1``; peak RSS 168 MB at
20k pairs, 605 MB at 125k, 2.36 GB at 500k with 1,000 joints), the peak stays below

    BASE_BYTES + P x (BYTES_PER_PAIR + BYTES_PER_PAIR_JOINT x joints)
               + workers x (WORKER_BYTES + WORKER_BYTES_PER_PAIR x P)   (--jobs > 1 only)
               + workers x 96 bytes x links x samples per chunk          (batch kinematics)

A robot whose estimate exceeds the memory available (``MemAvailable``, or the process's
address-space limit when lower) is refused with the figures, instead of exhausting the machine
part-way through.
"""

from __future__ import annotations

import resource

from setup_assist.collision.shapes import CollisionSetupError

#: Memory of the process before the matrix, plus one slice's working set [bytes].
BASE_BYTES = 150 << 20
#: Per link pair, in the process that folds the results [bytes].
BYTES_PER_PAIR = 4096
#: Per link pair and joint: witnesses (a 500-link chain: a third of its pairs keep one) [bytes].
BYTES_PER_PAIR_JOINT = 1.5
#: Per worker process (``--jobs`` > 1): interpreter and libraries, and its copy of the pair tables.
WORKER_BYTES = 120 << 20
WORKER_BYTES_PER_PAIR = 1024
#: Batch forward kinematics: 12 float64 per link and sample of a chunk.
BYTES_PER_LINK_SAMPLE = 96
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


def estimate_bytes(n_pairs: int, chunk: int, jobs: int, *, n_dof: int = 0, n_links: int = 0) -> int:
    """Estimated peak memory of a collision matrix run [bytes] (see the module docstring)."""
    p, jobs = int(n_pairs), max(1, int(jobs))
    need = BASE_BYTES + p * (BYTES_PER_PAIR + BYTES_PER_PAIR_JOINT * max(0, int(n_dof)))
    if jobs > 1:
        need += jobs * (WORKER_BYTES + WORKER_BYTES_PER_PAIR * p)
    need += jobs * BYTES_PER_LINK_SAMPLE * max(0, int(n_links)) * max(0, int(chunk))
    return int(need)


def check_pair_budget(
    n_pairs: int, chunk: int, jobs: int, available: int | None = None, *, n_dof: int = 0, n_links: int = 0
) -> None:
    """Raise if the run would need more memory than is available.

    Raises:
        CollisionSetupError: with the pair count, the estimate and what is available.
    """
    avail = available_memory() if available is None else available
    need = estimate_bytes(n_pairs, chunk, jobs, n_dof=n_dof, n_links=n_links)
    if avail is not None and need > avail:
        raise CollisionSetupError(
            f"{n_pairs:,} link pairs would need about {need / GiB:.1f} GiB ({jobs} worker(s), {n_dof} joints), "
            f"but {avail / GiB:.1f} GiB is available; refusing before memory runs out. "
            + ("Use --jobs 1, " if jobs > 1 else "")
            + "give fewer links collision geometry, or run on a machine with more memory"
        )
