"""An independent collision check for witnesses: yourdfpy FK + trimesh meshes + python-fcl.

Shares nothing with setup_assist's collision stage (no shapes, engine, backends or FK): the URDF
is parsed by yourdfpy, meshes are read by trimesh, collisions are python-fcl BVH/primitive
queries, as MoveIt checks them.
"""

from __future__ import annotations

import io
from pathlib import Path

import fcl
import numpy as np
import trimesh
import yourdfpy


class IndependentChecker:
    """``collides(cfg, link1, link2)`` on the URDF's collision geometry.

    Args:
        urdf_xml: The (expanded) URDF text.
        resolve: ``resolve(filename) -> Path`` for mesh filenames (``package://``, relative).
    """

    def __init__(self, urdf_xml: str, resolve):
        self.urdf = yourdfpy.URDF.load(
            io.BytesIO(urdf_xml.encode("utf-8")),
            load_meshes=False,
            build_scene_graph=True,
            build_collision_scene_graph=False,
            load_collision_meshes=False,
        )
        self.resolve = resolve
        self._geoms: dict[str, list] = {}

    def _link_geoms(self, link: str) -> list:
        if link not in self._geoms:
            out = []
            for c in self.urdf.link_map[link].collisions:
                g = c.geometry
                origin = np.eye(4) if c.origin is None else np.asarray(c.origin, float)
                if g.box is not None:
                    geom = fcl.Box(*g.box.size)
                elif g.cylinder is not None:
                    geom = fcl.Cylinder(g.cylinder.radius, g.cylinder.length)
                elif g.sphere is not None:
                    geom = fcl.Sphere(g.sphere.radius)
                else:
                    mesh = trimesh.load(str(self.resolve(g.mesh.filename)), force="mesh")
                    scale = (
                        np.ones(3) if g.mesh.scale is None else np.broadcast_to(np.asarray(g.mesh.scale, float), (3,))
                    )
                    v = np.asarray(mesh.vertices, float) * scale
                    f = np.asarray(mesh.faces, np.int64)
                    geom = fcl.BVHModel()
                    geom.beginModel(len(v), len(f))
                    geom.addSubModel(v, f)
                    geom.endModel()
                out.append((geom, origin))
            self._geoms[link] = out
        return self._geoms[link]

    def collides(self, cfg: dict[str, float], link1: str, link2: str) -> bool:
        """Whether any collision element of ``link1`` touches one of ``link2`` at ``cfg``."""
        self.urdf.update_cfg({k: v for k, v in cfg.items() if k in self.urdf.actuated_joint_names})
        base = self.urdf.base_link
        T1 = self.urdf.get_transform(link1, base)
        T2 = self.urdf.get_transform(link2, base)
        req = fcl.CollisionRequest()
        for ga, oa in self._link_geoms(link1):
            Ta = T1 @ oa
            a = fcl.CollisionObject(ga, fcl.Transform(Ta[:3, :3], Ta[:3, 3]))
            for gb, ob in self._link_geoms(link2):
                Tb = T2 @ ob
                b = fcl.CollisionObject(gb, fcl.Transform(Tb[:3, :3], Tb[:3, 3]))
                if fcl.collide(a, b, req, fcl.CollisionResult()) > 0:
                    return True
        return False


def package_resolver(packages: dict[str, Path], base_dir: Path):
    """``package://NAME/rest`` → ``packages[NAME]/rest``; ``file://`` and relative paths from ``base_dir``."""

    def resolve(name: str) -> Path:
        if name.startswith("package://"):
            pkg, _, rest = name[len("package://") :].partition("/")
            return Path(packages[pkg]) / rest
        if name.startswith("file://"):
            return Path(name[len("file://") :])
        p = Path(name)
        return p if p.is_absolute() else base_dir / p

    return resolve
