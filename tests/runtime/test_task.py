"""Pick and place (``setup-assist task``, ``validate --task``) on generated packages.

Every stage of the solution is checked with code the runtime does not use (yourdfpy FK, fcl
through trimesh on the URDF's meshes, the SRDF read with ElementTree): Cartesian stages straight
to 1 mm, no state in collision (robot, attached box, world), the box attached exactly from the
grasp to the release, the hand open on the approach and closed on the lift.
"""

from __future__ import annotations

import json
import re
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from task_checks import IndependentRobot, box_mesh, line_deviation, stage_states  # noqa: E402

from setup_assist.cli import main  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
TABLE = {"panda": ([0.6, 1.0, 0.04], [0.5, 0.0, 0.2]), "demo": ([0.5, 1.0, 0.04], [0.55, 0.0, 0.08])}
BOX = 0.04
SPECS = {
    "panda": """named_poses:
  ready: {group: arm, joints: {panda_joint2: -0.785, panda_joint4: -2.356, panda_joint6: 1.571, panda_joint7: 0.785}}
  open: {group: gripper, joints: {panda_finger_joint1: 0.04}}
  close: {group: gripper, joints: {panda_finger_joint1: 0.0}}
""",
    "demo": """named_poses:
  ready: {group: arm, joints: {joint_2: -0.3, joint_3: 1.2, joint_5: 0.6}}
  open: {group: gripper, joints: {finger_left_joint: 0.04}}
  close: {group: gripper, joints: {finger_left_joint: 0.0}}
""",
}


def _generate(robot: str, tmp: Path, erd) -> tuple[Path, list[str]]:
    spec = tmp / "spec.yaml"
    spec.write_text(SPECS[robot])
    if robot == "panda":
        r = erd("panda")
        out = tmp / "panda_moveit_config"
        args = ["generate", str(r.urdf), "--package-path", str(r.share), "-o", str(out), "--spec", str(spec), "--jobs", "1", "-q"]
        extra = ["--package-path", str(r.share)]
    else:
        src = tmp / "src"
        shutil.copytree(REPO / "robots" / "demo_arm", src / "demo_arm", ignore=shutil.ignore_patterns("__pycache__"))
        out = src / "demo_arm_moveit_config"
        args = ["generate", str(src / "demo_arm" / "urdf" / "demo_arm.urdf.xacro"), "--xacro-arg", "with_gripper:=true", "-o", str(out), "--spec", str(spec), "--samples", "5000", "--jobs", "1", "-q"]
        extra = []
    assert main(args) == 0
    return out, extra


@pytest.fixture(scope="module", params=["panda", "demo"])
def robot_pkg(request, tmp_path_factory, erd):
    """``(robot, package dir, extra CLI args)``; the package is generated (do not modify)."""
    if request.param == "panda":
        erd("panda")
    out, extra = _generate(request.param, tmp_path_factory.mktemp(request.param), erd)
    return request.param, out, extra


def write_task(tmp: Path, robot: str, box_xy=None, place_dy: float = 0.30) -> tuple[Path, np.ndarray]:
    """Scene (a table, a 4 cm box on it) and task file: pick the box, place it ``place_dy`` away."""
    size, pos = TABLE[robot]
    top = pos[2] + size[2] / 2
    bx, by = box_xy if box_xy is not None else ((0.45, -0.15) if robot == "panda" else (0.5, -0.15))
    (tmp / "scene.yaml").write_text(
        f"- {{name: table, type: box, size: {size}, pose: [{pos[0]}, {pos[1]}, {pos[2]}, 0, 0, 0, 1]}}\n"
        f"- {{name: box, type: box, size: [{BOX}, {BOX}, {BOX}], pose: [{bx}, {by}, {top + BOX / 2}, 0, 0, 0, 1]}}\n"
    )
    t = tmp / "task.yaml"
    t.write_text(f"scene: scene.yaml\npick: box\nplace: [{bx}, {by + place_dy}, {top + BOX / 2}]\nstart: ready\n")
    return t, np.array([bx, by, top + BOX / 2])


def _pm(pkg: Path, extra: list[str]):
    from setup_assist.runtime import PackageOptions, load_planning_model

    paths = tuple(extra[1::2])
    return load_planning_model(pkg, PackageOptions(package_paths=paths))


def test_pick_and_place_checked_independently(robot_pkg, tmp_path):
    robot, pkg, extra = robot_pkg
    task, box_at = write_task(tmp_path, robot)
    out = tmp_path / "solution.json"
    assert main(["task", str(pkg), "--task", str(task), "--json", str(out), "-q", *extra]) == 0
    sol = json.loads(out.read_text())
    assert sol["success"], sol["failure"]
    from setup_assist.runtime.task import STAGES

    stages = sol["stages"]
    assert [s["name"] for s in stages] == [n for n, _ in STAGES]
    by = {s["name"]: s for s in stages}
    pm = _pm(pkg, extra)
    hand = sol["hand"]
    link = hand["ik_link"]
    mesh_paths = {m.uri: m.path for m in pm.model.resolved_meshes}
    ind = IndependentRobot(pm.model.urdf_xml, mesh_paths, str(pm.layout.srdf_path))
    size, pos = TABLE[robot]
    top = pos[2] + size[2] / 2
    T_table = np.eye(4)
    T_table[:3, 3] = pos
    table = ("table", box_mesh(size), T_table)
    box0 = np.eye(4)
    box0[:3, 3] = box_at

    # the box's pose in the attach link, from the state where it is attached (independent FK)
    g_end = by["close hand"]["end_state"]
    rel = np.linalg.inv(ind.fk(g_end)[link]) @ box0
    # attached exactly from "attach object" to the release (before "detach object")
    names = [s["name"] for s in stages]
    held = [s["name"] for s in stages if s["attached"]]
    assert held == names[names.index("attach object") : names.index("detach object")]
    assert all(s["attached"] in ([], ["box"]) for s in stages)
    # the hand: open on the approach, closed on the lift (every state)
    fingers = list(pm.groups[hand["hand_group"]].variables)
    open_v = {j: v for j, v in zip(fingers, [pm.named_state(hand["hand_group"], "open")[pm.model.active_joint_names.index(j)] for j in fingers])}
    close_v = {j: v for j, v in zip(fingers, [pm.named_state(hand["hand_group"], "close")[pm.model.active_joint_names.index(j)] for j in fingers])}
    for st in stage_states(by["approach object"], sol["joint_names"]):
        assert all(abs(st[j] - open_v[j]) < 1e-9 for j in fingers)
    for st in stage_states(by["lift object"], sol["joint_names"]):
        assert all(abs(st[j] - close_v[j]) < 1e-9 for j in fingers)
    # Cartesian stages: straight to 1 mm, and as long as asked
    for name in ("approach object", "lift object", "lower object", "retreat"):
        P = np.array([ind.fk(st)[link][:3, 3] for st in stage_states(by[name], sol["joint_names"], step=0.005)])
        assert line_deviation(P) < 1e-3, (name, line_deviation(P))
        assert np.linalg.norm(P[-1] - P[0]) >= 0.05 - 1e-4, name
    lift = np.array([ind.fk(s)[link][:3, 3] for s in (by["lift object"]["start_state"], by["lift object"]["end_state"])])
    assert lift[1][2] - lift[0][2] > 0.049 and np.linalg.norm(lift[1][:2] - lift[0][:2]) < 1e-3
    # the box ends 30 cm from where it started, resting on the table
    box_end = ind.fk(by["release object"]["end_state"])[link] @ rel
    assert np.linalg.norm(box_end[:3, 3] - (box0[:3, 3] + [0, 0.30, 0])) < 1e-3
    # no state collides: robot (SRDF ACM), box (attached: with every link but its touch links), table
    touch = set(pm.groups[hand["hand_group"]].links) | {link}
    checked = 0
    for s in stages:
        allowed = {frozenset(p) for p in s["allowed"]}
        for st in stage_states(s, sol["joint_names"], step=0.02):
            if s["attached"]:
                Tb = ind.fk(st)[link] @ rel
                assert Tb[2, 3] - BOX / 2 >= top - 1e-3  # never into the table, even where it may touch it
                world = [table, ("box", box_mesh([BOX] * 3), Tb)]
                allow = allowed | {frozenset((t, "box")) for t in touch}
            else:
                Tb = box0 if names.index(s["name"]) < names.index("attach object") else box_end
                world = [table, ("box", box_mesh([BOX] * 3), Tb)]
                allow = allowed
            bad = ind.collisions(st, world, allow)
            assert not bad, (s["name"], bad)
            checked += 1
    assert checked > 100
    # the check can fail: the closed fingers are inside the box, which only the touch links allow
    closed = dict(by["close hand"]["end_state"])
    assert ind.collisions(closed, [table, ("box", box_mesh([BOX] * 3), box0)], set()), "the independent check sees nothing"


def _mutated(pkg: Path, tmp: Path, old: str, new: str) -> Path:
    shutil.copytree(pkg.parent, tmp / "ws")  # with its siblings (the demo arm's description package)
    dst = tmp / "ws" / pkg.name
    srdf = next((dst / "config").glob("*.srdf"))
    text = srdf.read_text()
    assert re.search(old, text, flags=re.S), old
    srdf.write_text(re.sub(old, new, text, count=1, flags=re.S))
    return dst


def _validate_task(pkg: Path, task: Path, extra: list[str]):
    from setup_assist.runtime import PackageOptions
    from setup_assist.validate import DynamicOptions, ValidateOptions, validate_config

    opts = ValidateOptions(package=PackageOptions(package_paths=tuple(extra[1::2])), task=str(task), dynamic_options=DynamicOptions(queries=0, groups=("-",)))
    r = validate_config(pkg, opts)
    return r, [f for f in r.findings if f.code.startswith("task-")]


#: Per robot: the end effector's parent link, a forearm link, a finger and the palm.
MUTATION_LINKS = {"demo": ("tool0", "forearm_link", "finger_left_link", "gripper_base"), "panda": ("panda_link8", "panda_link5", "panda_leftfinger", "panda_hand")}


@pytest.mark.parametrize(
    "mutation, code, stage, where",
    [
        ("eef-parent-forearm", "task-eef-parent-link", "generate grasp pose", "<end_effector"),
        ("no-open-pose", "task-hand-open-pose", "open hand", '<group name="gripper"'),
        ("acm-finger-palm", "task-hand-closed-collision", "close hand", '<group name="gripper"'),
        ("out-of-reach", "task-grasp-ik", "grasp pose IK", None),
    ],
)
def test_mutations_fail_at_their_stage(robot_pkg, tmp_path, mutation, code, stage, where):
    robot, pkg, extra = robot_pkg
    parent, forearm, finger, palm = MUTATION_LINKS[robot]
    task, _ = write_task(tmp_path, robot, box_xy=(1.6, 0.0) if mutation == "out-of-reach" else None)
    if mutation == "eef-parent-forearm":
        pkg = _mutated(pkg, tmp_path, f'(<end_effector name="gripper" parent_link=)"{parent}"', rf'\1"{forearm}"')
    elif mutation == "no-open-pose":
        pkg = _mutated(pkg, tmp_path, r'\s*<group_state name="open" group="gripper">.*?</group_state>', "")
    elif mutation == "acm-finger-palm":
        a, b = sorted((finger, palm))
        pkg = _mutated(pkg, tmp_path, rf'\s*<disable_collisions link1="{a}" link2="{b}"[^>]*/>', "")
    r, found = _validate_task(pkg, task, extra)
    assert [f.code for f in found] == [code], [str(f) for f in found]
    f = found[0]
    assert f"stage '{stage}'" in f.message
    if where is not None:
        srdf = next((pkg / "config").glob("*.srdf"))
        assert f.path == str(srdf) and f.line is not None
        assert where in srdf.read_text().splitlines()[f.line - 1], (f.line, srdf.read_text().splitlines()[f.line - 1])
    import xml.etree.ElementTree as ET

    from setup_assist.validate import to_junit

    (case,) = [c for c in ET.fromstring(to_junit(r)).iter("testcase") if c.get("name") == "task"]
    assert case.find("failure") is not None and code in case.find("failure").text
    if mutation == "out-of-reach":
        assert re.search(r"\d+ grasp poses: \d+ no IK", f.message), f.message
    if mutation == "acm-finger-palm":
        assert f"{min(finger, palm)} and {max(finger, palm)}" in f.message, f.message
    assert r.exit_code() == 1


def test_validate_task_solved_is_info(robot_pkg, tmp_path):
    robot, pkg, extra = robot_pkg
    if robot != "panda":
        pytest.skip("one robot is enough")
    r, found = _validate_task(pkg, write_task(tmp_path, robot)[0], extra)
    assert [f.code for f in found] == ["task-solved"], [str(f) for f in found]
    assert r.to_dict()["task"]["success"] is True
    from setup_assist.validate import to_junit

    assert '<testcase classname="setup_assist.validate.dynamic" name="task"' in to_junit(r) and "<failure" not in to_junit(r).split('name="task"')[1].split("</testcase>")[0]


def test_task_inputs_and_determinism(robot_pkg, tmp_path, capsys):
    robot, pkg, extra = robot_pkg
    if robot != "demo":
        pytest.skip("one robot is enough")
    task, _ = write_task(tmp_path, robot)
    # a bad key in the task file: a usage error at its line
    bad = tmp_path / "bad.yaml"
    bad.write_text(task.read_text() + "aproach: [0.05, 0.1]\n")
    assert main(["task", str(pkg), "--task", str(bad), "-q"]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:5" in err and "unknown key 'aproach'" in err
    assert main(["task", str(pkg), "--pick", "box", "-q"]) == 2
    assert "--scene, --place" in capsys.readouterr().err
    # an object the scene does not have: the task fails at the current state, listing the objects
    assert main(["task", str(pkg), "--task", str(task), "--pick", "cup", *extra]) == 1
    out = capsys.readouterr().out
    assert "[task-file]" in out and "objects: table, box" in out
    # same inputs and seed: the same solution
    from setup_assist.runtime.task import load_task_file, solve_task
    from setup_assist.runtime.task.solve import task_world

    pm = _pm(pkg, extra)
    spec = load_task_file(task)
    a, b = (solve_task(pm, spec, task_world(pm, spec)).to_dict(pm) for _ in range(2))
    # every stage entirely, the Connect stages' OMPL trajectories too (the path simplifier is
    # bounded by work, not by the clock: runtime/simplify.py); only the wall times differ
    strip = lambda d: [{k: v for k, v in s.items() if k != "time_s"} for s in d["stages"]]  # noqa: E731
    assert a["success"] and any(s["stage_type"] == "Connect" for s in a["stages"])
    assert strip(a) == strip(b)
    assert json.dumps({**a, "stages": strip(a), "time_s": 0}, sort_keys=True) == json.dumps({**b, "stages": strip(b), "time_s": 0}, sort_keys=True)


def test_report_task_page(robot_pkg, tmp_path, capsys):
    robot, pkg, extra = robot_pkg
    if robot != "demo":
        pytest.skip("one robot is enough")
    task, _ = write_task(tmp_path, robot)
    sol = tmp_path / "sol.json"
    assert main(["task", str(pkg), "--task", str(task), "--json", str(sol), "-q"]) == 0
    urdf = pkg.parent / "demo_arm" / "urdf" / "demo_arm.urdf.xacro"
    out = tmp_path / "task.html"
    assert main(["report", str(urdf), "--task-json", str(sol), "-o", str(out), "-q"]) == 0
    text = out.read_text()
    assert text.count("data:image/png;base64,") == 7 and "solved" in text and "release object" in text
    # the same JSON gives the same page
    out2 = tmp_path / "task2.html"
    assert main(["report", str(urdf), "--task-json", str(sol), "-o", str(out2), "-q"]) == 0
    assert out2.read_bytes() == out.read_bytes()
    # a solution for another robot is refused
    bad = json.loads(sol.read_text())
    bad["joint_names"] = ["panda_joint1"]
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    assert main(["report", str(urdf), "--task-json", str(tmp_path / "bad.json"), "-o", str(out), "-q"]) == 2
    assert "another robot" in capsys.readouterr().err


def test_task_on_moveit_resources_panda(tmp_path):
    """MoveIt's own panda config (real Setup Assistant SRDF: end effector 'hand' on panda_link8,
    hand states 'open' 0.035 and 'close' 0): the hand is read from it as MTC's demo is configured."""
    real = (REPO.parent / "shared" / "realpkgs" / "moveit_resources").resolve()
    if not (real / "panda_moveit_config").is_dir():
        pytest.skip(f"{real} is absent (real MoveIt packages, see /work/shared/realpkgs/README.md)")
    task, _ = write_task(tmp_path, "panda")
    out = tmp_path / "sol.json"
    assert main(["task", str(real / "panda_moveit_config"), "--package-path", str(real), "--task", str(task), "--json", str(out), "-q"]) == 0
    sol = json.loads(out.read_text())
    h = sol["hand"]
    assert (h["arm_group"], h["end_effector"], h["hand_group"], h["ik_link"]) == ("panda_arm", "hand", "hand", "panda_link8")
    assert (h["open_pose"], h["close_pose"]) == ("open", "close") and h["approach_axis"] == [0.0, 0.0, 1.0]
    assert abs(h["open_gap_m"] - 0.07) < 2e-3
