"""Collision stage: the self-collision matrix (ACM) and the collision checker other stages reuse.

* :func:`compute_collision_matrix` → :class:`CollisionMatrix` (MoveIt's Adjacent / Default /
  Always / Never, reproducible, with statistics).
* :func:`build_checker` → :class:`Checker` (batch and single-configuration collision queries
  for the audit and the planner runtime).
"""

from setup_assist.collision.adjacency import adjacent_pairs, connection_graph
from setup_assist.collision.backends import BACKENDS, CONTACT_TOLERANCE
from setup_assist.collision.checker import Checker, CheckerOptions, PairDistance, WorldObject, build_checker
from setup_assist.collision.matrix import (
    CollisionMatrix,
    CollisionOptions,
    PairResult,
    compute_collision_matrix,
    p_upper_95,
)
from setup_assist.collision.shapes import GEOMETRY_MODES, CollisionSetupError

__all__ = [
    "BACKENDS",
    "CONTACT_TOLERANCE",
    "GEOMETRY_MODES",
    "Checker",
    "CheckerOptions",
    "CollisionMatrix",
    "CollisionOptions",
    "CollisionSetupError",
    "PairDistance",
    "PairResult",
    "WorldObject",
    "adjacent_pairs",
    "build_checker",
    "compute_collision_matrix",
    "connection_graph",
    "p_upper_95",
]
