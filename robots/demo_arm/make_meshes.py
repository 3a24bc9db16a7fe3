#!/usr/bin/env python3
"""Generate every mesh of the demo_arm_description package (deterministic, numpy + trimesh only).

Run from anywhere:  python robots/demo_arm/make_meshes.py
Writes into robots/demo_arm/meshes/ :

  collision/shoulder_fork.stl  U-shaped clevis of the shoulder (concave), metres
  collision/upper_arm_mm.stl   tapered upper-arm body, stored in MILLIMETRES (URDF scales by 0.001)
  collision/wrist_1.stl        forearm-roll housing ending in a fork (concave), metres;
                               referenced with a relative path (../meshes/collision/wrist_1.stl)
  collision/finger.stl         left finger; the right finger reuses it mirrored (scale 1 -1 1)
  visual/base.obj              lathe-turned base with a foot flange (OBJ visual mesh)
  visual/gripper_base.stl      chamfered gripper housing (visual only)

All frames match the link frames used in urdf/demo_arm_macro.xacro and urdf/gripper_macro.xacro.
Collision STLs are binary, watertight, consistently wound with outward normals.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import trimesh

HERE = Path(__file__).resolve().parent
OUT = HERE / "meshes"


# --------------------------------------------------------------------------------------------
# small geometry helpers
# --------------------------------------------------------------------------------------------
def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _ear_clip(poly: np.ndarray) -> np.ndarray:
    """Triangulate a simple polygon (no holes) by ear clipping. Returns (m, 3) indices, CCW."""
    n = len(poly)
    idx = list(range(n))
    if _signed_area(poly) < 0:
        idx.reverse()

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def inside(p, a, b, c):
        return cross(a, b, p) >= -1e-15 and cross(b, c, p) >= -1e-15 and cross(c, a, p) >= -1e-15

    tris = []
    guard = 0
    while len(idx) > 3:
        guard += 1
        if guard > 10 * n * n:
            raise RuntimeError("ear clipping failed (polygon not simple?)")
        m = len(idx)
        for k in range(m):
            i0, i1, i2 = idx[(k - 1) % m], idx[k], idx[(k + 1) % m]
            a, b, c = poly[i0], poly[i1], poly[i2]
            if cross(a, b, c) <= 1e-15:  # reflex or degenerate corner
                continue
            if any(inside(poly[j], a, b, c) for j in idx if j not in (i0, i1, i2)):
                continue
            tris.append((i0, i1, i2))
            del idx[k]
            break
        else:
            raise RuntimeError("no ear found (polygon not simple?)")
    tris.append(tuple(idx))
    return np.array(tris, dtype=np.int64)


def extrude(poly2d, lo: float, hi: float, axes: str) -> trimesh.Trimesh:
    """Extrude a 2D polygon between lo and hi.

    ``axes`` names the 3D axes of (u, v, extrusion), e.g. "yzx": polygon in the y-z plane,
    extruded along x from lo to hi.
    """
    poly = np.asarray(poly2d, dtype=np.float64)
    faces = _ear_clip(poly)
    mesh = trimesh.creation.extrude_triangulation(poly, faces, hi - lo)
    v = mesh.vertices.copy()
    v[:, 2] += lo
    out = np.zeros_like(v)
    for src, name in enumerate(axes):
        out[:, "xyz".index(name)] = v[:, src]
    mesh = trimesh.Trimesh(out, mesh.faces, process=True)
    # a permutation of axes may be a reflection: fix the winding so normals point outward
    trimesh.repair.fix_normals(mesh)
    return mesh


def arc(cx: float, cy: float, r: float, a0: float, a1: float, n: int) -> np.ndarray:
    t = np.linspace(a0, a1, n)
    return np.column_stack((cx + r * np.cos(t), cy + r * np.sin(t)))


def check(mesh: trimesh.Trimesh, name: str) -> None:
    if not mesh.is_watertight:
        raise RuntimeError(f"{name}: not watertight")
    if not mesh.is_winding_consistent:
        raise RuntimeError(f"{name}: inconsistent winding")
    if mesh.volume <= 0:
        raise RuntimeError(f"{name}: negative volume (inward normals)")
    if len(mesh.faces) > 2000:
        raise RuntimeError(f"{name}: too many faces ({len(mesh.faces)})")


# --------------------------------------------------------------------------------------------
# the meshes
# --------------------------------------------------------------------------------------------
def shoulder_fork() -> trimesh.Trimesh:
    """U-shaped clevis, shoulder_link frame (joint_1 axis = z, joint_2 axis at z=0.18 along y).

    Profile in the y-z plane, extruded along x in [-0.06, 0.06]:
    a base plate z in [-0.003, 0.04] (3 mm into the base_link cylinder) and two prongs
    |y| in [0.05, 0.075] up to z = 0.24; the 0.10 m wide slot holds the upper-arm hub.
    """
    p = [
        (-0.075, -0.003),
        (0.075, -0.003),
        (0.075, 0.24),
        (0.05, 0.24),
        (0.05, 0.04),
        (-0.05, 0.04),
        (-0.05, 0.24),
        (-0.075, 0.24),
    ]
    return extrude(p, -0.06, 0.06, "yzx")


def upper_arm_mm() -> trimesh.Trimesh:
    """Tapered upper arm in MILLIMETRES, upper_arm_link frame (joint_2 at 0, joint_3 at z=400).

    Profile in the x-z plane: hull of a R50 circle at the shoulder and a R45 circle at the
    elbow; extruded along y in [-51, 51] (1 mm into each shoulder prong).
    """
    lower = arc(0.0, 0.0, 50.0, np.pi, 2 * np.pi, 17)  # bottom half, left -> right
    upper = arc(0.0, 400.0, 45.0, 0.0, np.pi, 17)  # top half, right -> left
    p = np.vstack((lower, upper))
    return extrude(p, -51.0, 51.0, "xzy")


def wrist_1() -> trimesh.Trimesh:
    """Forearm-roll housing with a fork, wrist_1_link frame (joint_4 axis x, joint_5 at x=0.16).

    Profile in the x-y plane, extruded along z in [-0.04, 0.04]: a solid part
    x in [-0.002, 0.09] and two prongs |y| in [0.03, 0.045] out to x = 0.20.
    """
    p = [
        (-0.002, -0.045),
        (0.20, -0.045),
        (0.20, -0.03),
        (0.09, -0.03),
        (0.09, 0.03),
        (0.20, 0.03),
        (0.20, 0.045),
        (-0.002, 0.045),
    ]
    return extrude(p, -0.04, 0.04, "xyz")


def finger() -> trimesh.Trimesh:
    """Left finger, finger_left_link frame (slides along +y; the base top face is at z=0).

    Profile in the y-z plane (tapered towards the tip), extruded along x in [-0.01, 0.01].
    The inner (gripping) face is y = 0; the finger sits 2 mm into the gripper base.
    """
    p = [(0.0, -0.002), (0.014, -0.002), (0.014, 0.03), (0.008, 0.06), (0.0, 0.06)]
    return extrude(p, -0.01, 0.01, "yzx")


def base_visual() -> trimesh.Trimesh:
    """Lathe-turned base (visual only), base_link frame: foot flange R0.10 and body R0.08."""
    profile = np.array(
        [
            [0.0, 0.0],
            [0.10, 0.0],
            [0.10, 0.012],
            [0.085, 0.018],
            [0.08, 0.025],
            [0.08, 0.095],
            [0.075, 0.10],
            [0.0, 0.10],
        ]
    )
    return trimesh.creation.revolve(profile, sections=48)


def gripper_base_visual() -> trimesh.Trimesh:
    """Chamfered gripper housing (visual only), gripper_base frame (z = approach direction)."""
    c = 0.008
    p = [
        (-0.055, 0.0),
        (0.055, 0.0),
        (0.055, 0.05 - c),
        (0.055 - c, 0.05),
        (-0.055 + c, 0.05),
        (-0.055, 0.05 - c),
    ]
    return extrude(p, -0.025, 0.025, "yzx")


def main() -> int:
    (OUT / "collision").mkdir(parents=True, exist_ok=True)
    (OUT / "visual").mkdir(parents=True, exist_ok=True)
    jobs = [
        ("collision/shoulder_fork.stl", shoulder_fork(), True),
        ("collision/upper_arm_mm.stl", upper_arm_mm(), False),
        ("collision/wrist_1.stl", wrist_1(), True),
        ("collision/finger.stl", finger(), False),
        ("visual/base.obj", base_visual(), False),
        ("visual/gripper_base.stl", gripper_base_visual(), False),
    ]
    for rel, mesh, concave in jobs:
        check(mesh, rel)
        path = OUT / rel
        if path.suffix == ".stl":
            data = trimesh.exchange.stl.export_stl(mesh)  # binary, fixed zero header
            path.write_bytes(data)
        else:
            path.write_text(trimesh.exchange.obj.export_obj(mesh, include_normals=True, header=None))
        lo, hi = mesh.bounds
        line = (
            f"wrote {path.relative_to(HERE)}: {len(mesh.faces)} faces, {len(mesh.vertices)} vertices, "
            f"volume {mesh.volume:.6g}, bounds {np.round(lo, 4).tolist()} .. {np.round(hi, 4).tolist()}"
        )
        if concave:
            hull = mesh.convex_hull.volume
            line += f"\n    concave: hull volume {hull:.6g} / volume {mesh.volume:.6g} = {hull / mesh.volume:.3f}"
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
