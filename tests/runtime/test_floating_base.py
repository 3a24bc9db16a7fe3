"""A floating virtual joint in a planning group (the bundled demo arm, flying): SE(3) variables, output quaternions."""

from __future__ import annotations

import io
import json
import re
import shutil

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

VARS = ("trans_x", "trans_y", "trans_z", "yaw", "pitch", "roll")
GOAL = {"virtual_joint/trans_x": 0.3, "virtual_joint/trans_z": 0.2, "virtual_joint/yaw": 0.5, "virtual_joint/pitch": 0.2, "joint_1": 0.5}


@pytest.fixture()
def flying(demo_pkg, tmp_path):
    dst = tmp_path / "src"
    shutil.copytree(demo_pkg.parent, dst)
    pkg = dst / demo_pkg.name
    srdf = next((pkg / "config").glob("*.srdf"))
    text = srdf.read_text().replace('type="fixed" parent_frame="world"', 'type="floating" parent_frame="world"')
    text = text.replace('<group name="arm">', '<group name="flying">\n        <joint name="virtual_joint"/>\n        <group name="arm"/>\n    </group>\n    <group name="arm">', 1)
    srdf.write_text(text)
    jl = pkg / "config" / "joint_limits.yaml"
    lim = "".join(f"  virtual_joint/{v}: {{has_velocity_limits: true, max_velocity: 0.5, has_acceleration_limits: true, max_acceleration: 0.5}}\n" for v in VARS)
    jl.write_text(re.sub(r"^joint_limits:\n", "joint_limits:\n" + lim, jl.read_text(), count=1, flags=re.M))
    return pkg


def test_floating_base_plan(flying, tmp_path):
    import yourdfpy

    from setup_assist.cli import main
    from setup_assist.runtime import load_planning_model

    out = tmp_path / "plan.json"
    goal = ",".join(f"{k}={v}" for k, v in GOAL.items())
    assert main(["plan", str(flying), "--group", "flying", "--goal-joints", goal, "--json", str(out), "-q"]) == 0
    d = json.loads(out.read_text())
    m = d["multi_dof_joint_trajectory"]
    assert m["joint_names"] == ["virtual_joint"] and not any(n.startswith("virtual_joint/") for n in d["joint_names"])
    tf = m["points"][-1]["transforms"][0]
    t, q = tf["translation"], tf["rotation"]
    assert (t["x"], t["y"], t["z"]) == pytest.approx((0.3, 0.0, 0.2), abs=1e-9)
    R = Rotation.from_quat([q["x"], q["y"], q["z"], q["w"]]).as_matrix()
    assert np.allclose(R, Rotation.from_euler("ZYX", [0.5, 0.2, 0.0]).as_matrix(), atol=1e-7)
    # the tip where the base pose and the arm put it: yourdfpy FK of the URDF below the base
    pm = load_planning_model(flying)
    last = dict(zip(d["joint_names"], d["points"][-1]["positions"]))
    u = yourdfpy.URDF.load(io.BytesIO(pm.model.urdf_xml.encode()), load_meshes=False, build_collision_scene_graph=False, load_collision_meshes=False)
    u.update_cfg({k: v for k, v in last.items() if k in u.actuated_joint_names})
    Tb = np.eye(4)
    Tb[:3, :3], Tb[:3, 3] = R, (t["x"], t["y"], t["z"])
    tip = pm.group("arm").tip_link
    expected = Tb @ u.get_transform(tip, u.base_link)
    q = pm.start_state()
    names = pm.model.active_joint_names
    for k, v in {**GOAL, **last}.items():
        q[names.index(k)] = v
    got = pm.kin.forward(q)[pm.model.link_index(tip)]
    assert np.allclose(got, expected, atol=1e-7)
