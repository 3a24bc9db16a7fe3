"""The severity rule of ``validate`` and, for every check, the consequence that sets its severity.

* **error**: MoveIt fails at launch, or fails on a default request (plan or execute a group the
  package defines, from the default start state, with the group's default planner, scaling and
  kinematics solver); also a finding that leaves a collision unchecked (safety first).
* **warning**: fails only when a user picks it (a planner config, a named pose, an end effector),
  or a likely mistake that MoveIt tolerates.
* **info**: worth knowing.

:data:`CONSEQUENCE` says, for each check id of :data:`setup_assist.validate.checks.CHECKS`, what
happens in MoveIt; docs/validate-ci.md shows it next to each check, and a test keeps the two in
step. Where one id covers cases with different consequences the finding carries its own severity
(see the notes in the text).
"""

from __future__ import annotations

RULE = (
    "error: MoveIt fails at launch or on a default request (or a collision goes unchecked); "
    "warning: fails only when a user picks it, or a likely mistake; info: worth knowing"
)

#: ``{check id: what happens in MoveIt}``, the reason for the check's severity.
CONSEQUENCE: dict[str, str] = {
    # files
    "setup-assistant-missing": "MoveIt falls back to config/<robot>.urdf/.srdf with a warning; the Setup Assistant cannot re-open the package (info when a launch file names both files)",
    "setup-assistant-schema": "moveit_configs_utils indexes the entries and raises at launch",
    "yaml-parse": "the loader raises at launch",
    "yaml-duplicate-key": "loads; the last value silently wins (likely a mistake)",
    "urdf-missing": "no robot_description: move_group waits for the topic and cannot plan",
    "urdf-package-not-found": "get_package_share_directory raises at launch",
    "srdf-missing": "load_xacro raises at launch",
    "kinematics-missing": "load_yaml raises at launch",
    "joint-limits-missing": "load_yaml raises at launch",
    "pilz-limits-missing": "the default pipelines include Pilz: load_yaml raises at launch",
    "controllers-missing": "MoveIt starts without controllers; executing fails (a likely gap, often on purpose in simulation-only packages)",
    "controllers-ambiguous": "moveit_configs_utils raises RuntimeError at launch",
    "controllers-wrong-file": "MoveIt reads ros2_controllers.yaml as its controller list: no controllers, every execution fails",
    "controllers-ignored-file": "MoveIt never reads it",
    "ompl-planning-missing": "MoveIt uses its OMPL defaults (RRTConnect for every group); plans work",
    "launch-unreadable": "the file cannot be read statically; MoveIt may still run it",
    "launch-unresolved": "the value is known only when the launch runs",
    "launch-other-package": "the chain configures another package",
    "package-xml-missing": "colcon cannot build or install the package: ros2 launch cannot find it",
    "cmake-install-incomplete": "without config/ in share/ MoveIt's loaders raise at launch (warning: only .setup_assistant missing, which falls back)",
    "jump-threshold-zero": "Cartesian paths may flip between IK branches at full speed (unsafe)",
    "pilz-schema": "the Pilz planner fails to initialize; only requests that pick Pilz fail",
    "warehouse-dependency": "the package does not build on distros without warehouse_ros_mongo",
    # robot
    "urdf-load": "robot_description does not load: nothing plans",
    "mesh-uri-relative": "resource_retriever cannot load it: a collision mesh is left out, its collisions go unchecked (warning: a visual mesh)",
    "link-visual-only": "the link is never collision-checked (often intended)",
    "absurd-joint-range": "random configurations and planner bounds cover only a window of the range (docs/untrusted-input.md)",
    "degenerate-collision-mesh": "hull-based checks use a box slightly thicker than the mesh (conservative)",
    "velocity-limit-urdf-zero": "time parameterization of every trajectory of the group fails",
    # SRDF
    "srdf-parse": "srdfdom refuses the SRDF: MoveIt has no semantic model",
    "srdf-element-skipped": "srdfdom logs an error, skips the element and loads the rest",
    "srdf-unknown-element": "srdfdom ignores the element (a typo loses its content)",
    "srdf-robot-name": "srdfdom logs an error and loads the SRDF anyway",
    "srdf-other-robot": "most groups and pairs are dropped: default requests fail",
    "srdf-unknown-link": "srdfdom drops the element naming it (end effector, virtual joint)",
    "srdf-unknown-joint": "srdfdom drops the element naming it (passive joint, pose value)",
    "srdf-unknown-group": "a subgroup: srdfdom drops the whole group (error); an end effector or state: only that is dropped (warning)",
    "srdf-group-cycle": "srdfdom drops the groups of the cycle: requests for them fail",
    "srdf-duplicate-group": "one definition is ignored (likely a mistake)",
    "srdf-duplicate-state": "one pose is ignored (likely a mistake)",
    "group-chain-broken": "srdfdom drops the chain: the group is empty or wrong, its requests fail",
    "group-no-variables": "nothing to plan for the group (fine for an end-effector group)",
    "group-multi-dof": "MoveIt plans it; only the bundled runtime cannot",
    "virtual-joint-child": "MoveIt skips the virtual joint with a warning (robot fixed at its root link)",
    "virtual-joint-type": "srdfdom assumes 'fixed' with an error message",
    "end-effector-parent": "the end effector is attached inside its own group (likely a mistake)",
    "passive-joint-mimic": "MoveIt will not plan for the joint",
    "acm-unknown-link": "srdfdom warns and skips the entry",
    "acm-link-no-geometry": "the entry has no effect (stale, or for another URDF)",
    "acm-duplicate": "no effect (likely a copy-paste mistake)",
    "acm-contradiction": "disabled wins in MoveIt (likely a mistake)",
    "acm-self-pair": "no effect",
    "acm-empty": "adjacent links that touch make every state invalid (likely; run setup-assist collisions)",
    "acm-adjacent-enabled": "adjacent links that touch make every state invalid (likely)",
    "pose-unknown-joint": "MoveIt rejects that named state; only requests for it fail",
    "pose-incomplete": "the unset joints keep their current values when the pose is used",
    "pose-out-of-bounds": "planning to that pose fails",
    "pose-in-collision": "planning to that pose fails",
    "collision-check-unavailable": "our collision checks could not run (not a package defect)",
    # kinematics.yaml
    "kinematics-schema": "the group's IK solver does not load: pose goals of the group fail",
    "kinematics-unknown-group": "MoveIt ignores the entry (likely a rename)",
    "kinematics-solver-none": "no IK plugin 'None': pose goals of the group fail",
    "kinematics-solver-unknown": "may be a third-party plugin; if not installed, pose goals fail",
    "kinematics-group-not-chain": "chain solvers refuse non-chain groups: pose goals fail (likely)",
    "kinematics-timeout": "IK may give up early or stall (likely a typo)",
    "kinematics-missing-for-arm": "no pose goals or Cartesian paths for the group",
    # joint_limits.yaml
    "joint-limits-schema": "ROS parameters of the wrong type: move_group fails at launch",
    "joint-limits-unknown-joint": "MoveIt ignores the entry (likely a rename)",
    "joint-limits-unknown-key": "MoveIt ignores the key (likely a typo)",
    "joint-limits-joint-missing": "the URDF limits apply",
    "joint-limits-position-wider": "MoveIt uses the wider bounds the hardware may refuse",
    "velocity-limit-nonpositive": "time parameterization fails for the group",
    "acceleration-limit-nonpositive": "time parameterization fails for the group",
    "acceleration-limits-missing": "TOTG assumes 1.0 rad/s² with a warning",
    "scaling-factor-range": "MoveIt warns and uses 1.0",
    # ompl_planning.yaml
    "ompl-schema": "the OMPL pipeline fails to initialize: no planning",
    "ompl-unknown-key": "MoveIt ignores the key (likely a typo)",
    "ompl-unknown-group": "MoveIt ignores the settings (likely a rename)",
    "ompl-planner-unknown": "a group's default: its default requests fail (error); else only requests that select it (warning)",
    "ompl-planner-unsupported": "MoveIt runs it; the bundled runtime cannot (warning when a group default, else info)",
    "ompl-param-unknown": "MoveIt ignores the parameter",
    "ompl-config-missing": "a default_planner_config: default requests fail (error); a planner_configs entry: only when selected (warning)",
    "ompl-pipeline": "moveit_configs_utils' defaults or a distro mix-up: may fail on one distro",
    "projection-evaluator-joint": "planners that need a projection fail: error when it is the group's default planner",
    # controllers
    "controllers-schema": "the controller manager reads no controllers: executions fail",
    "controllers-manager": "no or an unknown controller manager plugin: executions fail",
    "controller-missing-entry": "a listed controller without its block is dropped: executions fail (warning: a block that is not listed)",
    "controller-type": "the simple manager skips a controller of an unknown type",
    "controller-action-ns-missing": "the simple manager drops the controller: executions of its joints fail",
    "controller-unknown-joint": "trajectories for the controller are refused: executions fail",
    "controller-mimic-joint": "mimic joints follow their master; commanding one fails",
    "controller-name-mismatch": "the demo launch cannot spawn the controller: executions fail",
    "controller-joints-mismatch": "the action server refuses trajectories for other joints: executions fail",
    "group-not-controlled": "executing the group's trajectories fails",
    "ros2-controllers-missing": "MoveIt does not read it; the demo launch does (fine in a separate bringup package)",
    "ros2-controllers-schema": "the controller manager cannot load the controllers: executions fail",
    "ros2-joint-state-broadcaster": "no /joint_states from ros2_control: MoveIt has no current state (likely)",
    "initial-positions": "ros2_control starts out of bounds or ignores the value (likely)",
    # planning pipelines' adapters
    "adapter-unknown": "pluginlib cannot load the adapter: the pipeline does not load, its requests fail",
    "adapter-unsupported": "MoveIt runs it; the bundled runtime does not, so its plans may differ from MoveIt's",
    "adapter-schema": "ROS parameters of the wrong type: the pipeline fails at launch",
    # execution through the controllers
    "execution-joint-unowned": "executing the group's trajectories fails",
    "execution-joint-owned-twice": "ros2_control cannot activate both controllers: executions fail",
    "execution-action-ns": "MoveIt waits for an action server that does not exist: executions fail",
    "execution-controller-type": "the goal type does not match the controller's action: executions fail",
    "execution-interface-missing": "the controller does not activate: executions fail",
    "execution-partial-goal": "the controller rejects goals for part of its joints unless allow_partial_joints_goal (only that group's)",
    "execution-duration-scaling": "MoveIt's duration monitoring aborts executions",
    "execution-simulation": "executing a default plan fails against the simulated controllers",
    "pilz-lin-refused": "only requests that pick Pilz LIN fail",
    # sensed world (22b)
    "sensors3d-schema": "moveit_configs_utils raises, or the occupancy map monitor loads no sensor: obstacles go unseen",
    "sensors3d-unknown-plugin": "pluginlib cannot load the updater: that sensor never updates the octomap, obstacles go unseen",
    "sensors3d-missing-param": "setParams fails: the updater is not loaded, obstacles go unseen",
    "sensors3d-invalid-param": "rclcpp refuses the parameter type, or the value drops every point (max_range <= 0): obstacles go unseen",
    "sensors3d-unknown-param": "the updater never reads it; a misspelt parameter keeps its default",
    "sensors3d-octomap-param": "the map is not built as intended (rclcpp refuses the type, or resolution <= 0)",
    "octomap-start-collision": "the robot sees itself in the octomap: CheckStartStateCollision refuses every request from the current state",
    # moveit_cpp.yaml (22b)
    "moveit-cpp-missing": "move_group is unaffected; a moveit_py script has to bring its own MoveItPy parameters",
    "moveit-cpp-schema": "MoveItCpp loads no pipeline (or rclcpp refuses a parameter type): MoveItPy raises at start",
    "moveit-cpp-unknown-pipeline": "MoveItCpp cannot load the pipeline: MoveItPy raises, or requests naming it fail",
    "moveit-cpp-unknown-planner": "OMPL logs an error and plans with the group's default planner; Pilz refuses every such request (error)",
    "moveit-cpp-unknown-group": "the per-group settings never apply",
    # dynamic
    "dynamic-named-pose-plan": "planning between those two poses fails; only requests for them",
    "dynamic-random-plan": "queries with a known free path fail (error when all do)",
    "dynamic-no-valid-samples": "no collision-free state: every request fails",
    "dynamic-time-parameterization": "every execution needs a timed trajectory: fails",
    "dynamic-adapter-chain": "move_group cannot load the OMPL pipeline: every OMPL request fails",
    "dynamic-skipped": "nothing was planned for the group",
    # request files (--requests)
    "request-invalid": "`ros2 action send_goal` refuses the field, or move_group refuses the request (unknown group, joint, link, frame; no planning time)",
    "request-unsupported": "MoveIt may plan it; the bundled runtime cannot check it (CHOMP/STOMP, visibility constraints, mesh regions, attached objects)",
    "request-failed": "the request the users send fails on the real robot's move_group too (start or goal refused, no plan, a violated constraint)",
    "request-planned": "planner, planning time and trajectory duration of the request",
    "request-none": "nothing was checked (a wrong folder?)",
}
