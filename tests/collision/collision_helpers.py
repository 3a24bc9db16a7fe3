"""URDF snippets for the collision tests (a uniquely named module: several test folders have a conftest)."""

from __future__ import annotations


def box_link(name: str, size: tuple[float, float, float] | None, xyz=(0.0, 0.0, 0.0)) -> str:
    """A ``<link>`` with one box collision element (or none when ``size`` is None)."""
    if size is None:
        return f'  <link name="{name}"/>\n'
    x, y, z = xyz
    sx, sy, sz = size
    return (
        f'  <link name="{name}"><collision><origin xyz="{x} {y} {z}"/>'
        f'<geometry><box size="{sx} {sy} {sz}"/></geometry></collision></link>\n'
    )


def joint(
    name: str, kind: str, parent: str, child: str, xyz=(0.0, 0.0, 0.0), axis=(0, 0, 1), limits=(-1.0, 1.0)
) -> str:
    """A ``<joint>``; limits are written for revolute and prismatic joints."""
    x, y, z = xyz
    lim = (
        f'<limit lower="{limits[0]}" upper="{limits[1]}" effort="1" velocity="1"/>'
        if kind in ("revolute", "prismatic")
        else ""
    )
    ax = f'<axis xyz="{axis[0]} {axis[1]} {axis[2]}"/>' if kind != "fixed" else ""
    return (
        f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{x} {y} {z}"/>{ax}{lim}</joint>\n'
    )
