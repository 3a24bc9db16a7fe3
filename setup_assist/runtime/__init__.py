"""Bundled planner runtime: load a MoveIt config package the way MoveIt does, and plan with it.

Entry points: :func:`load_planning_model` (package → :class:`PlanningModel`),
:class:`StateValidity` (bounds + ACM-enabled self-collision + world), :func:`plan` (OMPL +
simplification + time parameterization + dense re-check), :func:`solve_ik`,
:func:`cartesian_path`, :func:`load_scene`, and :func:`run_request` for CLI-style requests.
"""

from setup_assist.runtime.cartesian import CartesianResult, cartesian_path
from setup_assist.runtime.ik import IKOptions, IKResult, solve_ik
from setup_assist.runtime.package import PackageLayout, PackageOptions, discover_package
from setup_assist.runtime.planner import PlanOptions, PlanResult, plan, select_planner
from setup_assist.runtime.request import PlanRequest, run_request
from setup_assist.runtime.robot import GroupInfo, Limits, PlanningModel, build_planning_model, load_planning_model
from setup_assist.runtime.scene import SceneObject, load_scene
from setup_assist.runtime.timing import JointTrajectory, time_parameterize
from setup_assist.runtime.validity import StateValidity, ValidityOptions

__all__ = [
    "CartesianResult",
    "GroupInfo",
    "IKOptions",
    "IKResult",
    "JointTrajectory",
    "Limits",
    "PackageLayout",
    "PackageOptions",
    "PlanOptions",
    "PlanRequest",
    "PlanResult",
    "PlanningModel",
    "SceneObject",
    "StateValidity",
    "ValidityOptions",
    "build_planning_model",
    "cartesian_path",
    "discover_package",
    "load_planning_model",
    "load_scene",
    "plan",
    "run_request",
    "select_planner",
    "solve_ik",
    "time_parameterize",
]
