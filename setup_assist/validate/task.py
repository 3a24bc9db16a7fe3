"""``validate --task FILE``: the pick-and-place task as a dynamic check.

The task (:mod:`setup_assist.runtime.task`) is solved with the package; a failure becomes one
finding whose id is the failure's (``task-grasp-ik``, ``task-hand-open-pose``, ...), at the package
file and line at fault when one is (the SRDF's end_effector or hand group, kinematics.yaml, ...), and
a solved task an info finding with the time and the grasp.
"""

from __future__ import annotations

from setup_assist.errors import SetupAssistError
from setup_assist.runtime.task.failures import FAILURES

#: ``(id, severity, stage, title)`` rows registered in :data:`setup_assist.validate.checks.CHECKS`.
ROWS = [(code, "error", "dynamic", f"pick-and-place task, stage '{stage}': {title}") for code, (stage, title) in FAILURES.items()] + [
    ("task-solved", "info", "dynamic", "the pick-and-place task of --task was solved (time, grasp)"),
]


def check_task(ctx, task_file: str, *, geometry: str = "mesh", seed: int | None = None) -> dict | None:
    """Solve the task of ``task_file`` with ``ctx.pm``; add its finding; return the solution's JSON."""
    from setup_assist.runtime.task import TaskFailure, load_task_file, solve_task
    from setup_assist.runtime.task.solve import task_world
    from setup_assist.runtime.validity import ValidityOptions

    pm = ctx.pm
    try:
        spec = load_task_file(task_file, **({"seed": seed} if seed is not None else {}))
    except SetupAssistError as e:
        ctx.add("task-file", e.message, e.path or task_file, e.line)
        return None
    try:
        world = task_world(pm, spec)
    except SetupAssistError as e:
        ctx.add("task-file", f"scene {spec.scene}: {e.message}", e.path or task_file, e.line)
        return None
    try:
        sol = solve_task(pm, spec, world, validity_options=ValidityOptions(geometry=geometry))
    except SetupAssistError as e:  # the scene cannot be built (bad attach link, ...)
        ctx.add("task-file", e.message, e.path or task_file, e.line)
        return None
    if sol.success:
        ctx.add("task-solved", f"task {task_file}: picked '{spec.pick}' with grasp {sol.grasp.label} and placed it; {len(sol.stages)} stages in {sol.time_s:.2f} s")
    else:
        f: TaskFailure = sol.failure
        msg = f"task {task_file}: stage '{f.stage}' failed: {f.message}" + (f" ({f.hint})" if f.hint else "")
        ctx.add(f.code, msg, f.path, f.line)
    return sol.to_dict(pm)

