"""Progress reporting: the library takes a callback; the CLI turns it into a bar on a TTY."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

#: ``callback(done, total)``; called from the main process only.
ProgressCallback = Callable[[int, int], None]


@contextmanager
def progress_bar(desc: str, *, enabled: bool = True, unit: str = "it") -> Iterator[ProgressCallback | None]:
    """Yield a :data:`ProgressCallback` drawing a tqdm bar on stderr, or None.

    The bar is shown only when ``enabled`` and stderr is a terminal, so pipes, CI logs and
    ``--quiet`` stay clean.
    """
    if not enabled or not sys.stderr.isatty():
        yield None
        return
    from tqdm import tqdm

    bar = tqdm(desc=desc, unit=unit, unit_scale=True, leave=False, file=sys.stderr, dynamic_ncols=True)

    def update(done: int, total: int) -> None:
        if bar.total != total:
            bar.total = total
        bar.n = done
        bar.refresh()

    try:
        yield update
    finally:
        bar.close()
