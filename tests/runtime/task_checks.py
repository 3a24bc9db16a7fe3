"""Checks of a pick-and-place solution that share no code with the runtime.

Forward kinematics: yourdfpy on the expanded URDF text. Collisions: python-fcl through
trimesh's CollisionManager on the URDF's collision meshes and primitives (the runtime uses coal
on its own geometry). The ACM: the SRDF's ``disable_collisions`` read with ElementTree.
"""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET

import numpy as np
import trimesh
import yourdfpy
from trimesh.collision import CollisionManager


class IndependentRobot:
    """FK and collision geometry of a URDF, with yourdfpy / trimesh / fcl only."""

    def __init__(self, urdf_xml: str, mesh_paths: dict[str, str], srdf_path: str):
        def handler(fname):
            return mesh_paths.get(fname, fname)

        self.urdf = yourdfpy.URDF.load(io.StringIO(urdf_xml), filename_handler=handler, build_scene_graph=True, load_meshes=False, load_collision_meshes=True, build_collision_scene_graph=True)
        self.geoms: dict[str, list[tuple[trimesh.Trimesh, np.ndarray]]] = {}
        for link in self.urdf.robot.links:
            items = []
            for c in link.collisions:
                g = c.geometry
                Oc = c.origin if c.origin is not None else np.eye(4)
                if g.box is not None:
                    m = trimesh.creation.box(extents=g.box.size)
                elif g.cylinder is not None:
                    m = trimesh.creation.cylinder(radius=g.cylinder.radius, height=g.cylinder.length, sections=32)
                elif g.sphere is not None:
                    m = trimesh.creation.icosphere(radius=g.sphere.radius, subdivisions=2)
                elif g.mesh is not None:
                    m = trimesh.load(handler(g.mesh.filename), force="mesh")
                    if g.mesh.scale is not None:
                        s = np.broadcast_to(np.asarray(g.mesh.scale, dtype=float), (3,))
                        m.apply_transform(np.diag([*s, 1.0]))
                else:
                    continue
                items.append((m, Oc))
            if items:
                self.geoms[link.name] = items
        root = ET.parse(srdf_path).getroot()
        self.disabled = {frozenset((e.get("link1"), e.get("link2"))) for e in root.iter("disable_collisions")}

    def fk(self, cfg: dict[str, float]) -> dict[str, np.ndarray]:
        """``{link: (4, 4)}`` world poses (the URDF root at the origin)."""
        self.urdf.update_cfg({k: v for k, v in cfg.items() if k in self.urdf.actuated_joint_names})
        return {ln.name: self.urdf.get_transform(ln.name) for ln in self.urdf.robot.links}

    def collisions(self, cfg: dict[str, float], world: list[tuple[str, trimesh.Trimesh, np.ndarray]], allowed: set[frozenset]) -> list[tuple[str, str]]:
        """Colliding pairs at ``cfg``: robot–robot not in the SRDF ACM, robot–world, minus ``allowed``.
        World entries are ``(name, mesh, pose)``; world–world pairs are not checked."""
        T = self.fk(cfg)
        if not hasattr(self, "_robot"):  # one manager (BVHs built once); poses updated per state
            self._robot = CollisionManager()
            for ln, items in self.geoms.items():
                for k, (m, _oc) in enumerate(items):
                    self._robot.add_object(f"{ln}#{k}", m, np.eye(4))
            self._world = CollisionManager()
            self._world_names: set[str] = set()
        for ln, items in self.geoms.items():
            for k, (_m, Oc) in enumerate(items):
                self._robot.set_transform(f"{ln}#{k}", T[ln] @ Oc)
        out = []
        hit, names = self._robot.in_collision_internal(return_names=True)
        for a, b in names if hit else ():
            la, lb = a.split("#")[0], b.split("#")[0]
            if la != lb and frozenset((la, lb)) not in self.disabled and frozenset((la, lb)) not in allowed:
                out.append((la, lb))
        if world:
            for name in list(self._world_names):
                if name not in {w[0] for w in world}:
                    self._world.remove_object(name)
                    self._world_names.discard(name)
            for name, m, P in world:
                if name not in self._world_names:
                    self._world.add_object(name, m, P)
                    self._world_names.add(name)
                else:
                    self._world.set_transform(name, P)
            hit, names = self._robot.in_collision_other(self._world, return_names=True)
            for a, b in names if hit else ():
                la = a.split("#")[0]
                if frozenset((la, b)) not in allowed:
                    out.append((la, b))
        return sorted(set(out))


def box_mesh(size) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=size)


def stage_states(stage: dict, joint_names: list[str], step: float = 0.01) -> list[dict[str, float]]:
    """Every state of a stage: its trajectory points densified to ``step`` (rad/m) over the start state."""
    base = dict(stage["start_state"])
    tr = stage.get("trajectory")
    if not tr or not tr["points"]:
        return [base, dict(stage["end_state"])]
    names = tr["joint_names"]
    P = np.array([p["positions"] for p in tr["points"]])
    out = []
    for a, b in zip(P[:-1], P[1:]):
        k = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        for t in np.arange(k) / k:
            s = dict(base)
            s.update(zip(names, a + t * (b - a)))
            out.append(s)
    s = dict(base)
    s.update(zip(names, P[-1]))
    out.append(s)
    return out


def line_deviation(points: np.ndarray) -> float:
    """Largest distance [m] of ``points`` from the segment between the first and the last."""
    a, b = points[0], points[-1]
    d = b - a
    L = float(np.linalg.norm(d))
    if L < 1e-12:
        return float(np.max(np.linalg.norm(points - a, axis=1)))
    u = d / L
    rel = points - a
    t = np.clip(rel @ u, 0, L)
    return float(np.max(np.linalg.norm(rel - t[:, None] * u, axis=1)))
