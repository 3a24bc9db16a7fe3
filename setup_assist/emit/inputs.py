"""What the renderer's contexts are computed from: :class:`PackageInputs` and its parts.

Also the names several files share (package name rule, ros2_control interfaces, launch stems).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cached_property

from setup_assist.emit.semantics import Semantics
from setup_assist.emit.spec import Spec
from setup_assist.model import RobotModel
from setup_assist.names import file_component
from setup_assist.srdf import Srdf

COMMAND_INTERFACES = ("position",)
STATE_INTERFACES = ("position", "velocity")
#: Launch bundles of MSA, in its order: file stem → moveit_configs_utils function.
LAUNCH_FILES = (
    "rsp",
    "moveit_rviz",
    "move_group",
    "static_virtual_joint_tfs",
    "spawn_controllers",
    "demo",
    "setup_assistant",
    "warehouse_db",
)


@dataclass(frozen=True)
class UrdfRef:
    """How the package refers to the robot description.

    Never an absolute path (see :mod:`setup_assist.emit.description`).

    Attributes:
        package: ROS package holding the file (the config package itself when vendored).
        relative_path: Path inside that package.
        xacro_args: ``(name, value)`` pairs recorded in ``.setup_assistant``.
        robot_args: Names of the ``<xacro:arg>`` the description declares itself (the config's
            ``<robot>.urdf.xacro`` must not shadow them).
        depends: Other packages a vendored copy refers to (``$(find pkg)``), for ``package.xml``.
    """

    package: str
    relative_path: str
    xacro_args: tuple[tuple[str, str], ...] = ()
    robot_args: frozenset[str] = frozenset()
    depends: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.package or self.relative_path.startswith("/"):
            raise ValueError(f"a package-relative description reference is needed, got {self!r}")

    @property
    def location(self) -> str:
        """``$(find pkg)/rel/path``, as xacro includes it."""
        return f"$(find {self.package})/{self.relative_path}"

    @property
    def initial_positions_arg(self) -> str:
        """The wrapper's xacro arg for ``initial_positions.yaml``: MSA's ``initial_positions_file``,
        unless the description declares an argument of that name itself."""
        name = "initial_positions_file"
        while name in self.robot_args:
            name = f"moveit_{name}"
        return name

    @property
    def xacro_args_text(self) -> str:
        """``a:=1 b:=2`` (what ``.setup_assistant`` stores)."""
        return " ".join(f"{k}:={v}" for k, v in self.xacro_args)


@dataclass(frozen=True)
class ControllerInfo:
    """A controller as both YAML files describe it."""

    name: str
    moveit_type: str  # FollowJointTrajectory | GripperCommand
    ros2_type: str
    joints: tuple[str, ...]
    action_ns: str
    default: bool
    command_interfaces: tuple[str, ...]
    state_interfaces: tuple[str, ...]


@dataclass(frozen=True)
class PackageInputs:
    """Everything :func:`setup_assist.emit.render.render_config` needs; rendering is pure in these.

    Attributes:
        model: The robot.
        semantics: Groups, poses, end effectors, virtual/passive joints.
        srdf: The complete SRDF (semantics plus the ACM).
        spec: The spec (empty without ``--spec``).
        ros_distro: ``humble`` or ``jazzy``.
        package_name: The config package's name.
        urdf: How to find the robot description.
        timestamp: ``generated_timestamp`` of ``.setup_assistant`` [s since epoch].
        initial_positions: ``{joint: value}`` for ``initial_positions.yaml`` (home pose).
    """

    model: RobotModel
    semantics: Semantics
    srdf: Srdf
    spec: Spec
    ros_distro: str
    package_name: str
    urdf: UrdfRef
    timestamp: int
    initial_positions: dict[str, float] = field(default_factory=dict)

    @property
    def robot_name(self) -> str:
        """The URDF robot name (file names and ``MoveItConfigsBuilder``'s first argument)."""
        return self.model.name

    @property
    def srdf_relpath(self) -> str:
        """``config/<robot>.srdf``."""
        return "config/" + file_component(self.robot_name, what="robot name", suffix=".srdf")

    @cached_property
    def urdf_interfaces(self) -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
        """``{joint: (command, state)}`` interfaces of the URDF's own ``<ros2_control>`` tags."""
        return urdf_ros2_control(self.model)

    @property
    def passive(self) -> frozenset[str]:
        """Passive joint names."""
        return frozenset(p.name for p in self.srdf.passive_joints)


def urdf_ros2_control(model: RobotModel) -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
    """Joints that already have a ``<ros2_control>`` entry in the URDF, with their interfaces.

    MoveIt's assistant leaves those joints alone (no fake-hardware entry: a joint must belong to
    one hardware system only) and takes their controller interfaces from these tags.
    """
    from lxml import etree

    try:
        root = etree.fromstring(model.urdf_xml.encode("utf-8"))
    except etree.XMLSyntaxError:
        return {}
    out: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {}
    for rc in root.findall("ros2_control"):
        for j in rc.findall("joint"):
            name = j.get("name")
            if name:
                cmd = tuple(x.get("name") for x in j.findall("command_interface") if x.get("name"))
                st = tuple(x.get("name") for x in j.findall("state_interface") if x.get("name"))
                out[name] = (cmd, st)
    return out


def default_package_name(robot_name: str) -> str:
    """``<robot>_moveit_config`` made a valid ROS package name (lower case, ``_``)."""
    base = re.sub(r"[^a-z0-9_]+", "_", robot_name.lower()).strip("_") or "robot"
    if not base[0].isalpha():
        base = "robot_" + base
    return f"{base}_moveit_config"
