"""Mutation test: realistic mistakes, one at a time, in a valid generated package.

Each mutation must be reported with its expected check id; the unmodified package must
validate clean (no errors, no warnings). Static checks only, except two mutations that only
the planner sees.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
import yaml

from setup_assist.runtime import PackageOptions
from setup_assist.validate import DynamicOptions, ValidateOptions, validate_config


def _yedit(path: Path, fn) -> None:
    data = yaml.safe_load(path.read_text())
    fn(data)
    path.write_text(yaml.safe_dump(data, sort_keys=False))


def _sub(path: Path, pattern: str, repl: str, count: int = 1) -> None:
    text = path.read_text()
    new, n = re.subn(pattern, repl, text, count=count, flags=re.S)
    assert n, f"{pattern!r} not found in {path}"
    path.write_text(new)


def _cfg(root: Path, name: str) -> Path:
    return root / "config" / name


def _srdf(root: Path) -> Path:
    return _cfg(root, "panda.srdf")


def _rename_joint_in_limits(root, erd):
    def fn(d):
        d["joint_limits"]["panda_joint33"] = d["joint_limits"].pop("panda_joint3")

    _yedit(_cfg(root, "joint_limits.yaml"), fn)


def _negative_velocity(root, erd):
    _yedit(_cfg(root, "joint_limits.yaml"), lambda d: d["joint_limits"]["panda_joint2"].__setitem__("max_velocity", -2.175))


def _zero_acceleration(root, erd):
    _yedit(_cfg(root, "joint_limits.yaml"), lambda d: d["joint_limits"]["panda_joint5"].__setitem__("max_acceleration", 0.0))


def _no_acceleration(root, erd):  # MSA's own output: has_acceleration_limits false / 0
    def fn(d):
        for v in d["joint_limits"].values():
            v["has_acceleration_limits"] = False
            v["max_acceleration"] = 0

    _yedit(_cfg(root, "joint_limits.yaml"), fn)


def _scaling_factor(root, erd):
    _yedit(_cfg(root, "joint_limits.yaml"), lambda d: d.__setitem__("default_velocity_scaling_factor", 2.0))


def _limits_wrong_type(root, erd):
    _yedit(_cfg(root, "joint_limits.yaml"), lambda d: d["joint_limits"]["panda_joint1"].__setitem__("max_velocity", "fast"))


def _delete(name):
    def fn(root, erd):
        _cfg(root, name).unlink()

    fn.__name__ = f"_delete_{name}"
    return fn


def _srdf_tag_typo(root, erd):
    _sub(_srdf(root), r"<group_state ", "<group_sate ")
    _sub(_srdf(root), r"</group_state>", "</group_sate>")


def _srdf_unknown_joint_in_pose(root, erd):
    _sub(_srdf(root), r'<joint name="panda_joint7" value=', '<joint name="panda_joint77" value=')


def _srdf_chain_broken(root, erd):
    _sub(_srdf(root), r'<chain base_link="panda_link0" tip_link="panda_link8"/>', '<chain base_link="panda_link8" tip_link="panda_link0"/>')


def _srdf_robot_name(root, erd):
    _sub(_srdf(root), r'<robot name="panda">', '<robot name="panda_arm">')


def _srdf_other_robot(root, erd):
    shutil.copy(erd("ur5").srdf, _srdf(root))


def _pose_out_of_bounds(root, erd):
    _sub(_srdf(root), r'(<group_state name="home" group="arm">.*?<joint name="panda_joint4" value=")[^"]+"', r'\g<1>0.5"')


def _acm_unknown_link(root, erd):
    _sub(_srdf(root), r'link2="panda_leftfinger" reason="Adjacent"', 'link2="panda_left_finger" reason="Adjacent"')


def _acm_duplicate(root, erd):
    text = _srdf(root).read_text()
    line = re.search(r'\s*<disable_collisions link1="panda_hand" link2="panda_link3"[^>]*/>', text).group(0)
    _srdf(root).write_text(text.replace("</robot>", line.strip() + "\n</robot>"))


def _virtual_joint_child(root, erd):
    _sub(_srdf(root), r'child_link="panda_link0"', 'child_link="panda_link1"')


def _kinematics_solver_none(root, erd):
    _yedit(_cfg(root, "kinematics.yaml"), lambda d: d["arm"].__setitem__("kinematics_solver", "None"))


def _kinematics_group_renamed(root, erd):
    _yedit(_cfg(root, "kinematics.yaml"), lambda d: d.__setitem__("manipulator", d.pop("arm")))


def _kinematics_plugin_typo(root, erd):
    _yedit(_cfg(root, "kinematics.yaml"), lambda d: d["arm"].__setitem__("kinematics_solver", "kdl_kinematics_plugin/KDLKinematicPlugin"))


def _controller_name_mismatch(root, erd):
    _sub(_cfg(root, "ros2_controllers.yaml"), r"\n    arm_controller:", "\n    panda_arm_controller:")
    _sub(_cfg(root, "ros2_controllers.yaml"), r"\narm_controller:", "\npanda_arm_controller:")


def _controller_joint_dropped(root, erd):
    _yedit(_cfg(root, "moveit_controllers.yaml"), lambda d: d["moveit_simple_controller_manager"]["arm_controller"]["joints"].remove("panda_joint7"))


def _controller_unknown_joint(root, erd):
    def fn(d):
        j = d["moveit_simple_controller_manager"]["arm_controller"]["joints"]
        j[j.index("panda_joint2")] = "panda_joint_2"

    _yedit(_cfg(root, "moveit_controllers.yaml"), fn)


def _controller_not_listed(root, erd):
    _yedit(_cfg(root, "moveit_controllers.yaml"), lambda d: d["moveit_simple_controller_manager"]["controller_names"].remove("gripper_controller"))


def _controller_type_typo(root, erd):
    _yedit(_cfg(root, "moveit_controllers.yaml"), lambda d: d["moveit_simple_controller_manager"]["arm_controller"].__setitem__("type", "FollowJointTrajectoryAction"))


def _only_ros2_controllers(root, erd):
    _cfg(root, "moveit_controllers.yaml").unlink()


def _planner_type_typo(root, erd):
    _yedit(_cfg(root, "ompl_planning.yaml"), lambda d: d["planner_configs"]["RRTConnect"].__setitem__("type", "geometric::RRTConect"))


def _planner_param_typo(root, erd):
    def fn(d):
        d["planner_configs"]["RRTConnect"]["rnage"] = d["planner_configs"]["RRTConnect"].pop("range", 0.0)

    _yedit(_cfg(root, "ompl_planning.yaml"), fn)


def _default_planner_missing(root, erd):
    _yedit(_cfg(root, "ompl_planning.yaml"), lambda d: d["arm"].__setitem__("default_planner_config", "RRTConnectDefault"))


def _projection_joint(root, erd):
    _yedit(_cfg(root, "ompl_planning.yaml"), lambda d: d["arm"].__setitem__("projection_evaluator", "joints(panda_joint1,joint2)"))


def _ompl_yaml_syntax(root, erd):
    _sub(_cfg(root, "ompl_planning.yaml"), r"\narm:\n", "\narm:\n  default_planner_config: [RRTConnect\n")


def _yaml_duplicate_key(root, erd):
    _sub(_cfg(root, "kinematics.yaml"), r"(  kinematics_solver_timeout: [^\n]+\n)", r"\g<1>  kinematics_solver_timeout: 0.5\n")


def _pilz_sign(root, erd):
    _yedit(_cfg(root, "pilz_cartesian_limits.yaml"), lambda d: d["cartesian_limits"].__setitem__("max_trans_dec", 5.0))


def _jump_threshold_zero(root, erd):
    _cfg(root, "pick_place.yaml").write_text("approach:\n  eef_step: 0.005\n  jump_threshold: 0.0\n")


def _setup_assistant_srdf_path(root, erd):
    _sub(root / ".setup_assistant", r"relative_path: config/panda.srdf", "relative_path: config/panda_arm.srdf")


def _urdf_package_missing(root, erd):
    (_cfg(root, "panda.urdf.xacro")).unlink()
    _sub(root / ".setup_assistant", r"(  urdf:\n    package: )\S+", r"\g<1>panda_description")


def _acm_adjacent_removed(root, erd):
    _sub(_srdf(root), r'\s*<disable_collisions link1="panda_link1" link2="panda_link2"[^>]*/>', "")


def _warehouse_dependency(root, erd):
    _sub(root / "package.xml", r"<!-- (<exec_depend>warehouse_ros_mongo</exec_depend>) -->", r"\1")


MUTATIONS = [
    ("warehouse_ros_mongo dependency uncommented", _warehouse_dependency, "warehouse-dependency"),
    ("joint renamed in joint_limits.yaml", _rename_joint_in_limits, "joint-limits-unknown-joint"),
    ("negative max_velocity", _negative_velocity, "velocity-limit-nonpositive"),
    ("zero max_acceleration", _zero_acceleration, "acceleration-limit-nonpositive"),
    ("no acceleration limits (MSA default)", _no_acceleration, "acceleration-limits-missing"),
    ("velocity scaling factor 2.0", _scaling_factor, "scaling-factor-range"),
    ("max_velocity is a string", _limits_wrong_type, "joint-limits-schema"),
    ("kinematics.yaml deleted", _delete("kinematics.yaml"), "kinematics-missing"),
    ("joint_limits.yaml deleted", _delete("joint_limits.yaml"), "joint-limits-missing"),
    ("pilz_cartesian_limits.yaml deleted", _delete("pilz_cartesian_limits.yaml"), "pilz-limits-missing"),
    ("typo in an SRDF tag", _srdf_tag_typo, "srdf-unknown-element"),
    ("unknown joint in a named pose", _srdf_unknown_joint_in_pose, "srdf-unknown-joint"),
    ("chain base and tip swapped", _srdf_chain_broken, "group-chain-broken"),
    ("SRDF robot name differs", _srdf_robot_name, "srdf-robot-name"),
    ("SRDF for another URDF (ur5)", _srdf_other_robot, "srdf-other-robot"),
    ("named pose out of bounds", _pose_out_of_bounds, "pose-out-of-bounds"),
    ("ACM entry with a misspelt link", _acm_unknown_link, "acm-unknown-link"),
    ("ACM entry twice", _acm_duplicate, "acm-duplicate"),
    ("virtual joint on the wrong link", _virtual_joint_child, "virtual-joint-child"),
    ("kinematics solver left at None", _kinematics_solver_none, "kinematics-solver-none"),
    ("kinematics.yaml group renamed", _kinematics_group_renamed, "kinematics-unknown-group"),
    ("kinematics plugin name typo", _kinematics_plugin_typo, "kinematics-solver-unknown"),
    ("controller name mismatch", _controller_name_mismatch, "controller-name-mismatch"),
    ("controller misses an arm joint", _controller_joint_dropped, "group-not-controlled"),
    ("controller joint misspelt", _controller_unknown_joint, "controller-unknown-joint"),
    ("controller not in controller_names", _controller_not_listed, "controller-missing-entry"),
    ("controller type typo", _controller_type_typo, "controller-type"),
    ("moveit_controllers.yaml deleted", _only_ros2_controllers, "controllers-wrong-file"),
    ("planner type that does not exist", _planner_type_typo, "ompl-planner-unknown"),
    ("planner parameter typo", _planner_param_typo, "ompl-param-unknown"),
    ("default_planner_config undefined", _default_planner_missing, "ompl-config-missing"),
    ("projection evaluator joint typo", _projection_joint, "projection-evaluator-joint"),
    ("YAML syntax error", _ompl_yaml_syntax, "yaml-parse"),
    ("duplicate YAML key", _yaml_duplicate_key, "yaml-duplicate-key"),
    ("Pilz deceleration positive", _pilz_sign, "pilz-schema"),
    ("jump_threshold 0", _jump_threshold_zero, "jump-threshold-zero"),
    (".setup_assistant names a missing SRDF", _setup_assistant_srdf_path, "srdf-missing"),
    ("URDF package not found", _urdf_package_missing, "urdf-package-not-found"),
    ("Adjacent ACM entry removed", _acm_adjacent_removed, "acm-adjacent-enabled"),
]


def _validate(root, paths, *, dynamic=False, queries=2):
    return validate_config(
        root,
        ValidateOptions(package=PackageOptions(package_paths=paths, environ={}), dynamic=dynamic, dynamic_options=DynamicOptions(queries=queries, time=1.0)),
    )


def test_unmodified_generated_package_is_clean(gen_panda):
    root, paths = gen_panda
    r = _validate(root, paths, dynamic=True, queries=3)
    assert r.errors == 0 and r.warnings == 0, [str(f) for f in r.findings]
    assert r.exit_code(strict=True) == 0
    assert {"files", "urdf", "srdf", "model", "collision", "dynamic"} <= r.stages
    assert r.dynamic["arm"].success_rate == 1.0


@pytest.mark.parametrize("what, mutate, code", MUTATIONS, ids=[m[2] + ":" + m[0].replace(" ", "_") for m in MUTATIONS])
def test_mutation_is_caught(gen_panda, copy_pkg, erd, what, mutate, code):
    root, paths = gen_panda
    pkg = copy_pkg(root)
    mutate(pkg, erd)
    r = _validate(pkg, paths)
    hits = [f for f in r.findings if f.code == code]
    assert hits, f"{what}: expected [{code}], got {[str(f) for f in r.findings]}"
    assert r.exit_code(strict=True) == 1
    for f in hits:
        assert f.path, f"{code} without a file"


def test_enough_distinct_mutations():
    assert len({m[2] for m in MUTATIONS}) >= 20


def test_dynamic_only_mutations(gen_panda, copy_pkg, erd):
    """Mistakes the static checks can only warn about: the planner turns them into failures."""
    root, paths = gen_panda
    pkg = copy_pkg(root)
    _no_acceleration(pkg, erd)
    r = _validate(pkg, paths, dynamic=True, queries=2)
    assert "dynamic-time-parameterization" in r.codes() and r.errors > 0
    assert all(q.status == "time-parameterization" for q in r.dynamic["arm"].queries)


def test_adjacent_removed_breaks_planning(gen_panda, tmp_path, erd):
    root, paths = gen_panda
    pkg = tmp_path / "adj" / root.name
    shutil.copytree(root, pkg)
    _acm_adjacent_removed(pkg, erd)
    r = _validate(pkg, paths, dynamic=True, queries=2)
    assert {"acm-adjacent-enabled", "pose-in-collision", "dynamic-no-valid-samples"} <= r.codes()
