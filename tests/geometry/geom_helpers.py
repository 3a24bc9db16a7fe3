"""Tiny meshes and robots built in the tests (L- and U-shapes, flat, open, mirrored ...)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def boxes_union(boxes: list[tuple[tuple[float, float, float], tuple[float, float, float]]]):
    """Watertight union of axis-aligned boxes ``[(lo, hi), ...]`` → ``(vertices, faces)``.

    Built on the grid of all box coordinates, two outward triangles per boundary cell face, in
    plain numpy: the fixture's triangulation must not depend on a mesh library's version (a new
    manifold3d triangulated the same union differently, which changed CoACD's cut of it).
    """
    lo = np.array([b[0] for b in boxes], dtype=np.float64)
    hi = np.array([b[1] for b in boxes], dtype=np.float64)
    axes = [np.unique(np.concatenate([lo[:, a], hi[:, a]])) for a in range(3)]
    mids = np.meshgrid(*[0.5 * (g[:-1] + g[1:]) for g in axes], indexing="ij")
    c = np.stack(mids, axis=-1)
    occ = np.zeros(c.shape[:3], dtype=bool)
    for bl, bh in zip(lo, hi):
        occ |= np.all((c > bl) & (c < bh), axis=-1)
    node_id = {}
    verts: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []

    def node(ijk):
        if ijk not in node_id:
            node_id[ijk] = len(verts)
            verts.append(tuple(float(axes[a][ijk[a]]) for a in range(3)))
        return node_id[ijk]

    for a in range(3):
        b, d = (a + 1) % 3, (a + 2) % 3
        pad = [(0, 0)] * 3
        pad[a] = (1, 1)
        o = np.pad(occ, pad)
        lower = np.take(o, range(0, o.shape[a] - 1), axis=a)
        upper = np.take(o, range(1, o.shape[a]), axis=a)
        for idx in np.argwhere(lower != upper):
            i, j, k = int(idx[a]), int(idx[b]), int(idx[d])
            corners = []
            for dj, dk in ((0, 0), (1, 0), (1, 1), (0, 1)):
                ijk = [0, 0, 0]
                ijk[a], ijk[b], ijk[d] = i, j + dj, k + dk
                corners.append(node(tuple(ijk)))
            if not lower[tuple(idx)]:  # solid above the plane: the outward normal is -axis
                corners = corners[::-1]
            faces += [(corners[0], corners[1], corners[2]), (corners[0], corners[2], corners[3])]
    return np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int64)


def l_shape():
    """An L: a 0.10 m bar along x and a 0.10 m bar along z, 0.03 m square sections."""
    return boxes_union([((0, 0, 0), (0.10, 0.03, 0.03)), ((0, 0, 0), (0.03, 0.03, 0.10))])


def u_shape():
    """A U: a 0.12 m base along x with two 0.08 m prongs along z."""
    return boxes_union(
        [((0, 0, 0), (0.12, 0.03, 0.03)), ((0, 0, 0), (0.03, 0.03, 0.08)), ((0.09, 0, 0), (0.12, 0.03, 0.08))]
    )


#: Volume of :func:`two_overlapping_boxes`: both boxes minus their 0.02 x 0.02 x 0.025 overlap.
TWO_BOXES_VOLUME = 0.1 * 0.03 * 0.03 + 0.02 * 0.02 * 0.095 - 0.02 * 0.02 * 0.025


def two_overlapping_boxes():
    """An L made of two separate closed boxes that overlap (a triangle soup, not a boolean union)."""
    a = boxes_union([((0, 0, 0), (0.10, 0.03, 0.03))])
    b = boxes_union([((0.005, 0.005, 0.005), (0.025, 0.025, 0.10))])
    return np.concatenate([a[0], b[0]]), np.concatenate([a[1], b[1] + len(a[0])])


def box(size=(0.05, 0.04, 0.03)):
    """A closed box centred at the origin."""
    return boxes_union([(tuple(-0.5 * s for s in size), tuple(0.5 * s for s in size))])


def flat_square():
    """Two triangles in the plane z = 0 (no volume)."""
    v = np.array([[0, 0, 0], [0.1, 0, 0], [0.1, 0.1, 0], [0, 0.1, 0]], dtype=float)
    f = np.array([[0, 1, 2], [0, 2, 3]])
    return v, f


def write_stl(path: Path, v: np.ndarray, f: np.ndarray) -> Path:
    """Binary STL via trimesh (no processing: faces kept as given)."""
    import trimesh

    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.Trimesh(v, f, process=False).export(path, file_type="stl")
    return path


def make_robot(
    tmp_path: Path, meshes: dict[str, tuple[tuple[np.ndarray, np.ndarray], str | None]], name="tiny"
) -> Path:
    """A URDF with a box base and one fixed link per mesh: ``{link: ((v, f), scale or None)}``.

    Each mesh link also gets a visual with the same (relative) mesh, and a sphere collision
    after the mesh, so primitives and element indices are exercised.
    """
    body = ['  <link name="base"><collision><geometry><box size="0.2 0.2 0.05"/></geometry></collision></link>']
    for i, (link, ((v, f), scale)) in enumerate(meshes.items()):
        rel = f"meshes/{link}.stl"
        write_stl(tmp_path / rel, v, f)
        sc = f' scale="{scale}"' if scale else ""
        body.append(
            f'  <link name="{link}">\n'
            f'    <visual><geometry><mesh filename="{rel}"{sc}/></geometry></visual>\n'
            f'    <collision name="{link}_body"><origin xyz="0.01 0.02 0.03" rpy="0 0 0.5"/>'
            f'<geometry><mesh filename="{rel}"{sc}/></geometry></collision>\n'
            f'    <collision><origin xyz="0 0 0.2"/><geometry><sphere radius="0.01"/></geometry></collision>\n'
            f"  </link>\n"
            f'  <joint name="j_{link}" type="fixed"><parent link="base"/><child link="{link}"/>'
            f'<origin xyz="{0.3 * (i + 1)} 0 0"/></joint>'
        )
    text = f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "\n".join(body) + "\n</robot>\n"
    p = tmp_path / f"{name}.urdf"
    p.write_text(text)
    return p
