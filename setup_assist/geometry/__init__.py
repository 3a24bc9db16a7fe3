"""Geometry stage: convex hulls and convex decomposition of collision meshes.

``decompose_robot(model, DecomposeOptions(...))`` gives convex pieces per mesh collision
element with a fidelity report; ``write_decomposition`` / ``load_decomposition`` store and
read them (``setup-assist decompose ROBOT -o DIR``).
"""

from setup_assist.geometry.decompose import (
    DecomposeOptions,
    DecompositionResult,
    ElementReport,
    decompose_robot,
    mesh_elements,
)
from setup_assist.geometry.errors import DecompositionError
from setup_assist.geometry.export import load_decomposition, write_decomposition
from setup_assist.geometry.hull import ConvexPiece, convex_hull

__all__ = [
    "ConvexPiece",
    "DecomposeOptions",
    "DecompositionError",
    "DecompositionResult",
    "ElementReport",
    "convex_hull",
    "decompose_robot",
    "load_decomposition",
    "mesh_elements",
    "write_decomposition",
]
