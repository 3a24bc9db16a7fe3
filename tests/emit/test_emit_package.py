"""Generated packages: every file present, parseable, consistent with the robot, and loadable by
moveit_configs_utils' rules (re-implemented in tests/emit/moveit_rules.py)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
import yaml
from emit_helpers import REPO, generate
from lxml import etree
from moveit_rules import LoaderError, load_package

from setup_assist.model import LoadOptions, PackageMap, load_robot
from setup_assist.model.xacro_expand import expand_xacro
from setup_assist.srdf import parse_srdf

LAUNCH = (
    "rsp",
    "moveit_rviz",
    "move_group",
    "static_virtual_joint_tfs",
    "spawn_controllers",
    "demo",
    "setup_assistant",
    "warehouse_db",
)
LAUNCH_FUNCTIONS = {f"generate_{s}_launch" for s in LAUNCH}  # moveit_configs_utils/launches.py


def expected_files(robot: str, sensors: bool = False, control_xacro: bool = True) -> set[str]:
    """The package's files; the fake-hardware xacros only when some joint lacks a URDF <ros2_control> tag."""
    files = {
        f"config/{robot}.srdf",
        "config/kinematics.yaml",
        "config/joint_limits.yaml",
        "config/ompl_planning.yaml",
        "config/pilz_cartesian_limits.yaml",
        "config/moveit_controllers.yaml",
        "config/ros2_controllers.yaml",
        "config/moveit.rviz",
        "config/moveit_cpp.yaml",
        "package.xml",
        "CMakeLists.txt",
        ".setup_assistant",
        ".setup_assist_manifest.json",
        *(f"launch/{s}.launch.py" for s in LAUNCH),
    }
    if sensors:
        files.add("config/sensors_3d.yaml")
    if control_xacro:
        files |= {"config/initial_positions.yaml", f"config/{robot}.ros2_control.xacro", f"config/{robot}.urdf.xacro"}
    return files


def check_package(pkg: Path, model, package_paths=()) -> None:
    """Everything a MoveIt user relies on, checked against the robot model."""
    robot = model.name
    files = {p.relative_to(pkg).as_posix() for p in pkg.rglob("*") if p.is_file()}
    tagged = {j.get("name") for j in etree.fromstring(model.urdf_xml.encode()).findall("ros2_control/joint")}
    control_xacro = not {j.name for j in model.active_joints} <= tagged
    assert expected_files(robot, (pkg / "config/sensors_3d.yaml").exists(), control_xacro) == files

    # every YAML and XML file parses
    for f in files:
        if f.endswith(".yaml") or f == ".setup_assistant" or f.endswith(".rviz"):
            yaml.safe_load((pkg / f).read_text())
        elif f.endswith((".xml", ".xacro", ".srdf")):
            etree.parse(str(pkg / f))
        elif f.endswith(".py"):
            ast.parse((pkg / f).read_text())

    # SRDF parses back to the model
    srdf = parse_srdf(pkg / f"config/{robot}.srdf")
    assert srdf.robot_name == robot
    joints = {j.name for j in model.joints}
    links = set(model.link_names)
    for g in srdf.groups:
        assert set(g.joints) <= joints and set(g.links) <= links
        for b, t in g.chains:
            assert model.chain(b, t)
        assert set(g.subgroups) <= {x.name for x in srdf.groups}
    for s in srdf.group_states:
        for j, (v,) in s.values:
            lo, hi = model.joint(j).limit.bounds if model.joint(j).type != "continuous" else (-1e9, 1e9)
            assert lo - 1e-9 <= v <= hi + 1e-9
    for d in srdf.disabled:
        assert d.link1 < d.link2 and {d.link1, d.link2} <= set(model.collision_links)
        assert d.reason in ("Adjacent", "Default", "Always", "Never", "User")
    assert [d.key for d in srdf.disabled] == sorted(d.key for d in srdf.disabled)
    group_names = {g.name for g in srdf.groups}

    # moveit_configs_utils' discovery rules
    pm = PackageMap.from_options(package_paths)

    def share_dir(name: str) -> Path:
        d = pm.find(name)
        assert d is not None, f"package {name} not found"
        return d

    loaded = load_package(pkg, robot, share_dir)
    if control_xacro:
        assert loaded.urdf_rule == "modified urdf.xacro" and loaded.urdf_path == pkg / f"config/{robot}.urdf.xacro"
    else:  # MoveIt loads the description itself, through .setup_assistant
        assert (
            loaded.urdf_rule == ".setup_assistant urdf"
            and loaded.urdf_path.resolve() == Path(model.source_path).resolve()
        )
    assert loaded.srdf_rule == ".setup_assistant srdf" and loaded.srdf_path == pkg / f"config/{robot}.srdf"
    assert loaded.controllers_file == pkg / "config/moveit_controllers.yaml"  # precedence: moveit over ros2
    assert loaded.default_pipeline == "ompl" and "planner_configs" in loaded.pipeline_params["ompl"]
    assert not loaded.warnings, loaded.warnings

    # .setup_assistant's urdf entry points at the description (what MSA reads back)
    sa = yaml.safe_load((pkg / ".setup_assistant").read_text())["moveit_setup_assistant_config"]
    if sa["urdf"]["package"]:
        assert (share_dir(sa["urdf"]["package"]) / sa["urdf"]["relative_path"]).resolve() == Path(
            model.source_path
        ).resolve()
    assert isinstance(sa["package_settings"]["generated_timestamp"], int)

    # kinematics: every entry names a group; KDL with MSA's resolution
    for g, k in loaded.kinematics.items():
        assert g in group_names
        assert k["kinematics_solver_search_resolution"] > 0 and k["kinematics_solver_timeout"] > 0

    # joint limits: every single-DOF group joint; accelerations set (time parameterization needs them)
    jl = loaded.joint_limits
    assert 0 < jl["default_velocity_scaling_factor"] <= 1 and 0 < jl["default_acceleration_scaling_factor"] <= 1
    for j, lim in jl["joint_limits"].items():
        assert model.joint(j).is_single_dof
        assert lim["has_acceleration_limits"] is True and lim["max_acceleration"] > 0
        assert lim["max_velocity"] == pytest.approx(model.joint(j).limit.velocity)

    # OMPL: per group settings name real joints and planners
    ompl = loaded.pipeline_params["ompl"]
    for name, cfg in ompl["planner_configs"].items():
        assert cfg["type"] == f"geometric::{name}"
        assert all(isinstance(v, (int, float, str)) for v in cfg.values())
    for g in group_names:
        if g in ompl:
            assert ompl[g]["default_planner_config"] in ompl["planner_configs"]
            assert set(ompl[g]["planner_configs"]) <= set(ompl["planner_configs"])
            inner = ompl[g]["projection_evaluator"][len("joints(") : -1].split(",")
            assert set(inner) <= joints and ompl[g]["longest_valid_segment_fraction"] == 0.005

    # moveit_cpp.yaml (MoveItConfigsBuilder.moveit_cpp()): MoveItPy's pipelines and requests exist
    cpp = loaded.moveit_cpp
    assert set(cpp["planning_scene_monitor_options"]) >= {"name", "robot_description", "joint_state_topic"}
    names = cpp["planning_pipelines"]["pipeline_names"]
    assert names and set(names) <= set(loaded.pipelines)
    requests = [cpp["plan_request_params"]] + [v["plan_request_params"] for v in cpp.values() if isinstance(v, dict) and "plan_request_params" in v]
    for r in requests:
        assert r["planning_pipeline"] in names and r["planning_attempts"] >= 1 and r["planning_time"] > 0
        if r["planning_pipeline"] == "ompl":
            assert r["planner_id"] in ompl["planner_configs"]
        else:
            assert r["planner_id"] in ("PTP", "LIN", "CIRC")
        assert 0 < r["max_velocity_scaling_factor"] <= 1 and 0 < r["max_acceleration_scaling_factor"] <= 1

    # controllers: names consistent between MoveIt and ros2_control, joints exist and are active
    msc = loaded.trajectory_execution["moveit_simple_controller_manager"]
    ros2 = yaml.safe_load((pkg / "config/ros2_controllers.yaml").read_text())
    cm = ros2["controller_manager"]["ros__parameters"]
    assert cm["joint_state_broadcaster"]["type"] == "joint_state_broadcaster/JointStateBroadcaster"
    for c in msc["controller_names"]:
        assert c in cm and c in ros2
        assert msc[c]["type"] in ("FollowJointTrajectory", "GripperCommand") and msc[c]["action_ns"]
        assert all(model.joint(j).is_active for j in msc[c]["joints"])
        params = ros2[c]["ros__parameters"]
        assert params.get("joints", [params.get("joint")]) == msc[c]["joints"]

    # launch files call existing moveit_configs_utils functions with the URDF's robot name
    for s in LAUNCH:
        tree = ast.parse((pkg / f"launch/{s}.launch.py").read_text())
        calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)]
        builder = next(c for c in calls if c.func.id == "MoveItConfigsBuilder")
        assert builder.args[0].value == robot
        assert {c.func.id for c in calls} & LAUNCH_FUNCTIONS == {f"generate_{s}_launch"}

    # the URDF MoveIt loads expands (with our xacro) to the robot plus one ros2_control entry per controlled joint
    text = expand_xacro(loaded.urdf_path, loaded.xacro_args, PackageMap.from_options(package_paths))
    root = etree.fromstring(text.encode())
    assert root.get("name") == robot and {ln.get("name") for ln in root.findall("link")} == links
    entries = [j.get("name") for rc in root.findall("ros2_control") for j in rc.findall("joint")]
    assert len(entries) == len(set(entries)), "a joint in two ros2_control systems"
    for c in msc["controller_names"]:
        assert set(msc[c]["joints"]) <= set(entries)
    if control_xacro:
        ours = [rc for rc in root.findall("ros2_control") if rc.get("name") == "FakeSystem"]
        assert len(ours) == 1 and ours[0].find("hardware/plugin").text == "mock_components/GenericSystem"
        init = yaml.safe_load((pkg / "config/initial_positions.yaml").read_text())["initial_positions"]
        assert set(init) == {j.get("name") for j in ours[0].findall("joint")}
    sa_keys = set(sa)
    assert ({"control_xacro", "modified_urdf"} <= sa_keys) == control_xacro


def test_demo_package(demo_pkg, demo_model):
    pkg, res = demo_pkg
    check_package(pkg, demo_model, package_paths=(str(REPO / "robots"),))
    assert res.acm.source == "computed"
    assert res.urdf.package == "demo_arm_description" and res.urdf.relative_path == "urdf/demo_arm.urdf.xacro"
    srdf = parse_srdf(pkg / "config/demo_arm.srdf")
    assert [g.name for g in srdf.groups] == ["arm", "gripper"]
    assert [(e.name, e.parent_link, e.group, e.parent_group) for e in srdf.end_effectors] == [
        ("gripper", "tool0", "gripper", "arm")
    ]
    assert [(v.type, v.parent_frame, v.child_link) for v in srdf.virtual_joints] == [("fixed", "world", "base_link")]
    assert [(s.name, s.group) for s in srdf.group_states] == [("home", "arm")]
    ros2 = yaml.safe_load((pkg / "config/ros2_controllers.yaml").read_text())
    assert ros2["gripper_controller"]["ros__parameters"] == {"joint": "finger_left_joint"}
    assert ros2["controller_manager"]["ros__parameters"]["gripper_controller"]["type"] == (
        "parallel_gripper_action_controller/GripperActionController"
    )
    # the mimic finger is in ros2_control with state interfaces only (joint_state_broadcaster publishes it)
    xacro = etree.parse(str(pkg / "config/demo_arm.ros2_control.xacro"))
    right = xacro.find(".//joint[@name='finger_right_joint']")
    assert right is not None and right.find("command_interface") is None
    assert [s.get("name") for s in right.findall("state_interface")] == ["position", "velocity"]


@pytest.mark.erd
@pytest.mark.parametrize("name", ["panda", "ur5", "xarm7"])
def test_erd_robots(tmp_path, erd, erd_model, name):
    r = erd(name)
    model = erd_model(name)
    res = generate(model, tmp_path / name)
    check_package(tmp_path / name, model, package_paths=r.package_paths)
    assert res.semantics.arm_groups() == ("arm",)
    # xarm7's URDF carries its own <ros2_control> for every arm joint: as MSA, no fake hardware is added
    assert ("urdf-ros2-control" in {d.code for d in res.diagnostics}) == (name == "xarm7")
    assert ("config/initial_positions.yaml" in res.files) == (name != "xarm7")


def test_humble_schema(tmp_path, demo_model):
    res = generate(demo_model, tmp_path / "h", ros_distro="humble", samples=200)
    ompl = yaml.safe_load(res.files["config/ompl_planning.yaml"])
    assert ompl["planning_plugin"] == "ompl_interface/OMPLPlanner" and "planning_plugins" not in ompl
    assert isinstance(ompl["request_adapters"], str)
    assert ompl["request_adapters"].split() == [
        "default_planner_request_adapters/AddTimeOptimalParameterization",
        "default_planner_request_adapters/ResolveConstraintFrames",
        "default_planner_request_adapters/FixWorkspaceBounds",
        "default_planner_request_adapters/FixStartStateBounds",
        "default_planner_request_adapters/FixStartStateCollision",
        "default_planner_request_adapters/FixStartStatePathConstraints",
    ]
    ros2 = yaml.safe_load(res.files["config/ros2_controllers.yaml"])
    assert (
        ros2["controller_manager"]["ros__parameters"]["gripper_controller"]["type"]
        == "position_controllers/GripperActionController"
    )
    assert "allow_nonzero_velocity_at_trajectory_end" not in ros2["arm_controller"]["ros__parameters"]
    xacro = res.files["config/demo_arm.ros2_control.xacro"]
    assert '<param name="mimic">finger_left_joint</param>' in xacro  # mock_components on Humble needs it
    cpp = yaml.safe_load(res.files["config/moveit_cpp.yaml"])  # the Humble tutorial's shape: one request block
    assert set(cpp) == {"planning_scene_monitor_options", "planning_pipelines", "plan_request_params"}
    jres = generate(demo_model, tmp_path / "j", samples=200)
    jazzy = yaml.safe_load(jres.files["config/ompl_planning.yaml"])
    assert jazzy["planning_plugins"] == ["ompl_interface/OMPLPlanner"]
    assert jazzy["response_adapters"][0] == "default_planning_response_adapters/AddTimeOptimalParameterization"
    jcpp = yaml.safe_load(jres.files["config/moveit_cpp.yaml"])  # Jazzy: one request namespace per pipeline as well
    assert {"ompl_rrtconnect", "pilz_ptp", "pilz_lin"} <= set(jcpp)
    assert jcpp["pilz_lin"]["plan_request_params"]["planner_id"] == "LIN"


def test_dual_arm_package(tmp_path, dual_arm_model):
    res = generate(dual_arm_model, tmp_path / "dual")
    check_package(tmp_path / "dual", dual_arm_model, package_paths=(str(REPO / "robots"), str(tmp_path.parent)))
    assert list(res.semantics.groups) == ["left_arm", "left_gripper", "right_arm", "right_gripper", "both_arms"]
    assert res.semantics.groups["both_arms"].variables == tuple(
        f"{s}_joint_{i}" for s in ("left", "right") for i in range(1, 7)
    )
    msc = yaml.safe_load(res.files["config/moveit_controllers.yaml"])["moveit_simple_controller_manager"]
    # one controller per arm and per gripper; none for the combined group (its joints are taken)
    assert msc["controller_names"] == [
        "left_arm_controller",
        "left_gripper_controller",
        "right_arm_controller",
        "right_gripper_controller",
    ]
    kin = yaml.safe_load(res.files["config/kinematics.yaml"])
    assert set(kin) == {"left_arm", "right_arm"}
    assert res.urdf.package == "dual_demo_description"
    states = {(s.group, s.name) for s in res.semantics.srdf.group_states}
    assert states == {("left_arm", "home"), ("right_arm", "home"), ("both_arms", "home")}


def test_spec_package(tmp_path, demo_model):
    from setup_assist.emit import load_spec

    spec = load_spec(REPO / "docs/examples/demo_arm_spec.yaml")
    res = generate(demo_model, tmp_path / "s", spec=spec)
    pkg = tmp_path / "s"
    check_package(pkg, demo_model, package_paths=(str(REPO / "robots"),))
    f = res.files
    sensors = yaml.safe_load(f["config/sensors_3d.yaml"])
    assert sensors["sensors"] == ["wrist_camera"]
    assert sensors["wrist_camera"]["sensor_plugin"] == "occupancy_map_monitor/PointCloudOctomapUpdater"
    assert sensors["wrist_camera"]["point_cloud_topic"] == "/wrist_camera/depth/points"
    kin = yaml.safe_load(f["config/kinematics.yaml"])["arm"]
    assert kin["kinematics_solver_timeout"] == 0.05 and kin["kinematics_solver_attempts"] == 3
    jl = yaml.safe_load(f["config/joint_limits.yaml"])
    assert jl["default_velocity_scaling_factor"] == 0.2
    assert (
        jl["joint_limits"]["joint_1"]["max_acceleration"] == 4.0
        and jl["joint_limits"]["joint_3"]["max_acceleration"] == 2.0
    )
    ompl = yaml.safe_load(f["config/ompl_planning.yaml"])
    assert (
        ompl["arm"]["default_planner_config"] == "RRTstar" and ompl["gripper"]["default_planner_config"] == "RRTConnect"
    )
    mc = yaml.safe_load(f["config/moveit_controllers.yaml"])
    assert mc["trajectory_execution"]["allowed_execution_duration_scaling"] == 1.2
    init = yaml.safe_load(f["config/initial_positions.yaml"])["initial_positions"]
    assert init["joint_2"] == -0.5 and init["joint_3"] == 1.0  # initial_pose: ready
    pxml = etree.fromstring(f["package.xml"].encode())
    assert pxml.findtext("maintainer") == "Jane Doe" and pxml.find("maintainer").get("email") == "jane.doe@example.com"
    assert pxml.findtext("version") == "0.1.0"
    sa = yaml.safe_load(f[".setup_assistant"])["moveit_setup_assistant_config"]
    assert sa["package_settings"]["author_name"] == "Jane Doe"


def test_urdf_outside_a_package_is_vendored(tmp_path, demo_model):
    """No package.xml above the file: the description is copied in, never referred to by absolute path."""
    from setup_assist.emit import urdf_reference

    urdf = tmp_path / "plain" / "demo.urdf"
    urdf.parent.mkdir()
    urdf.write_text(demo_model.urdf_xml)
    model = load_robot(urdf, LoadOptions(package_paths=(str(REPO / "robots"),), load_meshes=False))
    ref = urdf_reference(model, packages=PackageMap.from_options((str(REPO / "robots"),)), package_name="p_cfg")
    assert ref.urdf.package == "p_cfg" and ref.urdf.relative_path == "description/urdf/demo_arm.urdf"
    assert [d.code for d in ref.diagnostics] == ["urdf-vendored"]
    assert "--description-package" in ref.diagnostics[0].message
    meshes = sorted(k for k in ref.files if k.startswith("description/meshes/"))
    assert meshes and all(k.startswith("description/meshes/demo_arm_description/meshes/") for k in meshes)
    text = ref.files["description/urdf/demo_arm.urdf"]
    uris = etree.fromstring(text.encode()).xpath("//mesh/@filename")
    assert uris and all(u.startswith("package://p_cfg/description/meshes/") for u in uris)
    assert {u[len("package://p_cfg/") :] for u in uris} <= set(meshes)
    assert str(tmp_path) not in text and str(REPO) not in text


def test_xacro_args_recorded(tmp_path, demo_xacro):
    model = load_robot(demo_xacro, LoadOptions(xacro_args={"prefix": "left_", "with_gripper": "false"}))
    res = generate(model, tmp_path / "p", samples=200)
    sa = yaml.safe_load(res.files[".setup_assistant"])["moveit_setup_assistant_config"]
    assert sa["urdf"]["xacro_args"] == "prefix:=left_ with_gripper:=false"
    loaded = load_package(tmp_path / "p", "demo_arm", lambda n: REPO / "robots/demo_arm")
    assert loaded.xacro_args == {"prefix": "left_", "with_gripper": "false"}
    assert list(res.semantics.groups) == ["arm"]  # no gripper


def test_loader_rules_catch_a_broken_package(demo_copy):
    """The re-implemented rules are strict where MoveIt is: they fail on what MoveIt fails on."""
    (demo_copy / "config/kinematics.yaml").unlink()
    with pytest.raises(LoaderError, match="kinematics.yaml"):
        load_package(demo_copy, "demo_arm", lambda n: REPO / "robots/demo_arm")
    (demo_copy / "config/kinematics.yaml").write_text("{}\n")
    (demo_copy / "config/arm_controllers.yaml").write_text("{}\n")  # a third *_controllers.yaml: moveit still wins
    assert (
        load_package(demo_copy, "demo_arm", lambda n: REPO / "robots/demo_arm").controllers_file.name
        == "moveit_controllers.yaml"
    )
    (demo_copy / "config/moveit_controllers.yaml").unlink()
    with pytest.raises(LoaderError, match="Unable to guess"):
        load_package(demo_copy, "demo_arm", lambda n: REPO / "robots/demo_arm")


STATUE = """<robot name="statue">
  <link name="base"><collision><geometry><box size="1 1 1"/></geometry></collision></link>
  <link name="head"><collision><origin xyz="0 0 1"/><geometry><sphere radius="0.3"/></geometry></collision></link>
  <joint name="neck" type="fixed"><parent link="base"/><child link="head"/></joint>
</robot>
"""


def test_robot_without_joints_outside_a_package(tmp_path):
    urdf = tmp_path / "statue.urdf"
    urdf.write_text(STATUE)
    model = load_robot(urdf)
    res = generate(model, tmp_path / "pkg", samples=100)
    assert res.semantics.groups == {}
    assert {"no-groups", "urdf-vendored"} <= {d.code for d in res.diagnostics}
    # vendored, and no fake hardware: MoveIt finds the copy through .setup_assistant (the package itself)
    assert "config/statue.urdf.xacro" not in res.files and "description/urdf/statue.urdf" in res.files
    pkg = tmp_path / "pkg"
    loaded = load_package(pkg, "statue", lambda n: pkg if n == "statue_moveit_config" else pytest.fail(n))
    assert loaded.urdf_rule == ".setup_assistant urdf" and loaded.kinematics == {}
    assert loaded.urdf_path == pkg / "description/urdf/statue.urdf"
    assert loaded.trajectory_execution["moveit_simple_controller_manager"]["controller_names"] == []
    sa = yaml.safe_load(res.files[".setup_assistant"])["moveit_setup_assistant_config"]
    assert sa["urdf"] == {"package": "statue_moveit_config", "relative_path": "description/urdf/statue.urdf"}
    assert "install(DIRECTORY description DESTINATION" in res.files["CMakeLists.txt"]
    assert "<exec_depend>statue_moveit_config</exec_depend>" not in res.files["package.xml"]
    assert [d.key for d in parse_srdf(tmp_path / "pkg/config/statue.srdf").disabled] == [("base", "head")]
