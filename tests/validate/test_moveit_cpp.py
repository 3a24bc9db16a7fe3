"""validate checks moveit_cpp.yaml (moveit_py's parameters) against the package."""

from __future__ import annotations

from setup_assist.runtime.package import PackageOptions
from setup_assist.validate import ValidateOptions, validate_config

BAD = """\
planning_scene_monitor_options:
  name: "planning_scene_monitor"
planning_pipelines:
  pipeline_names: ["ompl", "trajopt", "pilz_industrial_motion_planner"]
plan_request_params:
  planning_attempts: 1
  planning_pipeline: ompl
  planner_id: "RRTConnectkConfigDefault"
pilz_arc:
  plan_request_params:
    planning_pipeline: pilz_industrial_motion_planner
    planner_id: "ARC"
chomp_req:
  plan_request_params:
    planning_pipeline: chomp
    planning_time: "fast"
ompl:
  planner_configs:
    Mine:
      type: geometric::RRT
  manipulator:
    planner_configs: [Mine]
mine:
  plan_request_params:
    planning_pipeline: ompl
    planner_id: Mine
"""


def _findings(pkg, paths, prefix="moveit-cpp"):
    r = validate_config(pkg, ValidateOptions(package=PackageOptions(package_paths=paths), dynamic=False))
    return {(f.code, f.line, f.severity) for f in r.findings if f.code.startswith(prefix)}, r


def test_generated_and_handmade_files_are_clean(gen_panda, handmade_panda):
    for pkg, paths in (gen_panda, handmade_panda):
        got, r = _findings(pkg, paths)
        assert got == set(), [str(f) for f in r.findings if f.code.startswith("moveit-cpp")]


def test_findings_with_lines(handmade_panda, copy_pkg):
    root, paths = handmade_panda
    pkg = copy_pkg(root)
    (pkg / "config" / "moveit_cpp.yaml").write_text(BAD)
    got, r = _findings(pkg, paths)
    assert got == {
        ("moveit-cpp-unknown-pipeline", 4, "error"),  # trajopt: no config/trajopt_planning.yaml, not a default
        ("moveit-cpp-unknown-planner", 8, "warning"),  # OMPL falls back to the group's default planner
        ("moveit-cpp-unknown-planner", 12, "error"),  # Pilz refuses it
        ("moveit-cpp-schema", 16, "error"),  # planning_time "fast"
        ("moveit-cpp-unknown-pipeline", 15, "error"),  # chomp exists but pipeline_names does not load it
        ("moveit-cpp-unknown-group", 21, "warning"),  # the panda SRDF has no 'manipulator'
    }, [str(f) for f in r.findings if f.code.startswith("moveit-cpp")]
    # planner config 'Mine' defined in moveit_cpp.yaml's own ompl block is accepted (no finding at line 24)
    (pkg / "config" / "moveit_cpp.yaml").write_text("planning_pipelines: {}\n")
    got, _ = _findings(pkg, paths)
    assert got == {("moveit-cpp-schema", 1, "error")}


def test_missing_file_is_info(handmade_panda, copy_pkg):
    root, paths = handmade_panda
    pkg = copy_pkg(root)
    (pkg / "config" / "moveit_cpp.yaml").unlink()
    got, r = _findings(pkg, paths)
    assert got == {("moveit-cpp-missing", None, "info")}
    assert r.errors == 0


INTS = """\
planning_scene_monitor_options:
  wait_for_initial_state_timeout: 10
planning_pipelines:
  pipeline_names: ["ompl"]
plan_request_params:
  planning_attempts: 1
  planning_pipeline: ompl
  planning_time: 1
  max_velocity_scaling_factor: 1
  max_acceleration_scaling_factor: 0.5
"""


def test_an_integer_where_moveit_reads_a_double_is_an_error(handmade_panda, copy_pkg):
    """rclcpp has no int -> double conversion: `planning_time: 1` makes MoveItPy raise (the tutorials write 1.0)."""
    root, paths = handmade_panda
    pkg = copy_pkg(root)
    (pkg / "config" / "moveit_cpp.yaml").write_text(INTS)
    got, r = _findings(pkg, paths)
    assert got == {("moveit-cpp-schema", 2, "error"), ("moveit-cpp-schema", 8, "error"), ("moveit-cpp-schema", 9, "error")}
    msgs = [f.message for f in r.findings if f.code == "moveit-cpp-schema"]
    assert any("plan_request_params.planning_time is the integer 1: write 1.0" in m for m in msgs), msgs
    (pkg / "config" / "moveit_cpp.yaml").write_text(INTS.replace(": 10\n", ": 10.0\n").replace("planning_time: 1\n", "planning_time: 1.0\n"))
    got, _ = _findings(pkg, paths)
    assert got == {("moveit-cpp-schema", 9, "error")}  # max_velocity_scaling_factor: 1 is left
