"""A planning group that names an SRDF virtual joint (a mobile base: planar joint + arm).

srdfdom accepts a group ``<joint>`` that is a URDF joint or a virtual joint, and MoveIt's Setup
Assistant offers virtual joints in its group editor; the spec must too (it refused them before).
"""

from __future__ import annotations

import json

import pytest
import yaml
from emit_helpers import generate

from setup_assist.cli import main
from setup_assist.emit import build_semantics, load_spec, parse_spec
from setup_assist.errors import SpecError
from setup_assist.srdf import parse_srdf

MOBILE = """
virtual_joints:
  base_joint: {type: planar, parent_frame: odom, child_link: base_link}
groups:
  mobile_arm:
    joints: [base_joint]
    subgroups: [arm]
"""


def test_spec_group_may_name_a_planar_virtual_joint(demo_model):
    sem = build_semantics(demo_model, parse_spec(MOBILE))
    g = sem.groups["mobile_arm"]
    assert g.virtual_joints == ("base_joint",)
    assert g.variables == sem.groups["arm"].variables  # the URDF joints a controller drives
    assert "base_link" in g.links
    assert not g.is_chain  # KDL refuses multi-DOF joints: no solver by default
    srdf_group = next(x for x in sem.srdf.groups if x.name == "mobile_arm")
    assert srdf_group.joints == ("base_joint",) and srdf_group.subgroups == ("arm",)
    warn = [d for d in sem.diagnostics if d.code == "virtual-joint-in-group"]
    assert len(warn) == 1 and "planar virtual joint 'base_joint'" in warn[0].message


def test_unknown_group_joint_still_refused_and_lists_virtual_joints(demo_model):
    bad = MOBILE.replace("joints: [base_joint]", "joints: [base_jont]")
    with pytest.raises(SpecError) as e:
        build_semantics(demo_model, parse_spec(bad))
    assert "base_jont" in str(e.value) and "base_joint" in str(e.value)


def test_mobile_group_package_loads_and_reports_only_the_execution_limit(demo_model, demo_xacro, tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(MOBILE)
    pkg = tmp_path / "demo_arm_moveit_config"
    generate(demo_model, pkg, spec=load_spec(spec))
    srdf = parse_srdf(pkg / "config" / "demo_arm.srdf")
    assert [(v.name, v.type) for v in srdf.virtual_joints] == [("base_joint", "planar")]
    kin = yaml.safe_load((pkg / "config" / "kinematics.yaml").read_text())
    assert "mobile_arm" not in kin and "arm" in kin
    lim = yaml.safe_load((pkg / "config" / "joint_limits.yaml").read_text())["joint_limits"]
    for v in ("base_joint/x", "base_joint/y", "base_joint/theta"):  # else TOTG refuses every plan
        assert lim[v]["has_velocity_limits"] is True and lim[v]["max_velocity"] > 0
        assert lim[v]["max_acceleration"] > 0
    ctrl = yaml.safe_load((pkg / "config" / "moveit_controllers.yaml").read_text())
    owned = [j for c in ctrl["moveit_simple_controller_manager"].values() if isinstance(c, dict) for j in c["joints"]]
    assert owned and not [j for j in owned if j.startswith("base_joint")]
    out = tmp_path / "v.json"
    rc = main(
        [
            "validate",
            str(pkg),
            "--package-path",
            str(demo_xacro.parents[2]),
            "--group",
            "mobile_arm",
            "--queries",
            "2",
            "--json",
            str(out),
            "-q",
        ]
    )
    rep = json.loads(out.read_text())
    found = rep["findings"]
    # the base and the arm plan together, time-parameterized within the joint_limits.yaml defaults
    assert [q["success"] for q in rep["dynamic"]["mobile_arm"]["results"]] == [True, True]
    errors = [f for f in found if f["severity"] == "error"]
    # the only errors: MoveIt cannot execute the base (no controller takes it), named as MoveIt does
    assert rc == 1 and errors
    assert {f["code"] for f in errors} <= {"group-not-controlled", "execution-joint-unowned"}
    nc = [f for f in errors if f["code"] == "group-not-controlled"]
    assert len(nc) == 1 and "commands base_joint;" in nc[0]["message"] and "planar joint" in nc[0]["message"]
    assert not [f for f in found if f["code"] in ("velocity-limit-urdf-zero", "acceleration-limits-missing")]
    un = [f for f in errors if f["code"] == "execution-joint-unowned"]
    assert len(un) == 1 and "planar joint base_joint is owned by no controller" in un[0]["message"]


def test_regenerate_keeps_a_hand_added_mobile_group(demo_model, tmp_path):
    """A mobile group added to the SRDF by hand (MSA allows it) survives regeneration; main dropped
    it as 'stale' ("joint 'base_joint' is not in the URDF")."""
    pkg = tmp_path / "demo_arm_moveit_config"
    generate(demo_model, pkg)
    srdf = pkg / "config" / "demo_arm.srdf"
    text = srdf.read_text()
    vj = '<virtual_joint name="virtual_joint" type="fixed" parent_frame="world" child_link="base_link"/>'
    assert vj in text
    text = text.replace(vj, vj.replace('"fixed"', '"planar"').replace('"world"', '"odom"'))
    mobile = (
        '    <group name="mobile">\n        <joint name="virtual_joint"/>\n        <group name="arm"/>\n    </group>\n'
    )
    text = text.replace("    <!--GROUP STATES", mobile + "    <!--GROUP STATES", 1)
    srdf.write_text(text)
    rep = generate(demo_model, pkg)
    groups = {g.name: g for g in parse_srdf(srdf).groups}
    assert groups["mobile"].joints == ("virtual_joint",) and groups["mobile"].subgroups == ("arm",)
    assert not [d for d in rep.diagnostics if d.code == "stale-group"]
    lim = yaml.safe_load((pkg / "config" / "joint_limits.yaml").read_text())["joint_limits"]
    assert lim["virtual_joint/theta"]["max_velocity"] > 0
