"""``generate``: robot model (+ spec) → a MoveIt 2 config package on disk, regenerable in place.

:func:`generate_package` strings the stages together:

1. read the old package (manifest, SRDF) if ``output_dir`` holds one;
2. the ACM: reused from the old SRDF when the robot and the ACM options are unchanged (same
   fingerprint as in the manifest), else computed by the collision stage (User entries kept),
   with the ``collisions`` command's safety policy (Never falsified, Default and Always decided
   on the meshes, Default pairs that collide elsewhere kept enabled);
3. the start state: MoveIt's default state, or, when that collides under this ACM, the
   closest collision-free state found (:mod:`~setup_assist.emit.poses`); the inferred ``home``
   poses and ``initial_positions.yaml`` take their values from it;
4. the semantic model (:func:`~setup_assist.emit.semantics.build_semantics`), and every named
   pose checked within limits and collision-free (the other joints at the start state);
5. :func:`~setup_assist.emit.render.render_config` (pure), plus the vendored description if
   any (:mod:`~setup_assist.emit.description`), then
   :func:`~setup_assist.emit.write.write_config` (atomic, edits kept, manifest last);
6. the self-check (:mod:`~setup_assist.emit.selfcheck`): the package, read back as MoveIt will
   read it, loads.

No generated file holds an absolute path: the description is referred to through a package,
and the manifest records the input files relative to the package.

Same inputs and seed give byte-identical files: the only clock value, ``.setup_assistant``'s
``generated_timestamp``, comes from the manifest when the inputs are unchanged (else from
``SOURCE_DATE_EPOCH`` or the clock).
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from setup_assist import __version__
from setup_assist.collision.matrix import FALSIFY_RESTARTS
from setup_assist.emit.acm import AcmOutcome, check_poses, compute_acm, reuse_acm
from setup_assist.emit.context import PackageInputs, UrdfRef, default_package_name
from setup_assist.emit.description import (
    DescriptionOptions,
    DescriptionRef,
    find_enclosing_package,
    resolve_description,
    urdf_reference,
)
from setup_assist.emit.poses import place_start_state
from setup_assist.emit.render import MANIFEST_NAME, render_config
from setup_assist.emit.semantics import Semantics, build_semantics
from setup_assist.emit.spec import DEFAULT_ROS_DISTRO, ROS_DISTROS, Spec, empty_spec
from setup_assist.emit.vendor import own_description_files
from setup_assist.emit.write import WriteReport, check_output_dir, read_manifest, write_config
from setup_assist.errors import Diagnostic, SrdfError, UsageError
from setup_assist.fileio import dumps_json, output_lock, sha256_bytes
from setup_assist.model import RobotModel
from setup_assist.names import check_names, file_component
from setup_assist.srdf import Srdf

log = logging.getLogger(__name__)

MANIFEST_FORMAT = 1
_LIBRARIES = ("numpy", "lxml", "xacro", "trimesh", "coal", "python-fcl", "pin", "jinja2", "pyyaml", "coacd")


@dataclass(frozen=True)
class GenerateOptions:
    """Options of :func:`generate_package`.

    Attributes:
        output_dir: The package directory (created, or regenerated in place).
        spec: The spec (an empty one infers everything).
        ros_distro: ``humble`` or ``jazzy``; None: the spec's, else ``jazzy``.
        samples, seed, geometry, backend, jobs, min_collision_fraction, decision_geometry,
            falsify, falsify_restarts: ACM options (see :class:`setup_assist.collision.CollisionOptions`):
            by default those of the ``collisions`` command (Never on hulls after the targeted
            search, Default/Always on the meshes).
        default_hide_limit: A Default pair colliding on the meshes in at least this share of
            random configurations (and under half) stays enabled (default 0.01, as
            ``collisions``; 1.0 = MoveIt's rule: every Default pair disabled).
        force: Overwrite files the user edited (and regenerate SRDF elements they changed).
        timestamp: ``generated_timestamp`` to write; None: reuse / ``SOURCE_DATE_EPOCH`` / clock.
        pose_geometry: Geometry of the named-pose collision check (``mesh``: as MoveIt checks).
        decomposition_dir: For ``geometry="decomposed"``: output of ``setup-assist decompose``
            (None: decompose now, through the decomposition cache).
        package_paths: ``--package-path`` values: package names ROS resolves, and where the
            self-check finds the installed packages (None: those the model was loaded with).
        description: ``--description-package`` / ``--vendor-description``.
        verify: Run the self-check after writing (load the package as MoveIt will).
        executor: Where the ACM sampling runs (:mod:`setup_assist.executors`; None = local, ``jobs``).
    """

    output_dir: Path
    spec: Spec = field(default_factory=empty_spec)
    ros_distro: str | None = None
    samples: int = 100_000
    seed: int = 0
    geometry: str = "hull"
    backend: str = "coal"
    jobs: int | None = None
    min_collision_fraction: float = 0.95
    decision_geometry: str | None = "mesh"
    falsify: bool = True
    falsify_restarts: int = FALSIFY_RESTARTS
    default_hide_limit: float = 0.01
    force: bool = False
    timestamp: int | None = None
    pose_geometry: str = "mesh"
    decomposition_dir: Path | None = None
    package_paths: tuple[str, ...] | None = None
    description: DescriptionOptions = field(default_factory=DescriptionOptions)
    verify: bool = True
    executor: Any = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.ros_distro is not None and self.ros_distro not in ROS_DISTROS:
            raise UsageError(f"unknown ROS distro '{self.ros_distro}'; choose one of {', '.join(ROS_DISTROS)}")
        if self.decomposition_dir is not None and self.geometry != "decomposed":
            raise UsageError("a decomposition directory is only used with geometry 'decomposed'")
        if isinstance(self.falsify_restarts, bool) or int(self.falsify_restarts) < 1:
            raise UsageError(f"falsify restarts must be >= 1, got {self.falsify_restarts!r}")
        if not 0.0 <= float(self.default_hide_limit) <= 1.0:
            raise UsageError(f"default hide limit must be in [0, 1], got {self.default_hide_limit!r}")


@dataclass(frozen=True)
class GenerateResult:
    """What :func:`generate_package` did.

    Attributes:
        root: Package directory.
        package_name: Its ROS package name.
        ros_distro: The distro the files were written for.
        files: ``{relative path: text}`` as rendered.
        write: Per-file actions and the manifest.
        acm: The ACM and whether it was computed or reused.
        semantics: Groups, poses, ...
        urdf: How the package refers to the robot description.
        elapsed_s: Wall time [s].
        diagnostics: Every finding (model, ACM, semantics, package).
        check_package_paths: ``--package-path`` values that load the package (the self-check's).
        start: The start state (:class:`~setup_assist.emit.poses.StartState`; None: not computed).
    """

    root: Path
    package_name: str
    ros_distro: str
    files: dict[str, str]
    write: WriteReport
    acm: AcmOutcome
    semantics: Semantics
    urdf: UrdfRef
    elapsed_s: float
    diagnostics: tuple[Diagnostic, ...] = ()
    check_package_paths: tuple[str, ...] = ()
    start: Any = None

    def to_dict(self) -> dict[str, Any]:
        """JSON report (``--json``)."""
        return {
            "package_dir": str(self.root),
            "package_name": self.package_name,
            "ros_distro": self.ros_distro,
            "files": [a.to_dict() for a in self.write.actions],
            "acm": {"source": self.acm.source, "counts": self.acm.counts, "kept_user": self.acm.kept_user},
            "groups": {n: {"joints": list(g.variables), "chain": g.is_chain} for n, g in self.semantics.groups.items()},
            "named_poses": [f"{s.group}/{s.name}" for s in self.semantics.srdf.group_states],
            "srdf_kept": list(self.semantics.kept),
            "start_state": None
            if self.start is None
            else {
                "default_state_colliding": [list(p) for p in self.start.colliding],
                "moved": {j: list(v) for j, v in self.start.moved.items()},
                "found": self.start.found,
            },
            "urdf": {
                "package": self.urdf.package,
                "relative_path": self.urdf.relative_path,
                "xacro_args": dict(self.urdf.xacro_args),
                "vendored": self.urdf.package == self.package_name,
            },
            "validate_package_paths": list(self.check_package_paths),
            "elapsed_s": round(self.elapsed_s, 3),
            "diagnostics": [d.to_dict() for d in self.diagnostics],
        }


# ---------------------------------------------------------------------------------------------
# inputs


def _source_ref(model: RobotModel, urdf: UrdfRef, desc: DescriptionRef) -> str:
    """Where the robot came from, as the manifest records it (no machine path): ``package://pkg/path``,
    or the file name of a vendored file that is in no package (its hash is recorded beside it)."""
    src = Path(model.source_path).resolve()
    if desc.vendored:
        found = find_enclosing_package(src)
        if found is None:
            return src.name
        return f"package://{found[0]}/{src.relative_to(found[1]).as_posix()}"
    return f"package://{urdf.package}/{urdf.relative_path}"


def _spec_ref(path: str | Path, root: Path) -> str:
    """The spec file relative to the package when inside it, else its name (no machine path)."""
    p, r = Path(path).resolve(), root.resolve()
    return p.relative_to(r).as_posix() if p.is_relative_to(r) else p.name


def _robot_fingerprint(model: RobotModel) -> dict[str, Any]:
    meshes = {}
    for ln in model.links:
        for c in ln.collisions:
            if c.mesh is not None:
                meshes[f"{ln.name}[{c.index}]"] = c.mesh.sha256
    return {
        "urdf_sha256": sha256_bytes(model.urdf_xml.encode("utf-8")),
        "collision_meshes": dict(sorted(meshes.items())),
    }


def _library_versions() -> dict[str, str]:
    from importlib import metadata

    out = {}
    for lib in _LIBRARIES:
        try:
            out[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            pass
    return out


def _acm_settings(options: GenerateOptions) -> dict[str, Any]:
    """Every option that changes the ACM (the manifest's ``acm`` record and its fingerprint)."""
    return {
        "samples": int(options.samples),
        "seed": int(options.seed),
        "geometry": options.geometry,
        "decision_geometry": options.decision_geometry or options.geometry,
        "backend": options.backend,
        "min_collision_fraction": float(options.min_collision_fraction),
        "falsify": bool(options.falsify),
        "falsify_restarts": int(options.falsify_restarts) if options.falsify else None,
        "default_hide_limit": float(options.default_hide_limit),
    }


def _fp(obj: Any) -> str:
    return sha256_bytes(dumps_json(obj).encode("utf-8"))


def _decomposition(model: RobotModel, options: GenerateOptions) -> Any:
    """Convex pieces for ``geometry="decomposed"``: loaded from a directory, or computed (cached)."""
    if options.decomposition_dir is not None:
        from setup_assist.geometry import load_decomposition

        return load_decomposition(options.decomposition_dir, model)
    from setup_assist.geometry import DecomposeOptions, decompose_robot

    return decompose_robot(model, DecomposeOptions(jobs=options.jobs))


def _pieces_digest(decomposition: Any) -> str:
    """Hash of every convex piece (the ACM depends on them)."""
    import hashlib

    import numpy as np

    h = hashlib.sha256()
    for key in sorted(decomposition.pieces):
        h.update(repr(key).encode())
        for p in decomposition.pieces[key]:
            h.update(np.ascontiguousarray(p.vertices, dtype=np.float64).tobytes())
    return h.hexdigest()


def _read_existing_srdf(path: Path, force: bool, diags: list[Diagnostic]) -> Srdf | None:
    if not path.is_file():
        return None
    from setup_assist.runtime.package import load_srdf

    try:
        return load_srdf(path, lenient=False)  # xacro-expanded as MoveIt loads it; strict: merge loses nothing
    except SrdfError as e:
        if force:
            diags.append(Diagnostic("warning", "srdf-unreadable", f"old SRDF ignored (--force): {e}", path=str(path)))
            return None
        raise SrdfError(
            f"{e.message}; the old SRDF cannot be merged: fix it, delete it, or pass --force to replace it",
            path=e.path,
            line=e.line,
        ) from e


# ---------------------------------------------------------------------------------------------


def generate_package(
    model: RobotModel,
    options: GenerateOptions,
    on_progress: Callable[[int, int], None] | None = None,
    on_stage: Callable[[str, int, int], None] | None = None,
) -> GenerateResult:
    """Generate (or regenerate in place) the MoveIt config package of ``model``.

    ``on_progress(done, total)`` reports the ACM sampling, ``on_stage(stage, done, total)`` its
    later stages (the targeted search of Never pairs).

    Raises:
        SpecError: invalid spec names or values (with file and line).
        PoseCollisionError: a named pose in collision.
        SrdfError: the old SRDF in the package is unreadable (without ``force``).
        UsageError: the output path is a file, or a bad option.
        UnsafeNameError: the robot name cannot be a file name (``../x``, ``a/b``, a newline).
        OutputError: a write failed or would leave the output directory.
    """
    t0 = time.perf_counter()
    root = Path(options.output_dir)
    check_output_dir(root)
    # the robot name becomes config/<name>.srdf etc.: refused here when it is no safe file name
    file_component(model.name, what="robot name", suffix=".ros2_control.xacro", path=model.source_path)
    with output_lock(root):  # a concurrent run into the same directory waits for this one
        return _generate_locked(model, options, root, t0, on_progress, on_stage)


def _generate_locked(
    model: RobotModel,
    options: GenerateOptions,
    root: Path,
    t0: float,
    on_progress: Callable[[int, int], None] | None,
    on_stage: Callable[[str, int, int], None] | None = None,
) -> GenerateResult:
    spec = options.spec
    diags: list[Diagnostic] = list(model.diagnostics)
    previous = read_manifest(root)
    distro = options.ros_distro or spec.ros_distro or DEFAULT_ROS_DISTRO
    package_name = spec.package_name or default_package_name(model.name)
    desc, check_paths = resolve_description(
        model,
        package_paths=options.package_paths,
        options=options.description,
        package_name=package_name,
        output_dir=root,
    )
    urdf = desc.urdf
    diags += desc.diagnostics

    srdf_rel = f"config/{model.name}.srdf"
    from setup_assist.runtime.package import regeneration_srdf

    existing = _read_existing_srdf(regeneration_srdf(root, srdf_rel), options.force, diags)
    if existing is not None and existing.robot_name != model.name:
        diags.append(
            Diagnostic(
                "warning",
                "srdf-other-robot",
                f"old SRDF is for robot '{existing.robot_name}', not '{model.name}': ignored",
                path=str(root / srdf_rel),
            )
        )
        existing = None

    # the ACM
    robot_fp = _robot_fingerprint(model)
    acm_settings = _acm_settings(options)
    decomposition = None
    if options.geometry == "decomposed":
        decomposition = _decomposition(model, options)
        acm_settings["decomposition_sha256"] = _pieces_digest(decomposition)
    acm_fp = _fp({"robot": robot_fp, "acm": acm_settings})
    prev_acm_fp = (previous or {}).get("fingerprints", {}).get("acm")
    if existing is not None and previous is not None and prev_acm_fp == acm_fp and existing.disabled:
        acm = reuse_acm(existing)
        log.info("robot and ACM options unchanged: reusing the ACM of %s", srdf_rel)
    else:
        from setup_assist.collision import CollisionOptions

        copts = CollisionOptions(
            samples=int(options.samples),
            seed=int(options.seed),
            min_collision_fraction=float(options.min_collision_fraction),
            geometry=options.geometry,
            backend=options.backend,
            jobs=options.jobs,
            decomposition=decomposition,
            decision_geometry=options.decision_geometry,
            falsify=bool(options.falsify),
            falsify_restarts=int(options.falsify_restarts),
            default_hide_limit=float(options.default_hide_limit),
            executor=options.executor,
        )
        acm = compute_acm(model, copts, existing=existing, on_progress=on_progress, on_stage=on_stage)
    diags += acm.diagnostics

    # the start state: MoveIt's default state, moved off a collision under this ACM
    start = place_start_state(
        model, acm.pairs, geometry=options.pose_geometry, backend=options.backend, seed=options.seed
    )
    diags += start.diagnostics

    # groups, poses, ...
    sem = build_semantics(
        model,
        spec,
        existing=existing,
        previous=(previous or {}).get("srdf_generated"),
        force=options.force,
        start=start.values,
    )
    diags += sem.diagnostics
    srdf = replace(sem.srdf, disabled=acm.pairs)
    check_names(_package_names(srdf, urdf=model.source_path, spec=spec.path or model.source_path))

    states = {(s.group, s.name): s for s in srdf.group_states}
    poses = [(g, n, states[(g, n)].as_dict()) for g, n in sem.checked_poses if (g, n) in states]
    spec_lines = {(p.group, p.name): p.line for p in spec.named_poses}
    check_poses(
        model,
        poses,
        acm.pairs,
        geometry=options.pose_geometry,
        backend=options.backend,
        lines=spec_lines,
        spec_path=spec.path,
        checker=start.checker,
        inferred=() if start.found else [p for p in sem.checked_poses if p not in spec_lines],
        base=start.q,
    )

    initial = _initial_positions(model, srdf, spec, start.values)

    inputs_fp = _fp(
        {
            "tool": __version__,
            "acm": acm_fp,
            "spec": spec.sha256,
            "distro": distro,
            "package_name": package_name,
            "urdf": [urdf.package, urdf.relative_path, list(urdf.xacro_args)],
        }
    )
    timestamp = _timestamp(options, previous, inputs_fp)
    inputs = PackageInputs(model, sem, srdf, spec, distro, package_name, urdf, timestamp, initial)
    files: dict[str, str | bytes] = dict(render_config(inputs))
    files.update(desc.files)
    files.update(own_description_files(model, root, urdf, package_name, files))
    diags += _package_diagnostics(model, inputs, vendored=desc.vendored)

    manifest = {
        "format": MANIFEST_FORMAT,
        "tool": {"name": "setup-assist", "version": __version__},
        "libraries": _library_versions(),
        "generated_timestamp": timestamp,
        "ros_distro": distro,
        "package_name": package_name,
        "inputs": {
            "robot": {"path": _source_ref(model, urdf, desc), "xacro_args": dict(model.xacro_args), **robot_fp},
            "spec": {"path": _spec_ref(spec.path, root), "sha256": spec.sha256} if spec.path else None,
        },
        "acm": {**acm_settings, "counts": acm.counts},
        "fingerprints": {"acm": acm_fp, "inputs": inputs_fp},
        "srdf_generated": sem.generated,
    }
    report = write_config(root, files, manifest, previous=previous, force=options.force, merge_paths=(srdf_rel,))
    if options.verify:
        from setup_assist.emit.selfcheck import check_package_loads

        check_package_loads(root, check_paths, model)
    return GenerateResult(
        root,
        package_name,
        distro,
        files,
        report,
        acm,
        sem,
        urdf,
        time.perf_counter() - t0,
        tuple(diags),
        check_paths,
        start,
    )


def _package_names(srdf: Srdf, *, urdf, spec):
    """``(what, name, file)`` of every name the package writes (the SRDF names every link and
    joint used); link and joint names come from the URDF, the others from the spec (or inferred)."""
    for g in srdf.groups:
        yield "group", g.name, spec
        yield from (("link", x, urdf) for x in g.links)
        yield from (("joint", x, urdf) for x in g.joints)
    for s in srdf.group_states:
        yield "named pose", s.name, spec
        yield from (("joint", j, urdf) for j in s.as_dict())
    for e in srdf.end_effectors:
        yield "end effector", e.name, spec
    for v in srdf.virtual_joints:
        yield "virtual joint", v.name, spec
        yield "frame", v.parent_frame, spec
    for p in srdf.passive_joints:
        yield "passive joint", p.name, urdf
    for d in (*srdf.disabled, *srdf.enabled):
        yield "link", d.link1, urdf
        yield "link", d.link2, urdf


def _package_diagnostics(model: RobotModel, inputs: PackageInputs, *, vendored: bool = False) -> list[Diagnostic]:
    """Findings about the package as MoveIt will run it."""
    out = []
    grouped = {j for g in inputs.semantics.groups.values() for j in g.variables}
    tagged = sorted(grouped & set(inputs.urdf_interfaces))
    if tagged:
        out.append(
            Diagnostic(
                "warning",
                "urdf-ros2-control",
                f"the URDF has its own <ros2_control> entries for {', '.join(tagged)}: as MoveIt's assistant does, no fake "
                "(mock_components) hardware is added for them, so demo.launch.py starts the URDF's hardware plugin",
            )
        )
    rel = sorted({c.mesh_uri for ln in model.links for c in ln.collisions if c.mesh_uri and "://" not in c.mesh_uri})
    rel += sorted({m.uri for m in model.resolved_meshes if "://" not in m.uri and m.uri not in rel})
    if rel and not vendored:  # a vendored copy has them rewritten
        out.append(
            Diagnostic(
                "warning",
                "mesh-uri-relative",
                f"mesh URIs relative to the URDF file ({', '.join(rel[:4])}{' ...' if len(rel) > 4 else ''}) do not resolve once the "
                "description is a robot_description string in ROS; use package://<package>/... URIs",
            )
        )
    return out


def _timestamp(options: GenerateOptions, previous: dict | None, inputs_fp: str) -> int:
    if options.timestamp is not None:
        return int(options.timestamp)
    if (
        previous
        and previous.get("fingerprints", {}).get("inputs") == inputs_fp
        and isinstance(previous.get("generated_timestamp"), int)
    ):
        return int(previous["generated_timestamp"])
    sde = os.environ.get("SOURCE_DATE_EPOCH")
    if sde and sde.strip().isdigit():
        return int(sde)
    return int(time.time())


def _initial_positions(model: RobotModel, srdf: Srdf, spec: Spec, start: dict[str, float]) -> dict[str, float]:
    """``{joint: value}`` for ros2_control: the start state (MoveIt's default state unless it
    collides), overlaid by every pose named ``spec.initial_pose`` (default ``home``); mimic
    joints follow their masters."""
    name = spec.initial_pose or "home"
    values = dict(start)
    found = False
    for s in srdf.group_states:
        if s.name == name:
            found = True
            values.update({j: v for j, v in s.as_dict().items() if j in values})
    if spec.initial_pose and not found:
        names = sorted({s.name for s in srdf.group_states})
        raise spec.error(f"initial_pose: no named pose '{name}'; valid: {', '.join(names) or '(none)'}")
    for j in model.mimic_joints:
        if j.mimic is not None and j.mimic.joint in values:
            values[j.name] = j.mimic.multiplier * values[j.mimic.joint] + j.mimic.offset
    return values


__all__ = [
    "MANIFEST_NAME",
    "DescriptionOptions",
    "GenerateOptions",
    "GenerateResult",
    "generate_package",
    "urdf_reference",
]
