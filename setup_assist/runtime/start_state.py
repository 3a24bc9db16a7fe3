"""Where joints start when a request does not set them (the package's initial positions)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from setup_assist.errors import SetupAssistError
from setup_assist.runtime.discovery import rel as _rel
from setup_assist.runtime.layout import PackageLayout
from setup_assist.runtime.yamlsrc import read_yaml


@dataclass(frozen=True)
class InitialState:
    """Where joints start when a request does not set them.

    Attributes:
        values: ``{joint: value}`` found (may cover only some joints).
        source: What they came from, for reports: ``ros2_control initial_value in <urdf>``,
            ``config/initial_positions.yaml`` or ``MoveIt's default state``.
        path: The file, if any.
    """

    values: dict[str, float]
    source: str
    path: str | None = None


def initial_state(layout: PackageLayout, model) -> InitialState:
    """The start state MoveIt's demo (ros2_control's fake hardware) has.

    ``mock_components`` starts each joint at the ``initial_value`` of its position state
    interface in the URDF's ``<ros2_control>`` block (which MSA's xacro fills from
    ``config/initial_positions.yaml``, with prefixes for multi-arm robots). Without one,
    ``config/initial_positions.yaml`` is read directly; without that, MoveIt's default state
    (0, or the middle of bounds that exclude 0).
    """
    values = ros2_control_initial_values(getattr(model, "urdf_xml", "") or "")
    names = set(model.active_joint_names)
    values = {j: v for j, v in values.items() if j in names}
    if values:
        return InitialState(values, f"ros2_control initial_value in {_rel(layout.root, Path(model.source_path))}", model.source_path)
    ip = layout.root / "config" / "initial_positions.yaml"
    if ip.is_file():
        try:
            doc = read_yaml(ip)
        except SetupAssistError:
            doc = None
        vals = doc.get("initial_positions") if doc is not None else None
        if isinstance(vals, dict):
            got = {
                j: float(v)
                for j, v in vals.items()
                if j in names and isinstance(v, (int, float)) and not isinstance(v, bool)
            }
            if got:
                return InitialState(got, "config/initial_positions.yaml", str(ip))
    return InitialState({}, "MoveIt's default state (0, or mid-bounds where 0 is outside)")


def ros2_control_initial_values(urdf_xml: str) -> dict[str, float]:
    """``{joint: initial_value}`` of the position state interfaces in ``<ros2_control>`` blocks."""
    if "ros2_control" not in urdf_xml:
        return {}
    from setup_assist.errors import ModelLoadError
    from setup_assist.model.xmlsafe import parse_xml

    try:
        root = parse_xml(urdf_xml.encode("utf-8"), "<urdf>").getroot()
    except ModelLoadError:
        return {}
    out: dict[str, float] = {}
    for rc in root.iter("ros2_control"):
        for j in rc.iter("joint"):
            name = j.get("name")
            for si in j.findall("state_interface"):
                if si.get("name") != "position":
                    continue
                for prm in si.findall("param"):
                    if prm.get("name") == "initial_value" and name:
                        try:
                            out[name] = float((prm.text or "").strip())
                        except ValueError:
                            continue
    return out
