"""Emit stage: the semantic model (groups, poses, ...) and the MoveIt 2 config package files.

* :func:`load_spec` → :class:`Spec` (the ``--spec`` file, validated).
* :func:`build_semantics` → :class:`Semantics` (inferred + spec + hand-added SRDF content).
* :func:`render_config` → ``{relative path: text}`` (pure; diffable against golden files).
* :func:`write_config` → atomic writes that keep user edits, manifest last.
* :func:`generate_package` → all of the above plus the ACM, for ``setup-assist generate``.
"""

from setup_assist.emit.acm import PoseCollisionError
from setup_assist.emit.context import PackageInputs, UrdfRef, default_package_name
from setup_assist.emit.description import DescriptionOptions
from setup_assist.emit.generate import GenerateOptions, GenerateResult, generate_package, urdf_reference
from setup_assist.emit.groups import infer_arms
from setup_assist.emit.render import MANIFEST_NAME, render_config
from setup_assist.emit.semantics import Semantics, build_semantics
from setup_assist.emit.spec import Spec, empty_spec, load_spec, parse_spec
from setup_assist.emit.write import WriteReport, read_manifest, write_config

__all__ = [
    "MANIFEST_NAME",
    "GenerateOptions",
    "GenerateResult",
    "PackageInputs",
    "PoseCollisionError",
    "Semantics",
    "Spec",
    "DescriptionOptions",
    "UrdfRef",
    "WriteReport",
    "build_semantics",
    "default_package_name",
    "empty_spec",
    "generate_package",
    "infer_arms",
    "load_spec",
    "parse_spec",
    "read_manifest",
    "render_config",
    "urdf_reference",
    "write_config",
]
