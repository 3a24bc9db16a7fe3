"""The spec file (``generate --spec SPEC.yaml``): what to override or add to the inferred config.

:func:`load_spec` checks the file's structure (keys, types, values) and returns a frozen
:class:`Spec`; names of links, joints and groups are checked against the robot later, when the
semantic model is built (:mod:`setup_assist.emit.semantics`). Every error is a
:class:`~setup_assist.errors.SpecError` carrying the file and line, and saying what is valid.
The format is documented in ``docs/spec.md``. The result types are in :mod:`.spec_types`, the
section readers in :mod:`.spec_sections`; this module re-exports both.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

#: ROS 2 distributions whose MoveIt schema we know (pipeline adapters, gripper controller type).
from setup_assist.choices import ROS_DISTROS
from setup_assist.emit.spec_sections import (
    _check_package_name,
    _controllers,
    _end_effectors,
    _groups,
    _joint_limits,
    _kinematics,
    _planning,
    _poses,
    _Reader,
    _sensors,
    _virtual_joints,
    unknown_name_message,
    valid_list,
)
from setup_assist.emit.spec_types import (
    _TOP_KEYS,
    CONTROLLER_TYPES,
    DEFAULT_ROS_DISTRO,
    INTERFACES,
    OMPL_PLANNERS,
    SENSOR_TYPES,
    VIRTUAL_JOINT_TYPES,
    ControllerSpec,
    EndEffectorSpec,
    GroupSpec,
    KinematicsSpec,
    PlannerGroupSpec,
    PoseSpec,
    SensorSpec,
    Spec,
    VirtualJointSpec,
    empty_spec,
)
from setup_assist.emit.spec_yaml import _line, _LineLoader, _Map
from setup_assist.errors import SpecError

# ---------------------------------------------------------------------------------------------
# loading


class SpecNotFoundError(SpecError):
    """The spec file does not exist or is a directory (an unreadable input: exit 2)."""

    exit_code = 2


def load_spec(path: str | Path) -> Spec:
    """Read and check a spec file.

    Raises:
        SpecError: unreadable file, YAML syntax error, unknown key (the message lists the valid
            keys), wrong type or value; with the file and line.
    """
    from setup_assist.fileio import sha256_bytes
    from setup_assist.readers import read_capped

    data = read_capped(path, what="spec file", kind="yaml", error=SpecError, missing=SpecNotFoundError, named=True)
    return parse_spec(data.decode("utf-8", errors="replace"), path=str(path), sha256=sha256_bytes(data))


def parse_spec(text: str, *, path: str | None = None, sha256: str | None = None) -> Spec:
    """Parse spec ``text`` (see :func:`load_spec`)."""
    from setup_assist.readers import YamlLimitError, load_yaml

    try:
        doc = load_yaml(text, path, loader=_LineLoader)
    except (SpecError, YamlLimitError) as e:
        raise SpecError(e.message, path=path, line=e.line) from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise SpecError(
            f"invalid YAML: {getattr(e, 'problem', None) or e}", path=path, line=mark.line + 1 if mark else None
        ) from None
    r = _Reader(path)
    if doc is None:
        doc = _Map()
        doc.key_lines = {}
    top = r.mapping(doc, "the spec", 1)
    r.keys(top, _TOP_KEYS, "spec")
    kw: dict[str, Any] = {"path": path, "sha256": sha256}

    if "version" in top and top["version"] != 1:
        raise r.err(f"unsupported spec version {top['version']!r}; this tool reads version 1", _line(top, "version"))

    if "package" in top:
        pk = r.mapping(top["package"], "package", _line(top, "package"))
        fields = ("name", "version", "description", "author_name", "author_email", "license")
        r.keys(pk, fields, "package")
        for f in fields:
            if f in pk:
                kw["package_name" if f == "name" else "package_version" if f == "version" else f] = r.string(
                    pk[f], f"package.{f}", _line(pk, f)
                )
        if kw.get("package_name"):
            _check_package_name(r, kw["package_name"], _line(pk, "name"))

    if "ros_distro" in top:
        kw["ros_distro"] = r.choice(top["ros_distro"], "ros_distro", _line(top, "ros_distro"), ROS_DISTROS)
    if "infer" in top:
        kw["infer"] = r.boolean(top["infer"], "infer", _line(top, "infer"))

    kw["groups"] = tuple(_groups(r, top))
    kw["end_effectors"] = tuple(_end_effectors(r, top))
    kw["named_poses"] = tuple(_poses(r, top))
    if "initial_pose" in top:
        kw["initial_pose"] = r.string(top["initial_pose"], "initial_pose", _line(top, "initial_pose"))
    if "virtual_joints" in top:
        kw["virtual_joints"] = tuple(_virtual_joints(r, top))
    if "passive_joints" in top:
        v = top["passive_joints"]
        kw["passive_joints"] = () if v is None else r.strings(v, "passive_joints", _line(top, "passive_joints"))
    kw["kinematics"] = tuple(_kinematics(r, top))
    kw["controllers"] = tuple(_controllers(r, top))
    if "trajectory_execution" in top:
        te = r.mapping(top["trajectory_execution"], "trajectory_execution", _line(top, "trajectory_execution"))
        valid = (
            "allowed_execution_duration_scaling",
            "allowed_goal_duration_margin",
            "allowed_start_tolerance",
            "execution_duration_monitoring",
            "execution_velocity_scaling",
            "wait_for_trajectory_completion",
        )
        r.keys(te, valid, "trajectory_execution")
        items = []
        for k in valid:
            if k in te:
                if k in ("execution_duration_monitoring", "wait_for_trajectory_completion"):
                    items.append((k, r.boolean(te[k], f"trajectory_execution.{k}", _line(te, k))))
                else:
                    items.append((k, r.number(te[k], f"trajectory_execution.{k}", _line(te, k), lo=0.0)))
        kw["trajectory_execution"] = tuple(items)
    _planning(r, top, kw)
    _joint_limits(r, top, kw)
    kw["sensors"] = tuple(_sensors(r, top))
    return Spec(**kw)


__all__ = [
    "CONTROLLER_TYPES",
    "DEFAULT_ROS_DISTRO",
    "INTERFACES",
    "OMPL_PLANNERS",
    "ROS_DISTROS",
    "SENSOR_TYPES",
    "VIRTUAL_JOINT_TYPES",
    "_TOP_KEYS",
    "ControllerSpec",
    "EndEffectorSpec",
    "GroupSpec",
    "KinematicsSpec",
    "PlannerGroupSpec",
    "PoseSpec",
    "SensorSpec",
    "Spec",
    "SpecNotFoundError",
    "VirtualJointSpec",
    "empty_spec",
    "load_spec",
    "parse_spec",
    "unknown_name_message",
    "valid_list",
]
