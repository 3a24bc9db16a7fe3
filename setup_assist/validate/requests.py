"""``validate --requests DIR``: the package's users' own MotionPlanRequests, run as dynamic checks.

Every ``*.yaml`` / ``*.yml`` under DIR (sorted, recursively) is read as a request file
(:mod:`setup_assist.runtime.request_msg`) and planned with the package: its pipeline's adapter
chain, its planner, time, scaling factors, start, goal and path constraints, in the package's
world (no objects; a request's ``planning_scene_diff`` is not read). Findings name the file, the
line and the field:

* ``request-invalid``: the file is not a MotionPlanRequest (YAML error, unknown field, wrong
  type) or names what the package does not have (group, joint, link, frame);
* ``request-unsupported``: the request uses what MoveIt has and the bundled runtime does not;
* ``request-failed``: planning it fails (the start or goal refused, no plan, a violated
  constraint), with the reason;
* ``request-planned``: it planned (info: planner, planning time, trajectory duration).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from setup_assist.errors import SetupAssistError

ROWS = [
    ("request-invalid", "error", "dynamic", "a request file (--requests) is not a valid MotionPlanRequest for the package (field, line)"),
    ("request-unsupported", "warning", "dynamic", "a request file uses what MoveIt supports and the bundled runtime does not"),
    ("request-failed", "error", "dynamic", "a request file (--requests) cannot be planned with the package (the reason, the field)"),
    ("request-planned", "info", "dynamic", "a request file (--requests) planned"),
    ("request-none", "warning", "dynamic", "--requests names a folder without request files (*.yaml, *.yml)"),
]


@dataclass(frozen=True)
class RequestOutcome:
    """One request file's result."""

    file: str
    success: bool
    status: str
    message: str
    planning_time_s: float = 0.0

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {
            "file": self.file,
            "success": self.success,
            "status": self.status,
            "message": self.message,
            "planning_time_s": round(self.planning_time_s, 6),
        }


def request_files(directory: str | Path) -> list[Path]:
    """The request files under ``directory``, sorted."""
    d = Path(directory)
    return sorted(p for p in d.rglob("*") if p.suffix in (".yaml", ".yml") and p.is_file())


def _field_of(message: str) -> tuple:
    """Which field of the request a planning failure is about (from the runtime's reason)."""
    m = message.lower()
    if "path constraint" in m or "path_constraints" in m:
        return ("path_constraints",)
    if m.startswith("start state") or "start state" in m[:40]:
        return ("start_state",)
    if "planner" in m[:40] and "not in" in m:
        return ("planner_id",)
    return ("goal_constraints", 0)


def check_requests(ctx, directory: str | Path, seed: int = 0) -> list[RequestOutcome]:
    """Plan every request file under ``directory``; add findings to ``ctx``."""
    from setup_assist.runtime.adapters import read_adapter_chain
    from setup_assist.runtime.constraints import UnsupportedRequest
    from setup_assist.runtime.planner import PlanOptions
    from setup_assist.runtime.request import plan_spec
    from setup_assist.runtime.request_msg import field_name, read_request_file, to_plan_spec

    files = request_files(directory)
    if not files:
        ctx.add("request-none", f"no request files (*.yaml, *.yml) in {directory}", directory)
        return []
    out = []
    for f in files:
        try:
            rf = read_request_file(f)
            spec = to_plan_spec(ctx.pm, rf)
        except UnsupportedRequest as e:
            ctx.add("request-unsupported", e.message, e.path or f, e.line)
            out.append(RequestOutcome(str(f), False, "unsupported", e.message))
            continue
        except SetupAssistError as e:
            ctx.add("request-invalid", e.message, e.path or f, e.line)
            out.append(RequestOutcome(str(f), False, "invalid", e.message))
            continue
        chain = read_adapter_chain(ctx.layout, "ompl" if spec.pipeline == "ompl" else "pilz_industrial_motion_planner")
        opts = PlanOptions(seed=seed, adapters=chain)
        try:
            res = plan_spec(ctx.pm, spec, ctx.validity, opts)
        except SetupAssistError as e:
            fld = _field_of(e.message)
            msg = f"{field_name(rf.prefix + fld)}: {e.message}"
            ctx.add("request-failed", f"group '{spec.request.group}': {msg}", f, rf.line(fld))
            out.append(RequestOutcome(str(f), False, "refused", e.message))
            continue
        ok = getattr(res, "success", None)
        if ok is None:  # a Cartesian result
            ok = res.fraction >= 1.0 - 1e-9
        status = getattr(res, "status", "")
        if not ok:
            fld = _field_of(res.message)
            ctx.add(
                "request-failed",
                f"group '{spec.request.group}': {field_name(rf.prefix + fld)}: planning failed ({status}): {res.message}",
                f,
                rf.line(fld),
            )
        else:
            dur = res.trajectory.duration if getattr(res, "trajectory", None) is not None else None
            extra = f", trajectory {dur:.3f} s" if dur is not None else ""
            ctx.add(
                "request-planned",
                f"planned group '{spec.request.group}' with {spec.pipeline} {res.planner} in {res.planning_time_s * 1000:.1f} ms{extra}",
                f,
            )
        out.append(RequestOutcome(str(f), bool(ok), status, res.message, getattr(res, "planning_time_s", 0.0)))
    return out
