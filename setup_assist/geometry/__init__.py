"""Geometry stage: convex hulls and convex decomposition of collision meshes."""

from setup_assist.geometry.hull import ConvexPiece, convex_hull

__all__ = ["ConvexPiece", "convex_hull"]
