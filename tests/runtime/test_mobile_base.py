"""A planar virtual joint in a planning group: tiago (example-robot-data) drives around a pillar.

The package is generated with a planar virtual joint (the spec), then its SRDF gets a group of
the base and the arm, and joint_limits.yaml the base variables' limits (MoveIt's planar joint
has none, so TOTG needs them). The plan's base poses (multi_dof_joint_trajectory) and arm joints
are checked against the pillar independently: yourdfpy forward kinematics from the output base
pose, every collision mesh of the URDF against the box with python-fcl.
"""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

import numpy as np
import pytest

# one worker builds the module's tiago package (a 13 s generate) for all its tests
pytestmark = pytest.mark.xdist_group("tiago_pkg")

PILLAR = (0.3, 0.3, 2.0)  # box at the origin, standing on the floor
TUCK = {
    "torso_lift_joint": 0.2, "arm_1_joint": 0.2, "arm_2_joint": -1.34, "arm_3_joint": -0.2, "arm_4_joint": 1.94,
    "arm_5_joint": -1.57, "arm_6_joint": 1.37, "arm_7_joint": 0.0,
}  # fmt: skip
GOAL = {"virtual_joint/x": 0.8, "virtual_joint/theta": 0.5, "arm_1_joint": 0.07, "arm_7_joint": 1.0}
SPEC = """version: 1
package: {name: tiago_moveit_config}
virtual_joints:
  virtual_joint: {type: planar, parent_frame: odom, child_link: base_footprint}
groups:
  arm:
    chain: {base: torso_lift_link, tip: arm_tool_link}
"""
BASE_LIMITS = "".join(
    f"  virtual_joint/{v}: {{has_velocity_limits: true, max_velocity: 0.5, has_acceleration_limits: true, max_acceleration: 0.5}}\n"
    for v in ("x", "y", "theta")
)


@pytest.fixture(scope="module")
def tiago_pkg(tmp_path_factory, erd):
    from setup_assist.cli import main

    r = erd("tiago")
    d = tmp_path_factory.mktemp("tiago")
    (d / "spec.yaml").write_text(SPEC)
    out = d / "tiago_moveit_config"
    pp = [a for p in r.package_paths for a in ("--package-path", p)]
    args = ["generate", str(r.urdf), "-o", str(out), "--spec", str(d / "spec.yaml"), "--samples", "300", "--jobs", "1", "-q"]
    assert main([*args, *pp]) == 0
    srdf = out / "config" / "tiago.srdf"
    text = srdf.read_text()
    assert '<virtual_joint name="virtual_joint" type="planar"' in text
    srdf.write_text(
        text.replace(
            '<group name="arm">',
            '<group name="base_arm">\n        <joint name="virtual_joint"/>\n'
            '        <chain base_link="torso_lift_link" tip_link="arm_tool_link"/>\n    </group>\n'
            '    <group_state name="parked" group="base_arm">\n        <joint name="virtual_joint" value="-0.8 0.25 1.5"/>\n'
            + "".join(f'        <joint name="arm_{i}_joint" value="{TUCK[f"arm_{i}_joint"]}"/>\n' for i in range(1, 8))
            + '    </group_state>\n    <group name="arm">',
            1,
        )
    )
    with (out / "config" / "kinematics.yaml").open("a") as f:
        f.write("base_arm:\n  kinematics_solver: kdl_kinematics_plugin/KDLKinematicsPlugin\n  kinematics_solver_timeout: 0.05\n")
    jl = out / "config" / "joint_limits.yaml"
    jl.write_text(re.sub(r"^joint_limits:\n", "joint_limits:\n" + BASE_LIMITS, jl.read_text(), count=1, flags=re.M))
    return out, r


def _plan(pkg, r, tmp_path, *extra):
    from setup_assist.cli import main

    scene = tmp_path / "pillar.yaml"
    scene.write_text(f"- {{name: pillar, type: box, size: {list(PILLAR)}, pose: [0, 0, {PILLAR[2] / 2}, 0, 0, 0, 1]}}\n")
    out = tmp_path / "plan.json"
    start = ",".join(f"{k}={v}" for k, v in {"virtual_joint/x": -0.8, **TUCK}.items())
    goal = ",".join(f"{k}={v}" for k, v in GOAL.items())
    pp = [a for p in r.package_paths for a in ("--package-path", p)]
    code = main(
        ["plan", str(pkg), *pp, "--group", "base_arm", "--start-joints", start, "--goal-joints", goal,
         "--scene", str(scene), "--json", str(out), "-q", *extra]
    )  # fmt: skip
    return code, json.loads(out.read_text()) if out.exists() else None


class _Independent:
    """yourdfpy FK below base_footprint, python-fcl for every collision element against the pillar."""

    def __init__(self, urdf_xml: str, share):
        import fcl
        import trimesh
        import yourdfpy

        self.u = yourdfpy.URDF.load(
            io.BytesIO(urdf_xml.encode()), load_meshes=False, build_scene_graph=True,
            build_collision_scene_graph=False, load_collision_meshes=False,
        )  # fmt: skip
        self.geoms = []
        for link in self.u.link_map.values():
            for c in link.collisions:
                g = c.geometry
                if g.mesh is not None:
                    path = share / g.mesh.filename.replace("package://", "")
                    m = trimesh.load(str(path), force="mesh")
                    geom = fcl.BVHModel()
                    geom.beginModel(len(m.vertices), len(m.faces))
                    geom.addSubModel(np.asarray(m.vertices, float), np.asarray(m.faces, np.int64))
                    geom.endModel()
                elif g.box is not None:
                    geom = fcl.Box(*g.box.size)
                elif g.cylinder is not None:
                    geom = fcl.Cylinder(g.cylinder.radius, g.cylinder.length)
                else:
                    geom = fcl.Sphere(g.sphere.radius)
                self.geoms.append((link.name, geom, np.eye(4) if c.origin is None else np.asarray(c.origin, float)))
        self.box = fcl.CollisionObject(fcl.Box(*PILLAR), fcl.Transform(np.eye(3), np.array([0, 0, PILLAR[2] / 2])))
        self.fcl = fcl
        # the joints parents first, for link_poses
        self._joints, known, rest = [], {self.u.base_link}, list(self.u.robot.joints)
        while rest:
            ready = [j for j in rest if j.parent in known]
            assert ready, "the URDF's joints do not form a tree below its root"
            self._joints += ready
            known |= {j.child for j in ready}
            rest = [j for j in rest if j.child not in known]

    def link_poses(self, joints: dict) -> dict[str, np.ndarray]:
        """Every link's pose in the URDF root frame: yourdfpy's joint transforms (``update_cfg`` sets
        the configuration, mimic joints included), chained down the tree once, not once per link."""
        self.u.update_cfg({k: v for k, v in joints.items() if k in self.u.actuated_joint_names})
        T = {self.u.base_link: np.eye(4)}
        for j in self._joints:
            T[j.child] = T[j.parent] @ self.u._forward_kinematics_joint(j)[0]
        return T

    def hits(self, base: np.ndarray, joints: dict) -> list[str]:
        fcl = self.fcl
        L = self.link_poses(joints)
        Tb = base @ np.linalg.inv(L["base_footprint"])
        out = []
        for name, geom, origin in self.geoms:
            T = Tb @ L[name] @ origin
            o = fcl.CollisionObject(geom, fcl.Transform(T[:3, :3], T[:3, 3]))
            if fcl.collide(o, self.box, fcl.CollisionRequest(), fcl.CollisionResult()) > 0:
                out.append(name)
        return out


def _base_poses(d) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    out = []
    for p in d["multi_dof_joint_trajectory"]["points"]:
        (tf,) = p["transforms"]
        T = np.eye(4)
        t, q = tf["translation"], tf["rotation"]
        T[:3, 3] = (t["x"], t["y"], t["z"])
        T[:3, :3] = Rotation.from_quat([q["x"], q["y"], q["z"], q["w"]]).as_matrix()
        out.append(T)
    return np.array(out)


def test_base_and_arm_around_a_pillar(tiago_pkg, tmp_path):
    from setup_assist.model import load_robot
    from setup_assist.model.load import LoadOptions

    pkg, r = tiago_pkg
    code, d = _plan(pkg, r, tmp_path)
    assert code == 0 and d["success"], d and d["message"]
    mdt = d["multi_dof_joint_trajectory"]
    assert mdt["joint_names"] == ["virtual_joint"]
    assert d["joint_names"] == [f"arm_{i}_joint" for i in range(1, 8)]
    B = _base_poses(d)
    assert len(B) == len(d["points"]) > 10
    assert np.allclose(B[0][:3, 3], (-0.8, 0, 0), atol=1e-6) and np.allclose(B[-1][:3, 3], (0.8, 0, 0), atol=1e-6)
    assert abs(np.arctan2(B[-1][1, 0], B[-1][0, 0]) - 0.5) < 1e-6
    assert np.all(np.abs(B[:, 2, 3]) < 1e-12)  # planar: on the floor
    assert [p["time_from_start"] for p in mdt["points"]] == [p["time_from_start"] for p in d["points"]]
    # the base went around the pillar: not on the straight line through it
    assert np.max(np.abs(B[:, 1, 3])) > 0.3
    # arm at the goal
    last = dict(zip(d["joint_names"], d["points"][-1]["positions"]))
    assert last["arm_7_joint"] == pytest.approx(1.0) and last["arm_1_joint"] == pytest.approx(0.07)
    # independent collision check of every output point against the pillar
    model = load_robot(r.urdf, LoadOptions(package_paths=r.package_paths, load_meshes=False))
    ind = _Independent(model.urdf_xml, Path(r.package_paths[0]))
    # the chained link poses are yourdfpy's own scene-graph transforms (checked at the middle point)
    p = d["points"][len(B) // 2]
    L = ind.link_poses({**TUCK, **dict(zip(d["joint_names"], p["positions"]))})
    for name, _, _ in ind.geoms:
        assert np.allclose(L[name], ind.u.get_transform(name, ind.u.base_link), atol=1e-12), name
    for T, p in zip(B, d["points"]):
        joints = {**TUCK, **dict(zip(d["joint_names"], p["positions"]))}
        assert not ind.hits(T, joints), (T[:3, 3], ind.hits(T, joints))
    # the check can fail: halfway along the straight line the robot is inside the pillar
    mid = np.eye(4)
    assert ind.hits(mid, TUCK)
    # base velocities as twists
    v = mdt["points"][len(B) // 2]["velocities"][0]
    assert set(v) == {"linear", "angular"} and v["linear"]["z"] == 0.0


def test_workspace_bounds_the_base(tiago_pkg, tmp_path, capsys):
    pkg, r = tiago_pkg
    code, d = _plan(pkg, r, tmp_path, "--workspace=-0.5,-1,-1,1,1,1")
    assert code == 1 and d is None  # refused before planning: the start x = -0.8 is outside
    err = capsys.readouterr().err
    assert "start virtual_joint/x = -0.8 is outside the workspace [-0.5, 1]" in err
    code, _ = _plan(pkg, r, tmp_path, "--workspace=1,2,3")
    assert code == 2 and "--workspace" in capsys.readouterr().err


def test_named_base_pose(tiago_pkg):
    """A group_state sets the planar joint as MoveIt writes it: value="x y theta"."""
    from setup_assist.runtime import PackageOptions, load_planning_model

    pkg, r = tiago_pkg
    pm = load_planning_model(pkg, PackageOptions(package_paths=r.package_paths), load_meshes=False)
    assert pm.model.root_link == "odom" and pm.group("arm").variables == tuple(f"arm_{i}_joint" for i in range(1, 8))
    q = pm.named_state("base_arm", "parked")
    names = pm.model.active_joint_names
    assert [q[names.index(f"virtual_joint/{v}")] for v in ("x", "y", "theta")] == [-0.8, 0.25, 1.5]
    T = pm.kin.forward(q)[pm.model.link_index("base_footprint")]
    assert np.allclose(T[:3, 3], (-0.8, 0.25, 0)) and np.isclose(np.arctan2(T[1, 0], T[0, 0]), 1.5)


def test_pilz_sequence_moves_the_base(tiago_pkg, tmp_path):
    """Pilz PTP items of the base group: the base poses are in each planned trajectory."""
    from setup_assist.cli import main

    pkg, r = tiago_pkg
    tuck = ", ".join(f"{k}: {v}" for k, v in TUCK.items() if k.startswith("arm_"))
    seq = tmp_path / "seq.yaml"
    seq.write_text(
        "group: base_arm\nitems:\n"
        f"  - {{planner_id: PTP, goal: {{virtual_joint/x: 0.3, {tuck}}}}}\n"
        f"  - {{planner_id: PTP, goal: {{virtual_joint/x: 0.3, virtual_joint/y: -0.4, virtual_joint/theta: -1.0, {tuck}}}}}\n"
    )
    start = ",".join(f"{k}={v}" for k, v in TUCK.items())
    out = tmp_path / "seq.json"
    pp = [a for p in r.package_paths for a in ("--package-path", p)]
    assert main(["plan", str(pkg), *pp, "--sequence", str(seq), "--start-joints", start, "--json", str(out), "-q"]) == 0
    (tr,) = json.loads(out.read_text())["planned_trajectories"]
    m = tr["multi_dof_joint_trajectory"]
    assert m["joint_names"] == ["virtual_joint"] and "virtual_joint/x" not in tr["joint_names"]
    first, last = m["points"][0]["transforms"][0], m["points"][-1]["transforms"][0]
    assert first["translation"] == {"x": 0.0, "y": 0.0, "z": 0.0}
    assert last["translation"]["x"] == pytest.approx(0.3) and last["translation"]["y"] == pytest.approx(-0.4)
    assert 2 * np.arctan2(last["rotation"]["z"], last["rotation"]["w"]) == pytest.approx(-1.0)


def test_base_turns_the_short_way(tiago_pkg, tmp_path):
    """theta 3.0 -> -3.0 turns 0.28 rad across ±π (MoveIt's SE(2) interpolation), not 6 rad back."""
    from setup_assist.cli import main

    pkg, r = tiago_pkg
    start = ",".join(f"{k}={v}" for k, v in {"virtual_joint/theta": 3.0, **TUCK}.items())
    out = tmp_path / "turn.json"
    pp = [a for p in r.package_paths for a in ("--package-path", p)]
    assert main(["plan", str(pkg), *pp, "--group", "base_arm", "--start-joints", start,
                 "--goal-joints", "virtual_joint/theta=-3.0", "--json", str(out), "-q"]) == 0  # fmt: skip
    B = _base_poses(json.loads(out.read_text()))
    yaw = np.unwrap(np.arctan2(B[:, 1, 0], B[:, 0, 0]))
    assert yaw[0] == pytest.approx(3.0) and yaw[-1] == pytest.approx(3.0 + (2 * np.pi - 6.0))
    assert np.all(np.diff(yaw) >= -1e-9)  # straight through +π


def test_pilz_lin_of_base_and_arm(tiago_pkg, tmp_path):
    """LIN of the arm's tip for the base group: the straight line is kept with the base moving
    (checked with yourdfpy below the output base poses)."""
    import yourdfpy

    from setup_assist.cli import main
    from setup_assist.model import load_robot
    from setup_assist.model.load import LoadOptions

    pkg, r = tiago_pkg
    model = load_robot(r.urdf, LoadOptions(package_paths=r.package_paths, load_meshes=False))
    u = yourdfpy.URDF.load(io.BytesIO(model.urdf_xml.encode()), load_meshes=False, build_collision_scene_graph=False, load_collision_meshes=False)

    def tip(T, joints):
        u.update_cfg({k: v for k, v in joints.items() if k in u.actuated_joint_names})
        return (T @ np.linalg.inv(u.get_transform("base_footprint", u.base_link)) @ u.get_transform("arm_tool_link", u.base_link))[:3, 3]

    p0 = tip(np.eye(4), TUCK)
    goal = [p0[0] + 0.3, p0[1], p0[2], *_tip_quat(u, TUCK)]
    start = ",".join(f"{k}={v}" for k, v in TUCK.items())
    out = tmp_path / "lin.json"
    pp = [a for p in r.package_paths for a in ("--package-path", p)]
    assert main(["plan", str(pkg), *pp, "--group", "base_arm", "--start-joints", start, "--pipeline", "pilz", "--planner", "LIN",
                 "--goal-pose", ",".join(map(str, goal)), "--velocity-scaling", "0.2", "--acceleration-scaling", "0.2",
                 "--json", str(out), "-q"]) == 0  # fmt: skip
    d = json.loads(out.read_text())
    B = _base_poses(d)
    P = np.array([tip(T, {**TUCK, **dict(zip(d["joint_names"], p["positions"]))}) for T, p in zip(B, d["points"])])
    assert np.linalg.norm(P[-1] - np.array(goal[:3])) < 1e-3
    off = np.linalg.norm(np.cross(P - p0, [1.0, 0.0, 0.0]), axis=1)
    assert off.max() < 1e-3  # on the line along x
    assert B[-1][0, 3] > 0.05  # the base took part


def _tip_quat(u, joints):
    """The tip's orientation (quaternion x, y, z, w) below base_footprint at ``joints``."""
    from scipy.spatial.transform import Rotation

    u.update_cfg({k: v for k, v in joints.items() if k in u.actuated_joint_names})
    T = np.linalg.inv(u.get_transform("base_footprint", u.base_link)) @ u.get_transform("arm_tool_link", u.base_link)
    return Rotation.from_matrix(T[:3, :3]).as_quat().tolist()
