"""Pick and place in MoveIt Task Constructor's demo shape (see docs/planning.md, "Pick and place")."""

from setup_assist.runtime.task.failures import FAILURES, TaskFailure
from setup_assist.runtime.task.hand import Hand, resolve_hand
from setup_assist.runtime.task.solve import TaskSolution, solve_task
from setup_assist.runtime.task.spec import TaskSpec, load_task_file
from setup_assist.runtime.task.stages import STAGES, StageResult

__all__ = [
    "FAILURES",
    "STAGES",
    "Hand",
    "StageResult",
    "TaskFailure",
    "TaskSolution",
    "TaskSpec",
    "load_task_file",
    "resolve_hand",
    "solve_task",
]
