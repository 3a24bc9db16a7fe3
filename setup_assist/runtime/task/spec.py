"""What a pick-and-place task asks for: :class:`TaskSpec`, from flags or a task YAML file.

The task file has the same content as ``setup-assist task``'s flags (one file per robot in CI)::

    scene: table.yaml            # relative to the task file
    pick: box                    # the scene object to pick
    place: [0.5, 0.3, 0.42]      # its target position (x, y, z[, qx, qy, qz, qw]) in the planning frame
    group: arm                   # optional: the arm group (default: the end effector's parent_group)
    eef: gripper                 # optional: the SRDF end effector
    open_pose: open              # optional: hand states (default: by name, see runtime.task.hand)
    close_pose: close
    ik_link: panda_link8         # optional: the IK frame / attach link (default: the eef's parent_link)
    grasp_link: panda_hand_tcp   # optional: the object's centre goes to this link's origin (default: from the fingers)
    approach_axis: [0, 0, 1]     # optional: in the IK link's frame (default: from the hand geometry)
    start: ready                 # optional: named pose of the arm to start from (default: the package's start state)
    home: ready                  # optional: where to return (default: the start)
    angle_step: 30               # grasp sampling step [deg]
    approach: [0.05, 0.12]       # min, max distance [m] of the approach; also lift, lower, retreat
    support: [table]             # optional: the objects the object rests on (default: those it touches)
    time: 5                      # OMPL planning time per stage [s]
    planner: RRTConnect
    seed: 0
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from setup_assist.errors import UsageError

DISTANCES = ("approach", "lift", "lower", "retreat")


@dataclass(frozen=True)
class TaskSpec:
    """A pick-and-place request (see the module docstring for each field)."""

    pick: str
    place: tuple[float, ...]
    scene: str | None = None
    group: str | None = None
    eef: str | None = None
    open_pose: str | None = None
    close_pose: str | None = None
    ik_link: str | None = None
    grasp_link: str | None = None
    approach_axis: tuple[float, float, float] | None = None
    start: str | None = None
    home: str | None = None
    angle_step: float = 30.0
    approach: tuple[float, float] = (0.05, 0.12)
    lift: tuple[float, float] = (0.05, 0.12)
    lower: tuple[float, float] = (0.05, 0.12)
    retreat: tuple[float, float] = (0.05, 0.12)
    support: tuple[str, ...] | None = None
    time: float = 5.0
    planner: str | None = None
    seed: int = 0
    geometry: str = "mesh"
    source: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if len(self.place) not in (3, 7):
            raise UsageError(f"place needs x,y,z or x,y,z,qx,qy,qz,qw; got {len(self.place)} numbers", path=self.source)
        if not all(np.isfinite(self.place)):
            raise UsageError("place has a non-finite number", path=self.source)
        if not (0 < self.angle_step <= 180):
            raise UsageError(f"angle step must be in (0, 180] degrees, got {self.angle_step}", path=self.source)
        if not (self.time > 0):
            raise UsageError(f"planning time must be > 0, got {self.time}", path=self.source)
        for name in DISTANCES:
            lo, hi = getattr(self, name)
            if not (0 <= lo <= hi and hi > 0 and hi < 10):
                raise UsageError(f"{name} distance must be 'min,max' with 0 <= min <= max (0 < max < 10 m), got {lo},{hi}", path=self.source)
        if self.approach_axis is not None:
            a = np.asarray(self.approach_axis, dtype=float)
            if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) < 1e-9:
                raise UsageError(f"approach axis must be 3 numbers, not all 0; got {self.approach_axis}", path=self.source)

    def place_pose(self, current: np.ndarray) -> np.ndarray:
        """``(4, 4)`` target pose of the object (its orientation kept when only x, y, z are given)."""
        from setup_assist.runtime.scene import pose_matrix

        if len(self.place) == 7:
            return pose_matrix(self.place[:3], self.place[3:])
        T = np.array(current, dtype=float)
        T[:3, 3] = self.place
        return T

    def to_dict(self) -> dict:
        """JSON of the request (what a task file would hold)."""
        out = {}
        for f in fields(self):
            if f.name == "source":
                continue
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out


_NUM_LISTS = {"place", "approach_axis", *DISTANCES}
_STRINGS = {"pick", "scene", "group", "eef", "open_pose", "close_pose", "ik_link", "grasp_link", "start", "home", "planner", "geometry"}


def load_task_file(path: str | Path, **overrides) -> TaskSpec:
    """Read a task YAML file (``scene`` resolved against the file's directory).

    Raises:
        UsageError: the file does not parse, an unknown key, a value of the wrong type (with the line).
    """
    from setup_assist.errors import SetupAssistError
    from setup_assist.runtime.yamlsrc import read_yaml

    p = Path(path)
    if not p.is_file():
        raise UsageError("task file not found", path=p)
    try:
        doc = read_yaml(p)
    except SetupAssistError as e:
        raise UsageError(e.message, path=e.path or p, line=e.line) from None
    data = doc.data
    if not isinstance(data, dict):
        raise UsageError("a task file is a mapping (pick:, place:, scene:, ...)", path=p)
    known = {f.name for f in fields(TaskSpec)} - {"source"}
    kw: dict = {}
    for k, v in data.items():
        line = doc.line(k)
        if k not in known:
            raise UsageError(f"unknown key {k!r} in the task file; keys: {', '.join(sorted(known))}", path=p, line=line)
        try:
            kw[k] = _coerce(k, v)
        except (TypeError, ValueError) as e:
            raise UsageError(f"{k}: {e}", path=p, line=line) from None
    kw.update({k: v for k, v in overrides.items() if v is not None})
    for req in ("pick", "place"):
        if req not in kw:
            raise UsageError(f"the task file has no {req!r}", path=p)
    if kw.get("scene") and not Path(kw["scene"]).is_absolute() and "scene" not in overrides:
        kw["scene"] = str((p.parent / kw["scene"]).resolve())
    try:
        return TaskSpec(source=str(p), **kw)
    except UsageError as e:
        raise UsageError(e.message, path=p) from None


def _coerce(k: str, v):
    if k in _NUM_LISTS:
        if isinstance(v, str):
            v = [x for x in v.replace(" ", ",").split(",") if x]
        if not isinstance(v, (list, tuple)):
            raise TypeError(f"expected a list of numbers, got {v!r}")
        out = tuple(float(x) for x in v)
        if k in DISTANCES and len(out) != 2:
            raise ValueError(f"expected [min, max], got {list(v)}")
        return out
    if k == "support":
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            raise TypeError(f"expected a list of object names, got {v!r}")
        return tuple(v)
    if k in ("angle_step", "time"):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise TypeError(f"expected a number, got {v!r}")
        return float(v)
    if k == "seed":
        if isinstance(v, bool) or not isinstance(v, int):
            raise TypeError(f"expected an integer, got {v!r}")
        return v
    if k in _STRINGS:
        if not isinstance(v, str):
            raise TypeError(f"expected a string, got {v!r}")
        return v
    return v


def parse_numbers(text: str, flag: str, counts: tuple[int, ...]) -> tuple[float, ...]:
    """``"0.5,0.3,0.4"`` → floats (UsageError naming ``flag`` when malformed or the wrong count)."""
    try:
        vals = tuple(float(x) for x in text.replace(" ", ",").split(",") if x)
    except ValueError:
        raise UsageError(f"{flag} {text!r}: expected numbers separated by commas") from None
    if len(vals) not in counts:
        raise UsageError(f"{flag} {text!r}: expected {' or '.join(str(c) for c in counts)} numbers, got {len(vals)}")
    return vals
