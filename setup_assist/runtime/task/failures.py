"""Why a pick-and-place task failed: the stage, a stable id, what was tried, what to look at."""

from __future__ import annotations

from setup_assist.errors import PlanningError

#: Every way a task can fail: ``id: (stage, what it means)``. ``validate --task`` reports each as a
#: finding with this id (registered in ``setup_assist.validate.checks``).
FAILURES = {
    "task-file": ("task", "the task file is invalid (unknown key, bad value, unknown object)"),
    "task-start-invalid": ("current state", "the task's start state is out of bounds or in collision"),
    "task-object-attached": ("current state", "the object to pick is already attached"),
    "task-eef-missing": ("generate grasp pose", "no SRDF end_effector for the arm group (or its groups do not resolve)"),
    "task-eef-parent-link": ("generate grasp pose", "the end effector's parent_link is not the link the hand is mounted on"),
    "task-hand-geometry": ("generate grasp pose", "the hand has no finger geometry to grasp with"),
    "task-hand-open-pose": ("open hand", "the hand group has no open pose"),
    "task-hand-close-pose": ("close hand", "the hand group has no close pose"),
    "task-hand-open-collides": ("open hand", "the hand's open pose collides (self-collision the ACM does not allow, or the world)"),
    "task-hand-closed-collision": ("close hand", "the hand's close pose is in self-collision the ACM does not allow"),
    "task-object-unsupported": ("generate grasp pose", "the object is not a box, cylinder or sphere"),
    "task-grasp-too-wide": ("generate grasp pose", "no grasp fits the open hand (the object is wider than the open fingers)"),
    "task-grasp-ik": ("grasp pose IK", "no grasp pose has a collision-free IK solution (object out of reach, or the hand collides)"),
    "task-approach": ("approach object", "no approach along the hand's axis is collision-free over the minimum distance"),
    "task-close-hand": ("close hand", "closing the hand collides with the world or the robot"),
    "task-lift": ("lift object", "the lift is blocked or leaves the arm's reach"),
    "task-place-ik": ("place pose IK", "no IK solution for the place pose with the grasp found"),
    "task-lower": ("lower object", "lowering the object onto the place pose is blocked"),
    "task-release": ("open hand", "opening the hand at the place pose collides"),
    "task-retreat": ("retreat", "the retreat after placing is blocked"),
    "task-move-to-pick": ("move to pick", "OMPL found no path to the pre-grasp pose"),
    "task-move-to-place": ("move to place", "OMPL found no path to the pre-place pose with the object attached"),
    "task-home": ("return home", "OMPL found no path back to the start state"),
}


class TaskFailure(PlanningError):
    """The task cannot be solved.

    Attributes:
        code: Stable id (:data:`FAILURES`).
        stage: Stage name (MTC's demo names).
        tried: ``{reason: count}`` of what was tried (grasp candidates, ...), in the order found.
        hint: What to change, when a package file is at fault.
        path, line: The package file (and line) at fault, when one is.
    """

    def __init__(self, code: str, stage: str, message: str, *, path=None, line=None, hint: str = "", tried: dict | None = None):
        if code not in FAILURES:
            raise KeyError(f"unregistered task failure id {code!r}")
        self.code = code
        self.stage = stage
        self.hint = hint
        self.tried = dict(tried or {})
        super().__init__(message, path=path, line=line)

    def to_dict(self) -> dict:
        """JSON of the failure."""
        return {
            "id": self.code,
            "stage": self.stage,
            "message": self.message,
            "tried": dict(self.tried),
            "look_at": {"path": self.path, "line": self.line} if self.path else None,
            "hint": self.hint,
        }

    def summary(self) -> str:
        """``stage 'X' failed [id]: message; what was tried; look at path:line (hint)``."""
        loc = f"{self.path}:{self.line}" if self.path and self.line else (self.path or "")
        out = f"stage '{self.stage}' failed [{self.code}]: {self.message}"
        if loc:
            out += f"\n  look at: {loc}"
        if self.hint:
            out += f"\n  hint: {self.hint}"
        return out
