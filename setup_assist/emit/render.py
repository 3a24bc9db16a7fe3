"""Render a config package to text: ``render_config(inputs) -> {relative path: text}`` (pure).

One jinja2 template per emitted file lives in ``templates/`` (shipped inside the wheel as
``setup_assist/templates``); the SRDF is written by :func:`setup_assist.srdf.write_srdf`.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import jinja2

from setup_assist.emit import context as ctx
from setup_assist.emit import encode
from setup_assist.emit.context import LAUNCH_FILES, PackageInputs
from setup_assist.emit.yamlfmt import yaml_float, yaml_scalar
from setup_assist.names import file_component
from setup_assist.resources import templates_dir
from setup_assist.srdf import write_srdf

#: File written last and not part of the package proper.
MANIFEST_NAME = ".setup_assist_manifest.json"


@lru_cache(maxsize=4)
def environment(directory: str | None = None) -> jinja2.Environment:
    """The jinja2 environment: StrictUndefined, trailing newlines kept, block tags trimmed."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(directory or str(templates_dir())),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        autoescape=False,
    )
    # every name or user string is printed through the filter of the format it lands in
    # (setup_assist.emit.encode): a name that format cannot hold is refused, never mangled
    env.filters["ys"] = yaml_scalar
    env.filters["yk"] = encode.yaml_key
    env.filters["yc"] = encode.yaml_comment
    env.filters["yf"] = yaml_float
    env.filters["xml"] = encode.xml
    env.filters["xc"] = encode.xml_comment
    env.filters["xacro"] = encode.xacro
    env.filters["xacro_str"] = encode.xacro_string
    env.filters["xacro_include"] = encode.xacro_include
    env.filters["pystr"] = encode.python_string
    return env


def render_template(name: str, context: dict, *, directory: str | Path | None = None) -> str:
    """Render ``templates/<name>`` with ``context``."""
    return environment(str(directory) if directory else None).get_template(name).render(**context)


def package_files(inp: PackageInputs) -> list[tuple[str, str, dict]]:
    """``(relative path, template, context)`` of every templated file, in writing order."""
    r = inp.robot_name
    file_component(r, what="robot name", suffix=".ros2_control.xacro")  # refuses a name unsafe as a file name
    files: list[tuple[str, str, dict]] = [
        ("config/kinematics.yaml", "config/kinematics.yaml.j2", ctx.kinematics_context(inp)),
        ("config/joint_limits.yaml", "config/joint_limits.yaml.j2", ctx.joint_limits_context(inp)),
        ("config/ompl_planning.yaml", "config/ompl_planning.yaml.j2", ctx.ompl_context(inp)),
        ("config/pilz_cartesian_limits.yaml", "config/pilz_cartesian_limits.yaml.j2", {}),
        ("config/moveit_controllers.yaml", "config/moveit_controllers.yaml.j2", ctx.moveit_controllers_context(inp)),
        ("config/ros2_controllers.yaml", "config/ros2_controllers.yaml.j2", ctx.ros2_controllers_context(inp)),
    ]
    control = bool(ctx.control_joints(inp))
    if control:  # MSA: only when some group joint lacks a <ros2_control> tag in the URDF
        files += [
            ("config/initial_positions.yaml", "config/initial_positions.yaml.j2", ctx.initial_positions_context(inp)),
            (f"config/{r}.ros2_control.xacro", "config/robot.ros2_control.xacro.j2", ctx.ros2_control_context(inp)),
        ]
    if control:
        files.append((f"config/{r}.urdf.xacro", "config/robot.urdf.xacro.j2", ctx.urdf_xacro_context(inp)))
    files.append(("config/moveit.rviz", "config/moveit.rviz.j2", ctx.rviz_context(inp)))
    files.append(("config/moveit_cpp.yaml", "config/moveit_cpp.yaml.j2", ctx.moveit_cpp_context(inp)))
    if inp.spec.sensors:
        files.append(("config/sensors_3d.yaml", "config/sensors_3d.yaml.j2", ctx.sensors_context(inp)))
    for stem in LAUNCH_FILES:
        files.append((f"launch/{stem}.launch.py", "launch/generic.launch.py.j2", ctx.launch_context(inp, stem)))
    files += [
        ("package.xml", "package.xml.j2", ctx.package_xml_context(inp)),
        ("CMakeLists.txt", "CMakeLists.txt.j2", ctx.cmake_context(inp)),
        (".setup_assistant", ".setup_assistant.j2", ctx.setup_assistant_context(inp)),
    ]
    return files


def render_config(inp: PackageInputs, *, templates: str | Path | None = None) -> dict[str, str]:
    """Every file of the package as text, keyed by its path relative to the package root.

    Pure: the same inputs give the same texts (no clock, no file system besides the templates).
    The manifest is not included (see :mod:`setup_assist.emit.write`).
    """
    out = {inp.srdf_relpath: write_srdf(inp.srdf)}
    for rel, tpl, c in package_files(inp):
        out[rel] = render_template(tpl, c, directory=templates)
    return out
