"""The targeted search: find a configuration where two given links touch.

Uniform sampling misses rare collisions; this search follows a pair's signed distance downhill
over only the joints between the two links. Two callers share it, so that they agree by
construction: the collision matrix's post-pass (:mod:`setup_assist.collision.safety`) falsifies
every Never candidate with it before writing Never, and ``setup-assist audit``
(:mod:`setup_assist.audit`) searches an existing SRDF's entries with it.

Modules, bottom up: :mod:`.types` (options, task, outcome, contact), :mod:`.kinpath` (the path
kinematics and the distance gradient), :mod:`.minimize` (the box-constrained minimiser, which
knows nothing about robots), :mod:`.checking` (the collision stage's checker seen pair by pair,
pose-based distances), :mod:`.searcher` (one pair: search, then verify on the meshes),
:mod:`.remote` (the same on an executor's workers), :mod:`.run` (many pairs: inline, forked or
remote) and :mod:`.falsify` (the matrix's Never candidates).

The package sits in the collision layer, above its engine and checker and below its post-pass:
it uses nothing of ``setup_assist.collision`` but :mod:`~setup_assist.collision.checker` and
:mod:`~setup_assist.collision.backends`, and nothing above the collision layer (see docs/design.md).
"""

from setup_assist.collision.search.checking import LazyChecker, PairChecker, PairDistance, make_checker
from setup_assist.collision.search.falsify import Falsification, falsify_pairs
from setup_assist.collision.search.kinpath import PairPath, pair_path, path_forward
from setup_assist.collision.search.minimize import SearchResult, minimize_signed_distance
from setup_assist.collision.search.run import run_searches
from setup_assist.collision.search.searcher import PairSearcher, make_searcher, pair_rng
from setup_assist.collision.search.types import Contact, Outcome, SearchOptions, Task

__all__ = [
    "Contact",
    "Falsification",
    "LazyChecker",
    "Outcome",
    "PairChecker",
    "PairDistance",
    "PairPath",
    "PairSearcher",
    "SearchOptions",
    "SearchResult",
    "Task",
    "falsify_pairs",
    "make_checker",
    "make_searcher",
    "minimize_signed_distance",
    "pair_path",
    "pair_rng",
    "path_forward",
    "run_searches",
]
