"""The registry of validation checks: stable ids, default severity, what each one means.

Every finding ``validate`` reports carries one of these ids (a test asserts it). ``stage`` says
what the check needs: ``files`` (the package alone), ``urdf`` (the robot loads), ``srdf`` (the
SRDF parses), ``model`` (both), ``collision`` (a collision checker), ``dynamic`` (planning).
Checks of a stage that could not run are reported as skipped.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class CheckInfo:
    """One check: ``id``, default ``severity``, ``stage`` and a one-line ``title``."""

    id: str
    severity: str
    stage: str
    title: str


_TABLE = [
    # --- package files (moveit_configs_utils' discovery) -------------------------------------
    ("setup-assistant-missing", "warning", "files", ".setup_assistant is missing (MoveIt falls back to config/<robot>.urdf/.srdf)"),
    ("setup-assistant-schema", "error", "files", ".setup_assistant urdf/srdf entries have the wrong types"),
    ("yaml-parse", "error", "files", "a YAML file does not parse"),
    ("yaml-duplicate-key", "warning", "files", "a YAML mapping has the same key twice (the last one silently wins)"),
    ("urdf-missing", "error", "files", "no robot description MoveIt can find (config/<robot>.urdf.xacro, .setup_assistant, config/<robot>.urdf)"),
    ("urdf-package-not-found", "error", "files", "the URDF's ROS package (from .setup_assistant) is not found"),
    ("srdf-missing", "error", "files", "the SRDF is missing (moveit_configs_utils raises)"),
    ("kinematics-missing", "error", "files", "config/kinematics.yaml is missing (moveit_configs_utils raises)"),
    ("joint-limits-missing", "error", "files", "config/joint_limits.yaml is missing (moveit_configs_utils raises)"),
    ("pilz-limits-missing", "error", "files", "config/pilz_cartesian_limits.yaml is missing (the default Pilz pipeline raises)"),
    ("controllers-missing", "warning", "files", "no config/*_controllers.yaml: MoveIt cannot execute trajectories"),
    ("controllers-ambiguous", "error", "files", "several *_controllers.yaml and none MoveIt's precedence picks (RuntimeError)"),
    ("controllers-wrong-file", "error", "files", "MoveIt would load ros2_controllers.yaml as its controller configuration"),
    ("controllers-ignored-file", "info", "files", "a *_controllers.yaml that MoveIt's precedence rule ignores"),
    ("ompl-planning-missing", "warning", "files", "config/ompl_planning.yaml is missing: every group plans with default RRTConnect"),
    ("launch-unreadable", "info", "files", "a launch/*.py file could not be read statically for MoveItConfigsBuilder calls"),
    ("launch-unresolved", "info", "files", "a MoveItConfigsBuilder argument is not a literal (known only at launch); read as absent"),
    ("launch-other-package", "info", "files", "a MoveItConfigsBuilder chain configures another package; its paths are not used"),
    ("package-xml-missing", "error", "files", "no package.xml: colcon cannot build or install it, so MoveIt cannot launch it"),
    ("cmake-install-incomplete", "error", "files", "CMakeLists.txt does not install config/ (MoveIt reads it from share/); warning for .setup_assistant only"),
    ("jump-threshold-zero", "error", "files", "a jump_threshold of 0 disables the joint-space jump check (dangerous)"),
    ("pilz-schema", "warning", "files", "pilz_cartesian_limits.yaml lacks a key or has an out-of-range value"),
    ("warehouse-dependency", "warning", "files", "package.xml depends on warehouse_ros_mongo, unavailable on several distros"),
    # --- robot description ----------------------------------------------------------------
    ("urdf-load", "error", "urdf", "the URDF/xacro does not load (xacro error, missing package or mesh, invalid URDF)"),
    ("mesh-uri-relative", "error", "urdf", "a collision mesh filename is a relative path, which MoveIt (resource_retriever) cannot resolve (warning for a visual mesh)"),
    ("link-visual-only", "info", "urdf", "a link has visual but no collision geometry: MoveIt ignores it for collisions"),
    ("absurd-joint-range", "warning", "urdf", "a joint range is wider than 50 rad or m: sampling and planning search a window of it"),
    ("degenerate-collision-mesh", "warning", "urdf", "a collision mesh is flat, colinear or a point: a thin box stands in for its convex hull"),
    ("velocity-limit-urdf-zero", "error", "model", "a joint has no usable velocity limit (URDF velocity 0 and none in joint_limits.yaml)"),
    # --- SRDF ------------------------------------------------------------------------------
    ("srdf-parse", "error", "srdf", "the SRDF does not parse"),
    ("srdf-element-skipped", "warning", "srdf", "an SRDF element srdfdom skips (missing attribute, bad value); the rest loads"),
    ("srdf-unknown-element", "warning", "srdf", "an element MoveIt does not know (ignored by srdfdom; a typo drops content)"),
    ("srdf-robot-name", "warning", "model", "the SRDF's robot name differs from the URDF's"),
    ("srdf-other-robot", "error", "model", "most names in the SRDF are not in the URDF: an SRDF for another robot"),
    ("srdf-unknown-link", "warning", "model", "the SRDF names a link the URDF does not have"),
    ("srdf-unknown-joint", "warning", "model", "the SRDF names a joint the URDF does not have"),
    ("srdf-unknown-group", "error", "srdf", "a subgroup names an undefined group (the group is dropped); warning for an end effector or state"),
    ("srdf-group-cycle", "error", "srdf", "a group contains itself through subgroups"),
    ("srdf-duplicate-group", "warning", "srdf", "two groups have the same name"),
    ("srdf-duplicate-state", "warning", "srdf", "two group states of one group have the same name"),
    ("group-chain-broken", "error", "model", "a group's chain is not connected (tip not below base)"),
    ("group-no-variables", "warning", "model", "a group has no active joints to plan for"),
    ("group-multi-dof", "info", "model", "a group contains floating/planar joints the bundled runtime cannot plan"),
    ("virtual-joint-child", "warning", "model", "a virtual joint's child link is not the URDF's root link"),
    ("virtual-joint-type", "warning", "srdf", "a virtual joint type other than fixed, floating or planar"),
    ("end-effector-parent", "warning", "model", "an end effector's parent link belongs to its own group"),
    ("passive-joint-mimic", "info", "model", "a passive joint that is not a mimic joint"),
    ("acm-unknown-link", "warning", "model", "a disable_collisions entry names a link the URDF does not have"),
    ("acm-link-no-geometry", "warning", "model", "a disable_collisions entry names a link without collision geometry"),
    ("acm-duplicate", "warning", "srdf", "a disable_collisions pair appears twice"),
    ("acm-contradiction", "warning", "srdf", "a pair is both enabled and disabled"),
    ("acm-self-pair", "warning", "srdf", "a disable_collisions entry pairs a link with itself"),
    ("acm-empty", "warning", "model", "no disable_collisions entries although the robot has links that touch"),
    ("acm-adjacent-enabled", "warning", "model", "links joined by a joint are not disabled (they usually touch)"),
    ("pose-unknown-joint", "warning", "model", "a group state sets a joint that is not in its group"),
    ("pose-incomplete", "warning", "model", "a group state leaves some of its group's joints unset"),
    ("pose-out-of-bounds", "warning", "model", "a group state is outside the joint bounds"),
    ("pose-in-collision", "warning", "collision", "a group state is in collision (pairs the ACM enables)"),
    ("collision-check-unavailable", "warning", "collision", "the collision checker could not be built; collision checks skipped"),
    # --- kinematics.yaml -------------------------------------------------------------------
    ("kinematics-schema", "error", "files", "kinematics.yaml has wrong types or misses kinematics_solver"),
    ("kinematics-unknown-group", "warning", "srdf", "kinematics.yaml configures a group the SRDF does not define"),
    ("kinematics-solver-none", "error", "files", "kinematics_solver is 'None' (MSA's unset default)"),
    ("kinematics-solver-unknown", "warning", "files", "kinematics_solver is not a known plugin"),
    ("kinematics-group-not-chain", "warning", "model", "a chain-only solver (KDL) for a group that is not a serial chain"),
    ("kinematics-timeout", "warning", "files", "kinematics_solver_timeout is implausible (< 1 ms or > 5 s)"),
    ("kinematics-missing-for-arm", "info", "model", "a chain group without a kinematics solver (no pose goals)"),
    # --- joint_limits.yaml -----------------------------------------------------------------
    ("joint-limits-schema", "error", "files", "joint_limits.yaml has wrong types or structure"),
    ("joint-limits-unknown-joint", "warning", "urdf", "joint_limits.yaml names a joint the URDF does not have"),
    ("joint-limits-unknown-key", "warning", "urdf", "joint_limits.yaml has a key MoveIt does not read"),
    ("joint-limits-joint-missing", "warning", "urdf", "an active joint has no joint_limits.yaml entry"),
    ("joint-limits-position-wider", "warning", "urdf", "joint_limits.yaml position limits are wider than the URDF's"),
    ("velocity-limit-nonpositive", "error", "urdf", "a max_velocity is zero or negative"),
    ("acceleration-limit-nonpositive", "error", "urdf", "a max_acceleration is zero or negative"),
    ("acceleration-limits-missing", "warning", "urdf", "a joint has no acceleration limit: time parameterization fails"),
    ("scaling-factor-range", "warning", "files", "a default scaling factor is not in (0, 1]"),
    # --- ompl_planning.yaml ----------------------------------------------------------------
    ("ompl-schema", "error", "files", "ompl_planning.yaml has wrong types or structure"),
    ("ompl-unknown-key", "warning", "files", "a group entry of ompl_planning.yaml has a key MoveIt does not read"),
    ("ompl-unknown-group", "warning", "srdf", "ompl_planning.yaml configures a group the SRDF does not define"),
    ("ompl-planner-unknown", "error", "files", "a planner type MoveIt does not register (warning when no group uses it by default)"),
    ("ompl-planner-unsupported", "warning", "files", "a planner (or parameter) the bundled runtime cannot run (MoveIt may still)"),
    ("ompl-param-unknown", "warning", "files", "a planner parameter the planner does not have (MoveIt ignores it)"),
    ("ompl-config-missing", "error", "files", "a default_planner_config names an undefined config (warning for a planner_configs list entry)"),
    ("ompl-pipeline", "warning", "files", "the pipeline block (planning_plugins, adapters) is missing or mixes Humble and Jazzy schemas"),
    ("projection-evaluator-joint", "error", "model", "projection_evaluator names joints outside the group (warning unless the default planner needs it)"),
    # --- controllers -----------------------------------------------------------------------
    ("controllers-schema", "error", "files", "moveit_controllers.yaml has wrong types or structure"),
    ("controllers-manager", "warning", "files", "moveit_controller_manager is missing or not a known manager"),
    ("controller-missing-entry", "error", "files", "a controller in controller_names has no entry (warning: an entry that is not listed)"),
    ("controller-type", "warning", "files", "a controller type MoveIt's simple manager does not know"),
    ("controller-action-ns-missing", "error", "files", "a controller has no action_ns"),
    ("controller-unknown-joint", "error", "urdf", "a controller lists a joint the URDF does not have"),
    ("controller-mimic-joint", "warning", "urdf", "a controller commands a mimic joint"),
    ("controller-name-mismatch", "error", "files", "a MoveIt controller is not defined in ros2_controllers.yaml (spawning fails)"),
    ("controller-joints-mismatch", "error", "files", "a controller's joints differ between moveit_controllers.yaml and ros2_controllers.yaml"),
    ("group-not-controlled", "error", "model", "a group's active joints are not all covered by controllers"),
    ("ros2-controllers-missing", "info", "files", "moveit_controllers.yaml without config/ros2_controllers.yaml"),
    ("ros2-controllers-schema", "error", "files", "ros2_controllers.yaml has wrong structure or a controller without type"),
    ("ros2-joint-state-broadcaster", "warning", "files", "ros2_controllers.yaml defines no joint_state_broadcaster"),
    ("initial-positions", "warning", "urdf", "initial_positions.yaml names unknown joints or values out of bounds"),
    # --- dynamic ---------------------------------------------------------------------------
    ("dynamic-named-pose-plan", "warning", "dynamic", "planning between two named poses failed"),
    ("dynamic-random-plan", "warning", "dynamic", "planning between random valid configurations failed for some queries"),
    ("dynamic-no-valid-samples", "error", "dynamic", "no random collision-free configuration of the group could be found"),
    ("dynamic-time-parameterization", "error", "dynamic", "time parameterization failed for the group's plans"),
    ("dynamic-adapter-chain", "error", "dynamic", "the OMPL pipeline's adapter chain does not load: every dynamic query is refused"),
    ("dynamic-skipped", "info", "dynamic", "dynamic checks of a group were skipped"),
]

from setup_assist.validate.execution import ROWS as _EXECUTION_ROWS  # noqa: E402

_TABLE += _EXECUTION_ROWS

from setup_assist.validate.sensing import ROWS as _SENSING_ROWS  # noqa: E402

_TABLE += _SENSING_ROWS

from setup_assist.validate.moveit_cpp import ROWS as _MOVEIT_CPP_ROWS  # noqa: E402

_TABLE += _MOVEIT_CPP_ROWS
from setup_assist.validate.requests import ROWS as _REQUEST_ROWS  # noqa: E402

_TABLE += _REQUEST_ROWS
from setup_assist.validate.task import ROWS as _TASK_ROWS  # noqa: E402

_TABLE += _TASK_ROWS

#: ``{id: CheckInfo}`` of every check, in documentation order.
CHECKS: dict[str, CheckInfo] = {row[0]: CheckInfo(*row) for row in _TABLE}

#: Kinematics plugins that exist in MoveIt 2 and common third-party packages.
KNOWN_KINEMATICS_PLUGINS = (
    "kdl_kinematics_plugin/KDLKinematicsPlugin",
    "trac_ik_kinematics_plugin/TRAC_IKKinematicsPlugin",
    "pick_ik/PickIkPlugin",
    "bio_ik/BioIKKinematicsPlugin",
    "cached_ik_kinematics_plugin/CachedKDLKinematicsPlugin",
    "cached_ik_kinematics_plugin/CachedTRACKinematicsPlugin",
    "lma_kinematics_plugin/LMAKinematicsPlugin",
    "srv_kinematics_plugin/SrvKinematicsPlugin",
)
#: Solvers that need the group to be one serial chain.
CHAIN_SOLVERS = (
    "kdl_kinematics_plugin/KDLKinematicsPlugin",
    "lma_kinematics_plugin/LMAKinematicsPlugin",
    "cached_ik_kinematics_plugin/CachedKDLKinematicsPlugin",
    "trac_ik_kinematics_plugin/TRAC_IKKinematicsPlugin",
)
KNOWN_CONTROLLER_MANAGERS = (
    "moveit_simple_controller_manager/MoveItSimpleControllerManager",
    "moveit_ros_control_interface/Ros2ControlManager",
)
KNOWN_CONTROLLER_TYPES = ("FollowJointTrajectory", "GripperCommand", "ParallelGripperCommand")
