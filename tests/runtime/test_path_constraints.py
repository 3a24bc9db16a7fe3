"""Path constraints: MoveIt's constraint semantics, and plans that honour them over the whole path.

The done-when test: the panda carries its hand upright (orientation constraint ±0.1 rad about the
hand's x and y axes) from one side of a box to the other with OMPL; every state of the timed
trajectory, sampled finer than the dense re-check, meets the constraint by yourdfpy's forward
kinematics (not ours); the same request without the constraint plans a path that tilts the hand
beyond it (so the first assertion can fail).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from setup_assist.errors import PlanningError
from setup_assist.runtime import PlanOptions, StateValidity
from setup_assist.runtime.constraints import configure_constraints
from setup_assist.runtime.request import plan_spec
from setup_assist.runtime.request_msg import parse_request_text, to_plan_spec
from setup_assist.runtime.scene import SceneObject, pose_matrix
from setup_assist.runtime.timing import sample_positions

ARM = [f"panda_joint{i}" for i in range(1, 8)]
# the hand pointing down at (0.45, -0.3, 0.15) and at (0.45, 0.3, 0.45), a box between them
START = [-0.2344, 0.5165, -0.3182, -2.2221, 0.3627, 2.691, -0.0575]
GOAL = [0.0747, -0.0392, 0.5072, -2.0599, 0.0212, 2.0256, 1.3573]
UPRIGHT = """
path_constraints:
  orientation_constraints:
    - header: {frame_id: world}
      link_name: panda_hand
      orientation: {x: 1.0, y: 0.0, z: 0.0, w: 0.0}
      absolute_x_axis_tolerance: 0.1
      absolute_y_axis_tolerance: 0.1
      absolute_z_axis_tolerance: 3.1416
      parameterization: 0
      weight: 1.0
"""


def _request(goal=GOAL, path=UPRIGHT, extra="") -> str:
    jc = "\n".join(
        f"      - {{joint_name: {j}, position: {v}, tolerance_above: 0.001, tolerance_below: 0.001, weight: 1.0}}"
        for j, v in zip(ARM, goal)
    )
    return f"""# the MotionPlanRequest of a move_group action goal
group_name: arm
pipeline_id: ompl
planner_id: RRTConnect
allowed_planning_time: 10.0
max_velocity_scaling_factor: 0.5
max_acceleration_scaling_factor: 0.5
start_state:
  joint_state:
    name: [{", ".join(ARM)}]
    position: {START}
goal_constraints:
  - joint_constraints:
{jc}
{path}{extra}"""


@pytest.fixture(scope="module")
def box_validity(panda_pm):
    box = SceneObject("box", "box", (0.3, 0.06, 0.5), pose_matrix([0.5, 0.0, 0.25], [0, 0, 0, 1]), "world", None, None)
    return StateValidity(panda_pm, [box])


@pytest.fixture(scope="module")
def urdf(panda_erd):
    import yourdfpy

    return yourdfpy.URDF.load(str(panda_erd.urdf), load_meshes=False, build_scene_graph=True, load_collision_meshes=False)


def _hand_tilt(urdf, names, P) -> np.ndarray:
    """``(m, 2)`` |roll|, |pitch| of panda_hand relative to pointing straight down, by yourdfpy."""
    down = Rotation.from_quat([1.0, 0.0, 0.0, 0.0])
    out = []
    for p in P:
        cfg = dict(zip(names, p))
        urdf.update_cfg({k: v + 1.0 for k, v in cfg.items()})  # yourdfpy caches configurations within 1e-8
        urdf.update_cfg(cfg)
        R = Rotation.from_matrix(urdf.get_transform("panda_hand", "panda_link0")[:3, :3])
        out.append(np.abs((down.inv() * R).as_euler("XYZ")[:2]))
    return np.array(out)


def _plan(pm, validity, text, seed=3):
    spec = to_plan_spec(pm, parse_request_text(text, "upright.yaml"))
    return spec, plan_spec(pm, spec, validity, PlanOptions(seed=seed))


def test_upright_tool_around_a_box(panda_pm, box_validity, urdf):
    spec, res = _plan(panda_pm, box_validity, _request())
    assert res.success, res.message
    assert res.facts["path_constraints"] == "projected"
    # the straight joint-space line is blocked by the box: the planner had to go around it
    Q = np.repeat(panda_pm.start_state()[None], 50, axis=0)
    idx = panda_pm.group("arm").indices
    Q[:, idx] = np.linspace(START, GOAL, 50)
    assert not box_validity.valid(Q).all()
    dense = sample_positions(res.trajectory, 0.002)  # finer than the planner's dense re-check
    assert len(dense) > res.dense_states
    tilt = _hand_tilt(urdf, res.trajectory.joint_names, dense)
    assert tilt.max() <= 0.1, tilt.max()
    assert np.allclose(dense[-1], GOAL, atol=1e-3)

    # the same request without the path constraint: a valid plan that tilts the hand beyond 0.1
    _, free = _plan(panda_pm, box_validity, _request(path=""))
    assert free.success, free.message
    assert "path_constraints" not in free.facts
    tilt_free = _hand_tilt(urdf, free.trajectory.joint_names, sample_positions(free.trajectory, 0.01))
    assert tilt_free.max() > 0.1, tilt_free.max()


def test_start_violating_the_path_constraint_is_refused(panda_pm, panda_validity):
    text = _request().replace(f"position: {START}", "position: [0, -0.785, 0, -2.356, 0, 2.3, 0.785]")
    with pytest.raises(PlanningError, match=r"start state is invalid: orientation constraint path_constraints.orientation_constraints\[0\]: link panda_hand is off by"):
        _plan(panda_pm, panda_validity, text)


def test_pilz_plans_without_path_constraints_and_validate_solution_rejects(panda_pm, panda_validity):
    # PTP from an upright start to a goal where the hand points forward: Pilz ignores the path
    # constraint, MoveIt's ValidateSolution then rejects the trajectory
    text = _request(goal=[0.0, 0.3, 0.0, -0.5, 0.0, 1.0, 0.785]).replace("pipeline_id: ompl", "pipeline_id: pilz_industrial_motion_planner").replace(
        "planner_id: RRTConnect", "planner_id: PTP"
    )
    spec, res = _plan(panda_pm, panda_validity, text)
    assert not res.success and res.status == "invalid-motion-plan"
    assert res.message.startswith("Computed path is not valid. Invalid states at index locations: [ ")
    # without the constraint the same PTP motion plans
    _, ok = _plan(panda_pm, panda_validity, text.replace(UPRIGHT, ""))
    assert ok.success, ok.message


def test_pilz_circ_reads_its_point_from_the_path_constraints_name(panda_pm, panda_validity):
    text = _request().replace("pipeline_id: ompl", "pipeline_id: pilz_industrial_motion_planner").replace("planner_id: RRTConnect", "planner_id: CIRC")
    with pytest.raises(PlanningError, match=r'No path constraint named "interim" or "center" found') as e:
        to_plan_spec(panda_pm, parse_request_text(text, "circ.yaml"))
    assert e.value.path == "circ.yaml" and e.value.line is not None


def test_cartesian_path_stops_where_the_constraint_breaks(panda_pm, panda_validity):
    from setup_assist.runtime import cartesian_path
    from setup_assist.runtime.ik import TipJacobian

    q0 = panda_pm.named_state("arm", "ready")
    T0 = TipJacobian(panda_pm, "arm", "panda_hand").pose_and_jacobian(q0[None])[0][0]
    T1 = T0.copy()
    T1[:3, :3] = T0[:3, :3] @ Rotation.from_euler("x", 0.3).as_matrix()  # tilt 0.3 rad about the hand's x
    T1[:3, 3] += [0.0, 0.1, 0.0]
    spec = to_plan_spec(panda_pm, parse_request_text(_request(), "r.yaml"))
    pc = spec.request.path_constraints
    free = cartesian_path(panda_pm, "arm", q0, [T1], validity=panda_validity, tip="panda_hand", parameterize=False)
    held = cartesian_path(panda_pm, "arm", q0, [T1], validity=panda_validity.with_constraints(pc), tip="panda_hand", parameterize=False)
    assert free.fraction == 1.0
    assert 0.2 < held.fraction < 0.45, held.fraction  # 0.1 of the 0.3 rad tilt, plus one step
    assert "meeting the path constraints" in held.message
    Q = np.repeat(q0[None], len(held.path), axis=0)
    Q[:, panda_pm.group("arm").indices] = held.path
    assert pc.satisfied(panda_pm, Q).all()


# --- constraint semantics (MoveIt's kinematic_constraints) -----------------------------------


def _c(**kw) -> dict:
    msg = {"name": "", "joint_constraints": [], "position_constraints": [], "orientation_constraints": [], "visibility_constraints": []}
    msg.update(kw)
    return msg


def _oc(link="panda_hand", frame="world", q=(0.0, 0.0, 0.0, 1.0), tol=(0.1, 0.1, 0.1), par=0):
    return {
        "header": {"frame_id": frame},
        "link_name": link,
        "orientation": dict(zip("xyzw", q)),
        "absolute_x_axis_tolerance": tol[0],
        "absolute_y_axis_tolerance": tol[1],
        "absolute_z_axis_tolerance": tol[2],
        "parameterization": par,
        "weight": 1.0,
    }


def test_joint_constraint_tolerances_and_bounds(panda_pm):
    q = panda_pm.start_state()
    k = panda_pm.model.active_joint_names.index("panda_joint1")
    jc = {"joint_name": "panda_joint1", "position": 0.5, "tolerance_above": 0.1, "tolerance_below": 0.2, "weight": 1.0}
    pc = configure_constraints(panda_pm, _c(joint_constraints=[jc]), "c")
    Q = np.repeat(q[None], 5, axis=0)
    Q[:, k] = [0.29, 0.31, 0.5, 0.599, 0.61]
    assert pc.satisfied(panda_pm, Q).tolist() == [False, True, True, True, False]
    assert "allowed [0.3, 0.6]" in pc.explain(panda_pm, Q[0])
    # a target below the minimum bound by more than its tolerance: MoveIt assumes the bound
    low = configure_constraints(panda_pm, _c(joint_constraints=[{**jc, "position": -5.0}]), "c")
    assert low.joint[0].position == pytest.approx(panda_pm.limits.position[k, 0]) and low.notes
    with pytest.raises(PlanningError, match="tolerance values must be positive"):
        configure_constraints(panda_pm, _c(joint_constraints=[{**jc, "tolerance_below": -0.1}]), "c")


def test_orientation_constraint_euler_in_the_link_frame_rotvec_in_the_header_frame(panda_pm):
    q = panda_pm.named_state("arm", "ready")
    R = panda_pm.kin.forward(q[None])[0, panda_pm.model.link_index("panda_hand"), :3, :3]
    # desired = the hand's orientation turned by 0.2 rad about the hand's x axis
    Rd = R @ Rotation.from_euler("x", 0.2).as_matrix()
    qd = Rotation.from_matrix(Rd).as_quat()
    for par in (0, 1):
        ok = configure_constraints(panda_pm, _c(orientation_constraints=[_oc(q=qd, tol=(0.25, 0.01, 0.01), par=par)]), "c")
        tight = configure_constraints(panda_pm, _c(orientation_constraints=[_oc(q=qd, tol=(0.15, 0.01, 0.01), par=par)]), "c")
        if par == 0:  # XYZ Euler about the desired (link) axes: an error of 0.2 about x
            assert ok.satisfied(panda_pm, q[None])[0] and not tight.satisfied(panda_pm, q[None])[0]
            e = ok.orientation[0].errors_fk(panda_pm.kin.forward(q[None]))[0]
            assert e == pytest.approx([0.2, 0.0, 0.0], abs=1e-9)
        else:  # rotation vector in the header (world) frame's axes: the hand's x axis in world
            e = ok.orientation[0].errors_fk(panda_pm.kin.forward(q[None]))[0]
            assert e == pytest.approx(np.abs(Rd @ np.array([-0.2, 0.0, 0.0])), abs=1e-9)
    # a link frame: the same desired orientation relative to panda_link8 (moves with the state)
    R8 = panda_pm.kin.forward(q[None])[0, panda_pm.model.link_index("panda_link8"), :3, :3]
    rel = Rotation.from_matrix(R8.T @ R).as_quat()
    pc = configure_constraints(panda_pm, _c(orientation_constraints=[_oc(frame="panda_link8", q=rel, tol=(1e-6,) * 3)]), "c")
    other = q.copy()
    other[panda_pm.model.active_joint_names.index("panda_joint1")] += 1.0  # the whole arm turns: the hand stays fixed to link8
    assert pc.satisfied(panda_pm, np.stack([q, other])).all()
    with pytest.raises(PlanningError, match="unknown frame 'nowhere'"):
        configure_constraints(panda_pm, _c(orientation_constraints=[_oc(frame="nowhere")]), "c")


def test_euler_angles_match_scipy_away_from_singularities():
    from setup_assist.runtime.constraints import _euler_xyz

    rng = np.random.default_rng(0)
    ang = rng.uniform([-math.pi, -1.4, -math.pi], [math.pi, 1.4, math.pi], size=(200, 3))
    R = Rotation.from_euler("XYZ", ang).as_matrix()
    e, regular = _euler_xyz(R)
    assert regular.all() and np.allclose(e, ang, atol=1e-9)


def test_position_constraint_regions_offset_and_mobile_frame(panda_pm):
    q = panda_pm.named_state("arm", "ready")
    T = panda_pm.kin.forward(q[None])[0]
    hand = T[panda_pm.model.link_index("panda_hand")]
    tip = hand[:3, :3] @ np.array([0, 0, 0.1]) + hand[:3, 3]  # 10 cm along the hand's z

    def pos(kind, dims, center, offset=(0, 0, 0), frame="world"):
        return {
            "header": {"frame_id": frame},
            "link_name": "panda_hand",
            "target_point_offset": dict(zip("xyz", offset)),
            "constraint_region": {
                "primitives": [{"type": kind, "dimensions": list(dims)}],
                "primitive_poses": [{"position": dict(zip("xyz", center)), "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}],
                "meshes": [],
                "mesh_poses": [],
            },
            "weight": 1.0,
        }

    def sat(c):
        return bool(configure_constraints(panda_pm, _c(position_constraints=[c]), "c").satisfied(panda_pm, q[None])[0])

    assert sat(pos(1, (0.02, 0.02, 0.02), hand[:3, 3]))
    assert not sat(pos(1, (0.02, 0.02, 0.02), hand[:3, 3] + [0.011, 0, 0]))
    assert sat(pos(2, (0.012,), hand[:3, 3] + [0.011, 0, 0]))
    assert sat(pos(3, (0.1, 0.005), hand[:3, 3] + [0, 0, 0.045]))  # cylinder: height, radius (z axis)
    assert not sat(pos(2, (0.01,), hand[:3, 3], offset=(0, 0, 0.1)))
    assert sat(pos(2, (0.01,), tip, offset=(0, 0, 0.1)))
    # a region posed in a link's frame moves with it: the offset point is always at its center
    assert sat(pos(2, (0.01,), (0, 0, 0.1), offset=(0, 0, 0.1), frame="panda_hand"))
    assert not sat(pos(2, (0.01,), (0, 0, 0.1), frame="panda_hand"))
    with pytest.raises(PlanningError, match="CONE regions are not supported"):
        sat(pos(4, (0.1, 0.1), tip))
    with pytest.raises(PlanningError, match="no frame specified"):
        sat(pos(2, (0.1,), tip, frame=""))


def test_single_state_errors_equal_the_batched_ones(panda_pm):
    from setup_assist.runtime.constraints import OrientationConstraint

    rng = np.random.default_rng(4)
    R = Rotation.random(300, random_state=5).as_matrix()
    R[:20] = Rotation.from_euler("XYZ", np.c_[rng.uniform(-3, 3, 20), np.full(20, math.pi / 2), rng.uniform(-3, 3, 20)]).as_matrix()
    T = np.repeat(np.eye(4)[None, None], len(R), axis=0)
    T[:, 0, :3, :3] = R
    for par in (0, 1):
        c = OrientationConstraint("l", 0, Rotation.random(random_state=6).as_matrix(), (0.3, 0.2, 0.1), par)
        batch = c.errors_fk(T)
        one = np.array([c.errors_one(r) for r in R])
        assert np.allclose(batch, one, atol=1e-12)


def test_joint_path_constraint_narrows_sampling_and_holds(panda_pm, panda_validity):
    from setup_assist.runtime.constrained_ompl import constraint_mode

    hold = """path_constraints:
  joint_constraints:
    - {joint_name: panda_joint4, position: -1.5, tolerance_above: 1.2, tolerance_below: 1.0, weight: 1.0}
"""
    text = _request(goal=[0.0, 0.3, 0.0, -0.5, 0.0, 1.0, 0.785], path=hold).replace(f"position: {START}", "position: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]")
    spec, res = _plan(panda_pm, panda_validity, text)
    assert constraint_mode(panda_pm, "arm", spec.request.path_constraints) == "rejection"
    assert res.success and res.facts["path_constraints"] == "rejection", res.message
    k = list(res.trajectory.joint_names).index("panda_joint4")
    P = sample_positions(res.trajectory, 0.005)
    assert P[:, k].min() >= -2.5 - 1e-9 and P[:, k].max() <= -0.3 + 1e-9
    # a goal outside the allowed interval is refused before planning
    with pytest.raises(PlanningError, match=r"goal state is invalid: joint constraint path_constraints.joint_constraints\[0\]: panda_joint4 = -0.1"):
        _plan(panda_pm, panda_validity, text.replace("position: -0.5, tolerance_above: 0.001", "position: -0.1, tolerance_above: 0.001"))


def test_constrained_planning_leaks_no_ompl_objects(panda_pkg, panda_erd, tmp_path):
    import subprocess
    import sys

    req = tmp_path / "up.yaml"
    req.write_text(_request())
    scene = tmp_path / "box.yaml"
    scene.write_text("- {name: box, type: box, size: [0.3, 0.06, 0.5], pose: [0.5, 0, 0.25, 0, 0, 0, 1]}\n")
    code = f"""
from setup_assist.cli import main
assert main(["plan", {str(panda_pkg)!r}, "--package-path", {str(panda_erd.share)!r}, "--request", {str(req)!r}, "--scene", {str(scene)!r}, "--seed", "3", "-q"]) == 0
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "leaked" not in out.stderr, out.stderr[-2000:]


def test_projection_penalty_one_state_equals_the_batch(panda_pm):
    """The per-state path the projection calls equals the batched one (mobile frame, every region kind)."""
    from setup_assist.runtime.constrained_ompl import ConstraintPenalty

    region = {
        "primitives": [{"type": 1, "dimensions": [0.05, 0.1, 0.04]}, {"type": 2, "dimensions": [0.03]}, {"type": 3, "dimensions": [0.03, 0.05]}],
        "primitive_poses": [{"position": {"x": 0.0, "y": 0.0, "z": 0.1}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}] * 3,
        "meshes": [],
        "mesh_poses": [],
    }
    pos = {"header": {"frame_id": "panda_link5"}, "link_name": "panda_link8", "target_point_offset": {"x": 0.01, "y": 0.02, "z": 0.03}, "constraint_region": region, "weight": 1.0}
    pc = configure_constraints(panda_pm, _c(position_constraints=[pos], orientation_constraints=[_oc(frame="panda_link3", par=1), _oc(q=(1.0, 0, 0, 0))]), "c")
    g = panda_pm.group("arm")
    pen = ConstraintPenalty(panda_pm, pc, panda_pm.start_state(), g.indices)
    lo, hi = panda_pm.limits.position[g.indices].T
    X = np.random.default_rng(2).uniform(lo, hi, size=(200, len(lo)))
    batch = pen(X)
    assert (batch > 0).any() and (batch == 0).any()
    assert np.allclose(batch, [pen.one(x) for x in X], atol=1e-12)
    # and the small-batch (pinocchio) FK decides as the batched numpy FK
    Q = np.repeat(panda_pm.start_state()[None], len(X), axis=0)
    Q[:, g.indices] = X
    assert (pc.satisfied(panda_pm, Q) == np.concatenate([pc.satisfied(panda_pm, Q[i : i + 4]) for i in range(0, len(Q), 4)])).all()
