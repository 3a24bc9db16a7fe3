"""The validation report and its three renderings: text, JSON, JUnit XML."""

from __future__ import annotations

from dataclasses import dataclass, field
from xml.sax.saxutils import escape, quoteattr

from setup_assist.errors import Diagnostic
from setup_assist.validate.checks import CHECKS
from setup_assist.validate.dynamic import GroupDynamics

_ORDER = {"error": 0, "warning": 1, "info": 2}


@dataclass(frozen=True)
class ValidationReport:
    """Result of :func:`setup_assist.validate.validate_config`.

    Attributes:
        package: Package directory.
        robot_name: Robot name MoveIt would use.
        findings: Every finding, sorted by severity, file, line.
        stages: Stages that could run (``files``, ``urdf``, ``srdf``, ``model``, ``collision``,
            ``dynamic``); checks of other stages were skipped.
        dynamic: Per-group planning results (empty without ``--dynamic``).
        files: ``{role: path}`` of the files MoveIt would load.
        sources: ``{role: what decided it}`` (a launch file and line, ``.setup_assistant``,
            a default, an override); ``start_state`` says where unset joints start.
        task: The ``--task`` solution's JSON (None without ``--task``).
    """

    package: str
    robot_name: str
    findings: tuple[Diagnostic, ...]
    stages: frozenset[str]
    dynamic: dict[str, GroupDynamics] = field(default_factory=dict)
    files: dict[str, str] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)
    task: dict | None = None

    def count(self, severity: str) -> int:
        """Number of findings of ``severity``."""
        return sum(1 for f in self.findings if f.severity == severity)

    @property
    def errors(self) -> int:
        """Number of errors."""
        return self.count("error")

    @property
    def warnings(self) -> int:
        """Number of warnings."""
        return self.count("warning")

    def codes(self) -> set[str]:
        """Check ids that produced a finding."""
        return {f.code for f in self.findings}

    def exit_code(self, strict: bool = False) -> int:
        """0 without errors (and, with ``strict``, without warnings); 1 otherwise."""
        return 1 if self.errors or (strict and self.warnings) else 0

    def ran(self, check_id: str) -> bool:
        """Whether a check's stage could run."""
        return CHECKS[check_id].stage in self.stages

    def to_dict(self) -> dict:
        """JSON-ready dict (stable keys, sorted findings)."""
        return {
            "package": self.package,
            "robot_name": self.robot_name,
            "ok": self.errors == 0,
            "counts": {s: self.count(s) for s in ("error", "warning", "info")},
            "stages": sorted(self.stages),
            "files": dict(sorted(self.files.items())),
            "sources": dict(sorted(self.sources.items())),
            "findings": [f.to_dict() for f in self.findings],
            "checks": [
                {"id": c.id, "severity": c.severity, "stage": c.stage, "title": c.title, "ran": c.stage in self.stages, "findings": sum(1 for f in self.findings if f.code == c.id)}
                for c in CHECKS.values()
            ],
            "dynamic": {g: d.to_dict() for g, d in sorted(self.dynamic.items())},
            **({"task": self.task} if self.task is not None else {}),
        }


def sort_findings(findings) -> tuple[Diagnostic, ...]:
    """Severity, then file, then line, then id."""
    return tuple(sorted(findings, key=lambda f: (_ORDER.get(f.severity, 3), f.path or "", f.line or 0, f.code, f.message)))


def format_text(r: ValidationReport, *, show_info: bool = True) -> str:
    """The readable report."""
    out = [f"validate {r.package} (robot '{r.robot_name}')"]
    for role in ("urdf", "srdf", "kinematics", "joint_limits", "ompl_planning", "controllers", "ros2_controllers", "pilz_cartesian_limits"):
        if role in r.files:
            src = r.sources.get(role)
            out.append(f"  {role:22s} {r.files[role]}" + (f"  [{src}]" if src else ""))
    if "start_state" in r.sources:
        out.append(f"  {'start state':22s} {r.sources['start_state']}")
    skipped = sorted({c.stage for c in CHECKS.values()} - set(r.stages))
    if skipped:
        out.append(f"  skipped stages: {', '.join(skipped)} (an earlier failure, or --no-dynamic)")
    out.append("")
    for f in r.findings:
        if f.severity == "info" and not show_info:
            continue
        out.append(str(f))
    if r.findings:
        out.append("")
    for g, d in sorted(r.dynamic.items()):
        if d.skipped:
            out.append(f"dynamic {g}: skipped ({d.skipped})")
            continue
        n = len(d.queries)
        ok = sum(q.success for q in d.queries)
        p50, p90 = d.percentile_ms(50), d.percentile_ms(90)
        times = f", planning time p50 {p50:.1f} ms, p90 {p90:.1f} ms" if p50 is not None else ""
        named = sum(1 for q in d.queries if q.kind == "named")
        out.append(f"dynamic {g} ({d.planner}): {ok}/{n} plans succeeded ({named} named-pose pairs, {n - named} random){times}")
    if r.dynamic:
        out.append("")
    verdict = "OK" if r.errors == 0 else "FAILED"
    out.append(f"{verdict}: {r.errors} error(s), {r.warnings} warning(s), {r.count('info')} info")
    return "\n".join(out) + "\n"


def to_junit(r: ValidationReport, *, strict: bool = False) -> str:
    """JUnit XML: one test case per check (skipped when its stage did not run) and per group.

    Errors are ``<failure>``s; warnings too with ``strict``, else they are listed in the
    case's ``<system-out>``.
    """
    cases: list[str] = []
    failures = skipped = 0
    for c in CHECKS.values():
        if c.stage == "dynamic":
            continue
        fs = [f for f in r.findings if f.code == c.id]
        name = quoteattr(c.id)
        cls = quoteattr(f"setup_assist.validate.{c.stage}")
        if c.stage not in r.stages:
            cases.append(f"    <testcase classname={cls} name={name} time=\"0\"><skipped message=\"stage '{c.stage}' did not run\"/></testcase>")
            skipped += 1
            continue
        fail = [f for f in fs if f.severity == "error" or (strict and f.severity == "warning")]
        other = [f for f in fs if f not in fail]
        body = ""
        if fail:
            failures += 1
            msg = quoteattr(f"{len(fail)} finding(s): {fail[0].message}"[:500])
            body += f"<failure message={msg} type={quoteattr(fail[0].severity)}>{escape(chr(10).join(str(f) for f in fail))}</failure>"
        if other:
            body += f"<system-out>{escape(chr(10).join(str(f) for f in other))}</system-out>"
        cases.append(f"    <testcase classname={cls} name={name} time=\"0\">{body}</testcase>")
    for g, d in sorted(r.dynamic.items()):
        cls = quoteattr("setup_assist.validate.dynamic")
        name = quoteattr(f"plan.{g}")
        if d.skipped:
            cases.append(f"    <testcase classname={cls} name={name} time=\"0\"><skipped message={quoteattr(d.skipped)}/></testcase>")
            skipped += 1
            continue
        t = sum(q.planning_time_s for q in d.queries)
        fs = [f for f in r.findings if f.code.startswith("dynamic-") and f"group '{g}'" in f.message]
        fail = [f for f in fs if f.severity == "error" or (strict and f.severity == "warning")]
        p50, p90 = d.percentile_ms(50), d.percentile_ms(90)
        summary = f"{sum(q.success for q in d.queries)}/{len(d.queries)} plans succeeded" + (f", p50 {p50:.1f} ms, p90 {p90:.1f} ms" if p50 is not None else "")
        body = ""
        if fail:
            failures += 1
            body += f"<failure message={quoteattr(fail[0].message[:500])} type=\"error\">{escape(chr(10).join(str(f) for f in fail))}</failure>"
        body += f"<system-out>{escape(summary)}</system-out>"
        cases.append(f"    <testcase classname={cls} name={name} time=\"{t:.3f}\">{body}</testcase>")
    if r.task is not None or any(f.code.startswith("task-") for f in r.findings):  # --task (helper 22c)
        fs = [f for f in r.findings if f.code.startswith("task-") and f.code != "task-solved"]
        body = ""
        if fs:
            failures += 1
            body = f"<failure message={quoteattr(fs[0].message[:500])} type=\"error\">{escape(chr(10).join(str(f) for f in fs))}</failure>"
        body += f"<system-out>{escape(chr(10).join(str(f) for f in r.findings if f.code == 'task-solved'))}</system-out>"
        cases.append(f"    <testcase classname=\"setup_assist.validate.dynamic\" name=\"task\" time=\"{float((r.task or {}).get('time_s', 0)):.3f}\">{body}</testcase>")
    head = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<testsuites name="setup-assist validate" tests="{len(cases)}" failures="{failures}" errors="0" skipped="{skipped}">\n'
        f'  <testsuite name={quoteattr("validate " + r.robot_name)} tests="{len(cases)}" failures="{failures}" errors="0" skipped="{skipped}">\n'
    )
    return head + "\n".join(cases) + "\n  </testsuite>\n</testsuites>\n"
