"""validate, plan and audit on real MoveIt packages (moveit_resources), read the way MoveIt reads them.

The packages under ``../shared/realpkgs/moveit_resources`` were made with the real Setup Assistant
(panda, fanuc) or by hand (dual_arm_panda) and work in MoveIt 2. Their launch files and
CMakeLists were left out of the copy, so some tests add a launch file of our own that passes the
same files the upstream ``demo.launch.py`` passes. Every expected finding is pinned with the
reason it is true; the false alarms the issue lists must not come back.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from setup_assist.cli import main
from setup_assist.runtime.package import PackageOptions, discover_package
from setup_assist.validate import DynamicOptions, ValidateOptions, validate_config

PANDA_LAUNCH = '''
from launch.substitutions import LaunchConfiguration
from moveit_configs_utils import MoveItConfigsBuilder


def generate_launch_description():
    moveit_config = (
        MoveItConfigsBuilder("moveit_resources_panda")
        .robot_description(
            file_path="config/panda.urdf.xacro",
            mappings={"ros2_control_hardware_type": LaunchConfiguration("ros2_control_hardware_type")},
        )
        .robot_description_semantic(file_path="config/panda.srdf")
        .trajectory_execution(file_path="config/gripper_moveit_controllers.yaml")
        .planning_pipelines(pipelines=["ompl", "chomp", "pilz_industrial_motion_planner", "stomp"])
        .to_moveit_configs()
    )
    return moveit_config
'''

DUAL_LAUNCH = '''
from moveit_configs_utils import MoveItConfigsBuilder

moveit_config = (
    MoveItConfigsBuilder("dual_arm_panda")
    .robot_description(file_path="config/panda.urdf.xacro")
    .robot_description_semantic(file_path="config/panda.srdf")
    .trajectory_execution(file_path="config/moveit_controllers.yaml")
    .planning_pipelines(pipelines=["ompl"])
    .to_moveit_configs()
)
'''


def _validate(pkg: Path, root: Path, *, dynamic: bool = True):
    return validate_config(
        pkg,
        ValidateOptions(
            package=PackageOptions(package_paths=(str(root),), environ={}),
            dynamic=dynamic,
            dynamic_options=DynamicOptions(queries=3, seed=0, time=2.0),
        ),
    )


def _pinned(report) -> set[tuple[str, str, str]]:
    """``(severity, code, subject)``: the subject is the quoted name the message starts with."""
    out = set()
    for f in report.findings:
        subject = f.message.split("'")[1] if "'" in f.message else Path(f.path or "").name
        out.add((f.severity, f.code, subject))
    return out


@pytest.fixture(scope="module")
def panda_report(realpkgs):
    return _validate(realpkgs / "panda_moveit_config", realpkgs)


def test_panda_as_copied(panda_report, realpkgs):
    r = panda_report
    # the SRDF MoveIt loads is .setup_assistant's panda_arm_hand.srdf.xacro, expanded by xacro
    assert r.files["srdf"].endswith("panda_arm_hand.srdf.xacro")
    assert r.sources["start_state"].startswith("ros2_control initial_value")
    assert {"files", "urdf", "srdf", "model", "collision", "dynamic"} <= r.stages
    assert _pinned(r) == {
        # without its launch file (left out of the copy) MoveIt's *_controllers.yaml precedence picks
        # moveit_controllers.yaml, which has no hand controller: executing the hand fails. With the
        # upstream launch file (gripper_moveit_controllers.yaml) this goes: see the next test.
        ("error", "group-not-controlled", "hand"),
        ("error", "group-not-controlled", "panda_arm_hand"),
        ("error", "execution-joint-unowned", "hand"),  # the same gap, seen by the execution checks
        ("error", "execution-joint-unowned", "panda_arm_hand"),
        # TrajOpt is not an OMPL planner; no group uses it by default: fails only if a user picks it
        ("warning", "ompl-planner-unknown", "TrajOptDefault"),
        # true: at joint6 = 0 link5 and link7 overlap (confirmed with yourdfpy + python-fcl below)
        ("warning", "pose-in-collision", "transport"),
        # hand.xacro puts <passive_joint> inside <group>; srdfdom ignores it there
        ("warning", "srdf-unknown-element", "panda_arm_hand.srdf.xacro"),
        # precedence: gripper_moveit_controllers.yaml is not what MoveIt loads without a launch file
        ("info", "controllers-ignored-file", "gripper_moveit_controllers.yaml"),
        # PyPI OMPL lacks some planners MoveIt has; none is a group default
        ("info", "ompl-planner-unsupported", "ompl_planning.yaml"),
        ("info", "moveit-cpp-missing", "moveit_cpp.yaml"),  # moveit_resources ship no moveit_py parameters
    }, [str(f) for f in r.findings]
    # the false alarms of the issue stay gone
    gone = {"srdf-unknown-group", "kinematics-unknown-group", "ompl-unknown-group", "acm-adjacent-enabled"}
    assert not gone & r.codes()
    assert not [f for f in r.findings if f.code == "pose-in-collision" and ("open" in f.message or "close" in f.message)]
    # every group plans: named poses (transport left out: it is reported above) and random walks
    for g in ("panda_arm", "hand", "panda_arm_hand"):
        assert r.dynamic[g].success_rate == 1.0, r.dynamic[g].to_dict()
    assert {(q.start, q.goal) for q in r.dynamic["panda_arm"].queries if q.kind == "named"} == {("ready", "extended")}


def test_transport_pose_collides_independently(realpkgs):
    """The true finding above, checked without our loader or collision code: yourdfpy + python-fcl."""
    np = pytest.importorskip("numpy")
    fcl = pytest.importorskip("fcl")
    trimesh = pytest.importorskip("trimesh")
    yourdfpy = pytest.importorskip("yourdfpy")
    share = realpkgs / "panda_description"

    def handler(fname: str) -> str:
        return str(share / fname.split("moveit_resources_panda_description/", 1)[1])

    robot = yourdfpy.URDF.load(str(share / "urdf/panda.urdf"), filename_handler=handler, build_collision_scene_graph=True, load_collision_meshes=True)

    def collide(cfg: dict[str, float], a: str, b: str) -> bool:
        robot.update_cfg({k: np.float64(v) for k, v in cfg.items()})
        objs = []
        for ln in (a, b):
            col = robot.link_map[ln].collisions[0]
            m = trimesh.load(handler(col.geometry.mesh.filename), force="mesh")
            T = robot.get_transform(ln, collision_geometry=True) @ (col.origin if col.origin is not None else np.eye(4))
            bvh = fcl.BVHModel()
            bvh.beginModel(len(m.vertices), len(m.faces))
            bvh.addSubModel(np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int32))
            bvh.endModel()
            objs.append(fcl.CollisionObject(bvh, fcl.Transform(T[:3, :3], T[:3, 3])))
        return fcl.collide(objs[0], objs[1], fcl.CollisionRequest(), fcl.CollisionResult()) > 0

    transport = {"panda_joint1": 0, "panda_joint2": -0.5599, "panda_joint3": 0, "panda_joint4": -2.97, "panda_joint5": 0, "panda_joint6": 0, "panda_joint7": 0.785}
    assert collide(transport, "panda_link5", "panda_link7")
    assert not collide({**transport, "panda_joint6": 1.571}, "panda_link5", "panda_link7")  # the check can say no


def test_panda_with_its_launch_file(realpkgs, tmp_path):
    """Paths from a launch file (ours, passing what upstream demo.launch.py passes) decide."""
    pkg = tmp_path / "moveit_resources" / "panda_moveit_config"
    shutil.copytree(realpkgs / "panda_moveit_config", pkg)
    shutil.copytree(realpkgs / "panda_description", pkg.parent / "panda_description")
    (pkg / "launch" / "demo.launch.py").write_text(PANDA_LAUNCH)
    r = _validate(pkg, pkg.parent, dynamic=False)
    assert r.files["srdf"].endswith("config/panda.srdf") and r.sources["srdf"].startswith("launch/demo.launch.py:")
    assert r.files["controllers"].endswith("gripper_moveit_controllers.yaml")
    assert r.sources["controllers"].startswith("launch/demo.launch.py:")
    assert r.sources["urdf"].startswith("launch/demo.launch.py:")
    assert _pinned(r) == {
        ("warning", "ompl-planner-unknown", "TrajOptDefault"),  # as above
        ("warning", "pose-in-collision", "transport"),  # as above
        ("info", "controllers-ignored-file", "moveit_controllers.yaml"),  # the launch file picks the gripper one
        ("warning", "srdf-unknown-element", "panda.srdf"),  # <passive_joint> inside <group> here too
        ("info", "launch-unresolved", "ros2_control_hardware_type"),  # a LaunchConfiguration: xacro default used
        ("info", "ompl-planner-unsupported", "ompl_planning.yaml"),
        ("info", "moveit-cpp-missing", "moveit_cpp.yaml"),  # moveit_resources ship no moveit_py parameters
    }, [str(f) for f in r.findings]


def test_fanuc_is_clean(realpkgs):
    r = _validate(realpkgs / "fanuc_moveit_config", realpkgs)
    assert r.sources["start_state"].startswith("ros2_control initial_value")
    # only: PyPI OMPL lacks some planners MoveIt has (none is the group default)
    assert _pinned(r) == {("info", "ompl-planner-unsupported", "ompl_planning.yaml"), ("info", "moveit-cpp-missing", "moveit_cpp.yaml")}, [str(f) for f in r.findings]
    assert r.dynamic["manipulator"].success_rate == 1.0


@pytest.mark.parametrize("with_launch", [False, True], ids=["as-copied", "with-launch"])
def test_dual_arm_panda(realpkgs, tmp_path, with_launch):
    pkg = realpkgs / "dual_arm_panda_moveit_config"
    if with_launch:
        dst = tmp_path / "moveit_resources"
        shutil.copytree(pkg, dst / pkg.name)
        shutil.copytree(realpkgs / "panda_description", dst / "panda_description")
        pkg = dst / pkg.name
        (pkg / "launch" / "demo.launch.py").write_text(DUAL_LAUNCH)
    r = _validate(pkg, pkg.parent)
    expected = {
        # ompl_planning.yaml was copied from the single panda: settings for groups this SRDF lacks
        ("warning", "ompl-unknown-group", "panda_arm"),
        ("warning", "ompl-unknown-group", "panda_arm_hand"),
        ("warning", "ompl-unknown-group", "hand"),
        ("warning", "ompl-planner-unknown", "TrajOptDefault"),  # leftover; no group default uses it
        # the SRDF defines no left_hand/right_hand groups: srdfdom skips these end effectors
        ("warning", "srdf-unknown-group", "left_hand"),
        ("warning", "srdf-unknown-group", "right_hand"),
        ("info", "ompl-planner-unsupported", "ompl_planning.yaml"),
        ("info", "moveit-cpp-missing", "moveit_cpp.yaml"),  # moveit_resources ship no moveit_py parameters
        # no .setup_assistant: without a launch file MoveIt falls back to config/<robot>.* with a
        # warning; with one naming both files, only the Setup Assistant misses it
        ("info" if with_launch else "warning", "setup-assistant-missing", ".setup_assistant"),
    }
    assert _pinned(r) == expected, [str(f) for f in r.findings]
    assert "srdf-missing" not in r.codes() and "urdf-missing" not in r.codes()
    # each arm's 'ready' is collision-free with the other arm at its initial positions (not at zero)
    assert "pose-in-collision" not in r.codes()
    assert r.sources["start_state"].startswith("ros2_control initial_value")
    for g in ("left_panda_arm", "right_panda_arm"):
        assert r.dynamic[g].success_rate == 1.0, r.dynamic[g].to_dict()


@pytest.mark.parametrize(
    "pkg, group, start, goal",
    [
        ("panda_moveit_config", "panda_arm", "ready", "extended"),
        ("panda_moveit_config", "hand", "open", "close"),
        ("fanuc_moveit_config", "manipulator", None, "all-zeros"),
        ("dual_arm_panda_moveit_config", "left_panda_arm", None, "ready"),
        ("dual_arm_panda_moveit_config", "right_panda_arm", "ready", None),
    ],
)
def test_plan_with_own_groups_and_poses(realpkgs, tmp_path, pkg, group, start, goal):
    out = tmp_path / "plan.json"
    args = ["plan", str(realpkgs / pkg), "--group", group, "--package-path", str(realpkgs), "--json", str(out), "-q"]
    args += ["--start", start] if start else []
    args += ["--goal", goal] if goal else ["--goal-joints", f"{group.split('_')[0]}_panda_joint1=0.5"]
    assert main(args) == 0
    d = json.loads(out.read_text())
    assert d["start_state_source"] == ("--start" if start else d["start_state_source"])
    if not start:  # a start the request does not set is the package's initial positions
        assert d["start_state_source"].startswith("ros2_control initial_value")


@pytest.mark.parametrize(
    "urdf, pkg, entries",
    [
        ("panda_description/urdf/panda.urdf", "panda_moveit_config", 34),  # the expanded .srdf.xacro
        ("fanuc_description/urdf/fanuc.urdf", "fanuc_moveit_config", None),
        ("dual_arm_panda_moveit_config/config/panda.urdf.xacro", "dual_arm_panda_moveit_config", None),
    ],
)
def test_audit_reads_each_srdf(realpkgs, capsys, urdf, pkg, entries):
    from setup_assist.runtime.package import load_layout_srdf

    layout = discover_package(realpkgs / pkg, PackageOptions(package_paths=(str(realpkgs),)))
    n = len(load_layout_srdf(layout).disabled)
    assert entries is None or n == entries
    rc = main(["audit", str(realpkgs / urdf), str(realpkgs / pkg), "--package-path", str(realpkgs), "--samples", "300", "--budget-s", "1", "--jobs", "1"])
    cap = capsys.readouterr()
    assert rc in (0, 1), cap.err
    assert f"{n} entries:" in cap.out


def test_report_reads_the_srdf_moveit_loads(realpkgs, tmp_path):
    """report --package: the .setup_assistant's panda_arm_hand.srdf.xacro, expanded (34 entries)."""
    out = tmp_path / "r.html"
    rc = main(["report", str(realpkgs / "panda_description/urdf/panda.urdf"), "--package", str(realpkgs / "panda_moveit_config"),
               "--package-path", str(realpkgs), "-o", str(out), "--no-pictures", "--no-timestamp", "-q"])
    assert rc == 0
    html = out.read_text()
    assert "panda_arm_hand.srdf.xacro" in html
