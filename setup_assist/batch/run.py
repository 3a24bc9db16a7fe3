"""Run the stages of a fleet manifest, robot after robot, and keep each robot's results.

Layout under OUT (only ever written under OUT)::

    OUT/summary.json              every robot: status, stages, fingerprint (written after each robot)
    OUT/junit.xml                 one testsuite per robot, one testcase per stage
    OUT/index.html                one row per robot, links to its report and files
    OUT/<name>/<name>_moveit_config/   the generated MoveIt config package
    OUT/<name>/acm.json           the collision matrix (when generate computed it)
    OUT/<name>/validate.json      validate stage report
    OUT/<name>/audit.json         audit stage report
    OUT/<name>/report.html        the HTML report
    OUT/<name>/batch.json         this robot's record (fingerprint and stage results)

**Incremental.** A robot's *fingerprint* hashes its expanded description, every mesh file it
uses, its spec file, its options, the stages and this program's version. When it equals the
fingerprint in ``OUT/<name>/batch.json`` and the outputs are still there, the robot is skipped
and its earlier results are kept (a robot that failed with an internal error is re-run).

A failing robot never stops the others: every error is caught per stage and recorded.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from setup_assist import __version__
from setup_assist.batch.manifest import Manifest, RobotEntry
from setup_assist.errors import SetupAssistError, UsageError
from setup_assist.fileio import dumps_json, write_text_atomic

log = logging.getLogger(__name__)

RECORD = "batch.json"
#: Stage statuses; ``failed`` = findings or bad input, ``error`` = our own bug.
OK, FAILED, ERROR, SKIPPED = "ok", "failed", "error", "skipped"


@dataclass
class StageResult:
    """One stage of one robot."""

    stage: str
    status: str
    message: str = ""
    elapsed_s: float = 0.0
    files: dict[str, str] = field(default_factory=dict)  # role -> path relative to OUT

    def to_dict(self) -> dict[str, Any]:
        return {
            "stage": self.stage,
            "status": self.status,
            "message": self.message,
            "elapsed_s": round(self.elapsed_s, 3),
            "files": dict(sorted(self.files.items())),
        }


@dataclass
class RobotResult:
    """One robot: its status (worst stage), whether it was skipped, and each stage."""

    name: str
    path: str
    status: str
    skipped: bool
    fingerprint: str | None
    stages: list[StageResult]
    message: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "path": self.path,
            "status": self.status,
            "skipped": self.skipped,
            "fingerprint": self.fingerprint,
            "message": self.message,
            "stages": [s.to_dict() for s in self.stages],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RobotResult:
        return cls(
            d["name"],
            d["path"],
            d["status"],
            bool(d.get("skipped", False)),
            d.get("fingerprint"),
            [
                StageResult(s["stage"], s["status"], s.get("message", ""), s.get("elapsed_s", 0.0), s.get("files", {}))
                for s in d["stages"]
            ],
            d.get("message", ""),
        )


@dataclass(frozen=True)
class BatchOptions:
    """Options of :func:`run_batch`.

    Attributes:
        output: OUT.
        executor: Where sampling runs (:mod:`setup_assist.executors`); None = local processes.
        jobs: Local worker processes (``--jobs``).
        force: Re-run every robot, and overwrite files edited in the packages.
        only: Run only these robot names (others keep their earlier results).
    """

    output: Path
    executor: Any = None
    jobs: int | None = None
    force: bool = False
    only: tuple[str, ...] = ()


def safe_child(out: Path, name: str) -> Path:
    """``OUT/name``, refusing anything that resolves outside OUT (symlinks included)."""
    root = out.resolve()
    p = (root / name).resolve()
    if p == root or root not in p.parents:
        raise UsageError(f"robot name {name!r} would write outside the output directory {root}; rename it")
    return p


def _status_of(stages: list[StageResult]) -> str:
    st = {s.status for s in stages}
    return ERROR if ERROR in st else FAILED if FAILED in st else OK


def fingerprint(entry: RobotEntry, stages: tuple[str, ...]) -> tuple[str, Any]:
    """``(sha256, model without meshes)`` of everything a robot's results depend on."""
    from setup_assist.model import LoadOptions, load_robot

    model = load_robot(
        entry.path, LoadOptions(xacro_args=entry.xacro_args, package_paths=entry.package_paths, load_meshes=False)
    )
    h = hashlib.sha256()

    def put(tag: str, data: bytes) -> None:
        h.update(tag.encode() + b"\0" + hashlib.sha256(data).digest())

    put("version", __version__.encode())
    put("urdf", model.urdf_xml.encode("utf-8"))
    for path in sorted({m.path for m in model.resolved_meshes if m.path}):
        try:
            put("mesh:" + Path(path).name, Path(path).read_bytes())
        except OSError:
            put("mesh-missing:" + path, b"")
    if entry.spec is not None:
        put("spec", entry.spec.read_bytes())
    settings = {"entry": entry.settings(), "stages": list(stages), "package_paths": list(entry.package_paths)}
    put("settings", json.dumps(settings, sort_keys=True).encode())
    return h.hexdigest(), model


def run_batch(
    manifest: Manifest,
    options: BatchOptions,
    on_progress: Callable[[int, int], None] | None = None,
    on_robot: Callable[[RobotResult, int, int], None] | None = None,
) -> list[RobotResult]:
    """Run every robot; write the per-robot records, summary.json, junit.xml and index.html.

    Args:
        manifest: The parsed manifest.
        options: OUT, executor, ...
        on_progress: ``callback(robots done, robots total)``.
        on_robot: ``callback(result, index, total)`` after each robot (for a log line).

    Returns:
        One :class:`RobotResult` per robot, manifest order.
    """
    from setup_assist.batch.outputs import write_outputs

    out = options.output
    if out.exists() and not out.is_dir():
        raise UsageError(f"output {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    total = len(manifest.robots)
    results: list[RobotResult] = []
    if on_progress:
        on_progress(0, total)
    for i, entry in enumerate(manifest.robots):
        rdir = safe_child(out, entry.name)
        previous = _read_record(rdir)
        if options.only and entry.name not in options.only:
            res = previous or RobotResult(entry.name, str(entry.path), SKIPPED, True, None, [], "not selected (--only)")
            res.skipped = True
        else:
            res = _run_robot(entry, manifest.stages, rdir, out, previous, options)
            write_text_atomic(rdir / RECORD, dumps_json(res.to_dict()))
        results.append(res)
        write_outputs(out, manifest, results)  # after every robot: a killed run still leaves a summary
        if on_robot:
            on_robot(res, i + 1, total)
        if on_progress:
            on_progress(i + 1, total)
    return results


def _read_record(rdir: Path) -> RobotResult | None:
    try:
        return RobotResult.from_dict(json.loads((rdir / RECORD).read_text(encoding="utf-8")))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _outputs_present(prev: RobotResult, out: Path) -> bool:
    return all((out / f).exists() for s in prev.stages for f in s.files.values())


def _run_robot(
    entry: RobotEntry, stages: tuple[str, ...], rdir: Path, out: Path, previous: RobotResult | None, opts: BatchOptions
) -> RobotResult:
    t0 = time.perf_counter()
    try:
        fp, _ = fingerprint(entry, stages)
    except Exception as e:  # noqa: BLE001 - one robot's bug must not stop the fleet
        ours = not isinstance(e, SetupAssistError)
        if ours:
            log.debug("fingerprint of %s failed", entry.name, exc_info=True)
        msg = f"internal error: {type(e).__name__}: {e}" if ours else f"cannot load the robot: {e}"
        # the first stage carries the failure (CI shows it), the others are skipped
        first = StageResult(stages[0], ERROR if ours else FAILED, msg, time.perf_counter() - t0)
        rest = [StageResult(s, SKIPPED, "robot not loaded") for s in stages[1:]]
        return RobotResult(entry.name, str(entry.path), first.status, False, None, [first, *rest], msg)
    if (
        not opts.force
        and previous is not None
        and previous.fingerprint == fp
        and previous.status != ERROR
        and [s.stage for s in previous.stages] == list(stages)
        and _outputs_present(previous, out)
    ):
        previous.skipped = True
        return previous
    rdir.mkdir(parents=True, exist_ok=True)
    runner = _RobotRun(entry, rdir, out, opts)
    results = []
    for stage in stages:
        results.append(runner.run(stage))
    status = _status_of(results)
    msg = "; ".join(f"{s.stage}: {s.message}" for s in results if s.status in (FAILED, ERROR))
    log.info("%s: %s in %.1f s", entry.name, status, time.perf_counter() - t0)
    return RobotResult(entry.name, str(entry.path), status, False, fp, results, msg)


class _RobotRun:
    """The stages of one robot; later stages use what earlier ones produced."""

    def __init__(self, entry: RobotEntry, rdir: Path, out: Path, opts: BatchOptions) -> None:
        self.e = entry
        self.rdir = rdir
        self.out = out
        self.opts = opts
        self.pkg = rdir / f"{entry.name}_moveit_config"
        self._model = None
        self.acm_json: Path | None = None
        self.audit = None
        self.generated = False
        self.lookup: tuple[str, ...] | None = None  # the package paths that load the package

    def package_paths(self) -> tuple[str, ...]:
        """The ``--package-path`` values that load the generated package, as generate found the
        description: generate's own answer when it ran, else the manifest's paths plus the
        workspace holding the description (the lookup the robot itself was loaded with)."""
        if self.lookup is not None:
            return self.lookup
        from setup_assist.model.packages import enclosing_package_parent

        ws = enclosing_package_parent(Path(self.e.path).resolve())
        paths = list(self.e.package_paths)
        if ws is not None:
            paths.append(str(ws))
        return tuple(dict.fromkeys(paths))

    def rel(self, p: Path) -> str:
        return str(p.resolve().relative_to(self.out.resolve()))

    def model(self):
        if self._model is None:
            from setup_assist.model import LoadOptions, load_robot

            self._model = load_robot(
                self.e.path, LoadOptions(xacro_args=self.e.xacro_args, package_paths=self.e.package_paths)
            )
        return self._model

    def run(self, stage: str) -> StageResult:
        t = time.perf_counter()
        if stage != "generate" and not (self.pkg / "package.xml").is_file():
            return StageResult(stage, SKIPPED, "no package: the generate stage did not produce one")
        try:
            res = getattr(self, "_" + stage)()
        except SetupAssistError as e:
            res = StageResult(stage, FAILED, str(e))
        except Exception as e:  # noqa: BLE001 - recorded as our bug; the fleet goes on
            log.debug("%s/%s failed", self.e.name, stage, exc_info=True)
            tb = traceback.format_exception_only(type(e), e)[-1].strip()
            res = StageResult(stage, ERROR, f"internal error (please report): {tb}")
        res.elapsed_s = time.perf_counter() - t
        return res

    # ---- stages ---------------------------------------------------------------------------
    def _generate(self) -> StageResult:
        from setup_assist.collision.matrix import FALSIFY_RESTARTS
        from setup_assist.emit import GenerateOptions, empty_spec, generate_package, load_spec

        o = self.e.options
        spec = load_spec(self.e.spec) if self.e.spec else empty_spec()
        gopts = GenerateOptions(
            output_dir=self.pkg,
            spec=spec,
            ros_distro=o.get("ros_distro"),
            samples=int(o.get("samples", 100_000)),
            seed=int(o.get("seed", 0)),
            geometry=o.get("geometry", "hull"),
            decision_geometry=None if "geometry" in o else "mesh",  # as generate's --geometry
            backend=o.get("backend", "coal"),
            jobs=self.opts.jobs,
            min_collision_fraction=float(o.get("min_collision_fraction", 0.95)),
            falsify=bool(o.get("falsify", True)),
            falsify_restarts=int(o.get("falsify_restarts", FALSIFY_RESTARTS)),
            default_hide_limit=float(o.get("default_hide_limit", 0.01)),
            force=self.opts.force,
            timestamp=o.get("timestamp"),
            package_paths=self.e.package_paths,
            executor=self.opts.executor,
        )
        res = generate_package(self.model(), gopts)
        self.lookup = tuple(res.check_package_paths)
        files = {"package": self.rel(self.pkg)}
        if res.acm.source != "reused" and res.acm.matrix is not None:
            d = res.acm.matrix.to_json()
            d.pop("elapsed_s", None)  # the only field that varies between runs
            self.acm_json = self.rdir / "acm.json"
            write_text_atomic(self.acm_json, dumps_json(d))
            files["acm"] = self.rel(self.acm_json)
        elif (self.rdir / "acm.json").is_file():
            self.acm_json = self.rdir / "acm.json"
            files["acm"] = self.rel(self.acm_json)
        kept = [a.path for a in res.write.actions if a.action == "kept"]
        msg = f"{len(res.files)} files, ACM {res.acm.source}"
        if kept:
            return StageResult(
                "generate", FAILED, f"{msg}; edited files kept (new versions in *.new): {', '.join(kept)}", files=files
            )
        return StageResult("generate", OK, msg, files=files)

    def _validate(self) -> StageResult:
        from setup_assist.runtime.package import PackageOptions
        from setup_assist.validate import DynamicOptions, ValidateOptions, validate_config

        v = self.e.validate
        opts = ValidateOptions(
            package=PackageOptions(package_paths=self.package_paths(), xacro_args=self.e.xacro_args),
            dynamic=bool(v.get("dynamic", True)),
            geometry=v.get("geometry", "mesh"),
            dynamic_options=DynamicOptions(
                queries=int(v.get("queries", 10)), seed=int(v.get("seed", 0)), time=float(v.get("time", 2.0))
            ),
        )
        report = validate_config(self.pkg, opts)
        path = self.rdir / "validate.json"
        write_text_atomic(path, dumps_json(report.to_dict()))
        code = report.exit_code(strict=bool(v.get("strict", False)))
        status = OK if code == 0 else FAILED
        c = report.to_dict()["counts"]
        msg = f"{c['error']} errors, {c['warning']} warnings"
        first = next((f for f in report.findings if f.severity == "error"), None)
        if first is not None:
            msg += f"; first: [{first.code}] {first.message}"
        return StageResult("validate", status, msg, files={"validate": self.rel(path)})

    def _srdf(self):
        from setup_assist.srdf import parse_srdf

        srdfs = sorted((self.pkg / "config").glob("*.srdf"))
        if not srdfs:
            raise SetupAssistError("the package has no config/*.srdf", path=self.pkg)
        return parse_srdf(srdfs[0])

    def _audit(self) -> StageResult:
        from setup_assist.audit import AuditOptions, audit_srdf, report_to_dict

        a = self.e.audit
        o = self.e.options
        opts = AuditOptions(
            samples=int(a.get("samples", 10_000)),
            seed=int(a.get("seed", o.get("seed", 0))),
            geometry=a.get("geometry", o.get("geometry", "hull")),
            backend=o.get("backend", "coal"),
            margin=float(a.get("margin", 0.005)),
            restarts=int(a.get("restarts", 32)),
            budget_s=float(a.get("budget_s", 60.0)),
            jobs=self.opts.jobs,
            check_user=bool(a.get("check_user", False)),
            min_collision_fraction=float(o.get("min_collision_fraction", 0.95)),
            executor=self.opts.executor,
        )
        report = audit_srdf(self.model(), self._srdf(), opts)
        self.audit = report
        path = self.rdir / "audit.json"
        write_text_atomic(path, dumps_json(report_to_dict(report, timing=False)))
        files = {"audit": self.rel(path)}
        if report.has_unsafe:
            unsafe = [f"{v.link1}/{v.link2}" for v in report.unsafe]
            return StageResult("audit", FAILED, f"unsafe entries: {', '.join(unsafe) or 'see audit.json'}", files=files)
        counts = ", ".join(f"{k} {n}" for k, n in report.counts().items())
        return StageResult("audit", OK, f"{len(report.entries)} entries: {counts or 'none'}", files=files)

    def _report(self) -> StageResult:
        from setup_assist.report import ReportOptions, write_report
        from setup_assist.report.inputs import load_json_file, parse_acm

        r = self.e.report
        acm = None
        if self.acm_json is None and (self.rdir / "acm.json").is_file():
            self.acm_json = self.rdir / "acm.json"
        if self.acm_json is not None:
            acm = parse_acm(load_json_file(self.acm_json), str(self.acm_json))
        path = self.rdir / "report.html"
        write_report(
            path,
            self.model(),
            srdf=self._srdf(),
            acm=acm,
            audit=self.audit,
            options=ReportOptions(
                title=f"{self.e.name}: collision report",
                timestamp=None,
                pictures=bool(r.get("pictures", True)),
                examples_per_reason=int(r.get("examples", 2)),
            ),
        )
        return StageResult("report", OK, "written", files={"report": self.rel(path)})
