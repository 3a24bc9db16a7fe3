# Parameters of moveit_py (MoveItPy) and MoveItCpp, in the shape of the moveit2 tutorials.
# Load them with MoveItConfigsBuilder("demo_arm").moveit_cpp(file_path="config/moveit_cpp.yaml")
# and pass moveit_config.to_dict() to the node that creates MoveItPy.
planning_scene_monitor_options:
  name: "planning_scene_monitor"
  robot_description: "robot_description"
  joint_state_topic: "/joint_states"
  attached_collision_object_topic: "/moveit_cpp/planning_scene_monitor"
  publish_planning_scene_topic: "/moveit_cpp/publish_planning_scene"
  monitored_planning_scene_topic: "/moveit_cpp/monitored_planning_scene"
  wait_for_initial_state_timeout: 10.0

planning_pipelines:
  pipeline_names: ["ompl", "pilz_industrial_motion_planner"]

# The request PlanningComponent.plan() sends when given no parameters.
plan_request_params:
  planning_attempts: 1
  planning_pipeline: ompl
  planner_id: RRTConnect
  max_velocity_scaling_factor: 0.1
  max_acceleration_scaling_factor: 0.1
  planning_time: 1.0

# One request per pipeline: PlanRequestParameters(moveit, "<namespace>"), or several of them at
# once with MultiPipelinePlanRequestParameters(moveit, [...]) (parallel planning).
ompl_rrtconnect:
  plan_request_params:
    planning_attempts: 1
    planning_pipeline: ompl
    planner_id: RRTConnect
    max_velocity_scaling_factor: 0.1
    max_acceleration_scaling_factor: 0.1
    planning_time: 1.0
pilz_ptp:
  plan_request_params:
    planning_attempts: 1
    planning_pipeline: pilz_industrial_motion_planner
    planner_id: PTP
    max_velocity_scaling_factor: 0.1
    max_acceleration_scaling_factor: 0.1
    planning_time: 1.0
pilz_lin:
  plan_request_params:
    planning_attempts: 1
    planning_pipeline: pilz_industrial_motion_planner
    planner_id: LIN
    max_velocity_scaling_factor: 0.1
    max_acceleration_scaling_factor: 0.1
    planning_time: 1.0
