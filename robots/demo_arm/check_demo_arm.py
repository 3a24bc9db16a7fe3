#!/usr/bin/env python3
"""Sanity checks for the demo_arm description (needs xacro, yourdfpy, trimesh, python-fcl).

    python robots/demo_arm/check_demo_arm.py [--samples N]

For with_gripper:=true, with_gripper:=false and prefix:=left_ it
  * expands urdf/demo_arm.urdf.xacro with the PyPI xacro ($(find demo_arm_description) -> this dir),
  * loads the URDF with yourdfpy (package://demo_arm_description/ -> this dir, relative paths ->
    urdf/), checks every mesh loads with trimesh,
  * checks 0 lies inside every joint range (and the soft limits inside the hard ones),
  * at the zero configuration: every adjacent link pair touches/overlaps, no other pair collides,
  * optionally samples random configurations and prints which link pairs ever collide.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import tempfile
from pathlib import Path

import numpy as np
import trimesh
import xacro
import yourdfpy
from xacro import substitution_args

PKG = Path(__file__).resolve().parent
URDF_DIR = PKG / "urdf"
TOP = URDF_DIR / "demo_arm.urdf.xacro"
PKG_URI = "package://demo_arm_description/"


def _find(pkg: str) -> str:
    if pkg != "demo_arm_description":
        raise KeyError(pkg)
    return str(PKG)


substitution_args._eval_find = _find
if "find" in substitution_args._eval_dict:
    substitution_args._eval_dict["find"] = _find


def expand(mappings: dict[str, str]) -> str:
    doc = xacro.process_file(str(TOP), mappings=dict(mappings))
    return doc.toprettyxml(indent="  ")


def resolve(fname: str) -> str:
    if fname.startswith(PKG_URI):
        return str(PKG / fname[len(PKG_URI) :])
    if fname.startswith("file://"):
        return fname[len("file://") :]
    p = Path(fname)
    return str(p if p.is_absolute() else (URDF_DIR / p).resolve())


def geometry_mesh(geom) -> trimesh.Trimesh:
    if geom.box is not None:
        return trimesh.creation.box(extents=geom.box.size)
    if geom.cylinder is not None:
        return trimesh.creation.cylinder(radius=geom.cylinder.radius, height=geom.cylinder.length, sections=64)
    if geom.sphere is not None:
        return trimesh.creation.icosphere(subdivisions=3, radius=geom.sphere.radius)
    m = trimesh.load(resolve(geom.mesh.filename), force="mesh")
    if geom.mesh.scale is not None:
        s = np.broadcast_to(np.asarray(geom.mesh.scale, dtype=float), (3,))
        m.apply_transform(np.diag([*s, 1.0]))
    return m


def link_meshes(robot: yourdfpy.URDF) -> dict[str, list[trimesh.Trimesh]]:
    """Collision meshes per link, in the link frame."""
    out: dict[str, list[trimesh.Trimesh]] = {}
    for link in robot.robot.links:
        ms = []
        for c in link.collisions:
            m = geometry_mesh(c.geometry)
            assert m.is_watertight and m.volume > 0, (link.name, m.is_watertight, m.volume)
            if c.origin is not None:
                m.apply_transform(c.origin)
            ms.append(m)
        if ms:
            out[link.name] = ms
    return out


def adjacent_pairs(robot: yourdfpy.URDF, geom_links: set[str]) -> set[frozenset[str]]:
    """Parent/child pairs; links without collision geometry pass their parent on (like MoveIt)."""
    parent = {j.child: j.parent for j in robot.robot.joints}
    pairs = set()
    for child in geom_links:
        p = parent.get(child)
        while p is not None and p not in geom_links:
            p = parent.get(p)
        if p is not None:
            pairs.add(frozenset((child, p)))
    return pairs


class Checker:
    def __init__(self, robot: yourdfpy.URDF):
        self.robot = robot
        self.meshes = link_meshes(robot)
        self.mgr = trimesh.collision.CollisionManager()
        for name, ms in self.meshes.items():
            for i, m in enumerate(ms):
                self.mgr.add_object(f"{name}#{i}", m)

    def set_cfg(self, cfg) -> None:
        self.robot.update_cfg(cfg)
        for name, ms in self.meshes.items():
            T = self.robot.get_transform(name)
            for i in range(len(ms)):
                self.mgr.set_transform(f"{name}#{i}", T)

    def colliding(self) -> set[frozenset[str]]:
        _, names = self.mgr.in_collision_internal(return_names=True)
        out = set()
        for a, b in names:
            la, lb = a.split("#")[0], b.split("#")[0]
            if la != lb:
                out.add(frozenset((la, lb)))
        return out

    def pair_distance(self, a: str, b: str) -> float:
        ma, mb = trimesh.collision.CollisionManager(), trimesh.collision.CollisionManager()
        for i, m in enumerate(self.meshes[a]):
            ma.add_object(str(i), m, transform=self.robot.get_transform(a))
        for i, m in enumerate(self.meshes[b]):
            mb.add_object(str(i), m, transform=self.robot.get_transform(b))
        if ma.in_collision_other(mb):
            return 0.0
        return float(ma.min_distance_other(mb))


def check_variant(label: str, mappings: dict[str, str], samples: int) -> bool:
    ok = True
    text = expand(mappings)
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(text)
        urdf_path = f.name
    robot = yourdfpy.URDF.load(
        urdf_path, filename_handler=resolve, build_collision_scene_graph=True, load_collision_meshes=True
    )
    Path(urdf_path).unlink()
    print(f"\n=== {label}: xacro {TOP.name} {' '.join(f'{k}:={v}' for k, v in mappings.items())}")
    print(
        f"robot '{robot.robot.name}', {len(robot.robot.links)} links, {len(robot.robot.joints)} joints, "
        f"actuated {robot.actuated_joint_names}"
    )
    if not robot.validate():
        print("  yourdfpy validate() FAILED")
        ok = False

    # every mesh (visual and collision) loads
    for link in robot.robot.links:
        for kind, elems in (("visual", link.visuals), ("collision", link.collisions)):
            for e in elems:
                if e.origin is None:
                    print(f"  {link.name} {kind}: no <origin>")
                    ok = False
                if e.geometry.mesh is not None:
                    m = trimesh.load(resolve(e.geometry.mesh.filename), force="mesh")
                    assert len(m.faces) > 0

    # joint limits
    for j in robot.robot.joints:
        if j.type in ("revolute", "prismatic"):
            lo, hi = j.limit.lower, j.limit.upper
            if not (lo <= 0.0 <= hi):
                print(f"  {j.name}: 0 outside [{lo}, {hi}]")
                ok = False
            sc = j.safety_controller
            if sc is not None and not (lo <= sc.soft_lower_limit <= 0.0 <= sc.soft_upper_limit <= hi):
                print(f"  {j.name}: soft limits not inside hard limits")
                ok = False

    chk = Checker(robot)
    links = sorted(chk.meshes)
    adj = adjacent_pairs(robot, set(links))
    chk.set_cfg(np.zeros(robot.num_actuated_joints))
    colliding = chk.colliding()
    tool = "tcp" if "tcp" in robot.link_map or any(n.endswith("tcp") for n in robot.link_map) else "tool0"
    tool = next(n for n in robot.link_map if n.endswith(tool))
    print(f"zero config: {tool} at {np.round(robot.get_transform(tool)[:3, 3], 4).tolist()}")
    print("adjacent pairs at zero:")
    for pair in sorted(adj, key=sorted):
        a, b = sorted(pair)
        hit = pair in colliding
        state = "touching" if hit else f"NOT touching (d={chk.pair_distance(a, b):.4f})"
        print(f"  {a:24s} {b:24s} {state}")
        ok &= hit
    bad = colliding - adj
    closest = sorted(
        (chk.pair_distance(*sorted(p)), sorted(p))
        for p in map(frozenset, itertools.combinations(links, 2))
        if p not in adj
    )
    print("closest non-adjacent pairs at zero:")
    for d, (a, b) in closest[:5]:
        print(f"  {a:24s} {b:24s} d={d:.4f}")
    if bad:
        print(f"  NON-ADJACENT COLLISIONS at zero: {sorted(map(sorted, bad))}")
        ok = False

    if samples:
        rng = np.random.default_rng(0)
        lo = np.array(
            [
                j.limit.lower
                if j.limit is not None and j.limit.lower is not None and j.type != "continuous"
                else -np.pi
                for j in robot._actuated_joints
            ]
        )
        hi = np.array(
            [
                j.limit.upper if j.limit is not None and j.limit.upper is not None and j.type != "continuous" else np.pi
                for j in robot._actuated_joints
            ]
        )
        counts: dict[frozenset[str], int] = {}
        for _ in range(samples):
            chk.set_cfg(rng.uniform(lo, hi))
            for p in chk.colliding():
                counts[p] = counts.get(p, 0) + 1
        pairs = list(map(frozenset, itertools.combinations(links, 2)))
        print(f"random sampling ({samples} configs), collision frequency per pair:")
        never = []
        for p in sorted(pairs, key=lambda p: (-counts.get(p, 0), sorted(p))):
            n = counts.get(p, 0)
            if n:
                a, b = sorted(p)
                print(f"  {a:24s} {b:24s} {100.0 * n / samples:6.2f}%{'  (adjacent)' if p in adj else ''}")
            else:
                never.append("/".join(sorted(p)))
        print(f"  never: {len(never)} pairs: {', '.join(never)}")
    print(f"{label}: {'OK' if ok else 'FAILED'}")
    return ok


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=0)
    a = ap.parse_args()
    ok = True
    ok &= check_variant("with gripper", {"with_gripper": "true"}, a.samples)
    ok &= check_variant("without gripper", {"with_gripper": "false"}, a.samples)
    ok &= check_variant("prefixed", {"prefix": "left_"}, 0)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
