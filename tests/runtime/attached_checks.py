"""An independent geometry check for attached-object tests: yourdfpy forward kinematics,
trimesh meshes, python-fcl queries. Shares no code with setup_assist's model or collision stage."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

#: The SRDF's hand group as MoveIt's panda_moveit_config has it (the fixture's is one joint).
HAND_GROUP = """<group name="hand">
        <link name="panda_hand"/>
        <link name="panda_leftfinger"/>
        <link name="panda_rightfinger"/>
        <joint name="panda_finger_joint1"/>
    </group>"""


def hand_package(dst: Path, panda_erd) -> Path:
    """The hand-made panda package with a MoveIt-style hand group (links hand + fingers); its end
    effector hangs on panda_link8 (parent group arm)."""
    from pkgtools import edit_re, write_panda_package

    pkg = write_panda_package(dst, panda_erd.srdf)
    edit_re(pkg / "config" / "panda.srdf", r'<group name="hand">.*?</group>', HAND_GROUP)
    return pkg


class Independent:
    """yourdfpy FK + python-fcl on the URDF's collision geometry, plus extra boxes."""

    def __init__(self, pm, panda_erd):
        import yourdfpy

        self.urdf = yourdfpy.URDF.load(
            io.BytesIO(pm.model.urdf_xml.encode()), load_meshes=False, build_collision_scene_graph=False,
            load_collision_meshes=False,
        )
        self.share = panda_erd.share / "example-robot-data"
        self.names = pm.model.active_joint_names
        self._geoms: dict[str, list] = {}

    def link_pose(self, q, link: str) -> np.ndarray:
        cfg = {n: float(v) for n, v in zip(self.names, q) if n in self.urdf.actuated_joint_names}
        self.urdf.update_cfg(cfg)
        return np.asarray(self.urdf.get_transform(link, self.urdf.base_link), dtype=float)

    def _link_geoms(self, link: str) -> list:
        import fcl
        import trimesh

        if link not in self._geoms:
            out = []
            for c in self.urdf.link_map[link].collisions:
                origin = np.eye(4) if c.origin is None else np.asarray(c.origin, float)
                geo = c.geometry
                if geo.box is not None:
                    g = fcl.Box(*geo.box.size)
                elif geo.cylinder is not None:
                    g = fcl.Cylinder(geo.cylinder.radius, geo.cylinder.length)
                elif geo.sphere is not None:
                    g = fcl.Sphere(geo.sphere.radius)
                else:
                    fn = geo.mesh.filename
                    assert fn.startswith("package://example-robot-data/"), fn
                    mesh = trimesh.load(str(self.share / fn[len("package://example-robot-data/"):]), force="mesh")
                    g = fcl.BVHModel()
                    g.beginModel(len(mesh.vertices), len(mesh.faces))
                    g.addSubModel(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64))
                    g.endModel()
                out.append((g, origin))
            self._geoms[link] = out
        return self._geoms[link]

    @staticmethod
    def _box(size, T):
        import fcl

        return fcl.CollisionObject(fcl.Box(*size), fcl.Transform(T[:3, :3], T[:3, 3]))

    def box_hits_link(self, size, T_box: np.ndarray, q, link: str) -> bool:
        import fcl

        T_link = self.link_pose(q, link)
        a = self._box(size, T_box)
        for g, origin in self._link_geoms(link):
            T = T_link @ origin
            b = fcl.CollisionObject(g, fcl.Transform(T[:3, :3], T[:3, 3]))
            if fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0:
                return True
        return False

    def boxes_collide(self, size_a, Ta, size_b, Tb) -> bool:
        import fcl

        a, b = self._box(size_a, Ta), self._box(size_b, Tb)
        return fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult()) > 0
