"""Batch forward kinematics in numpy.

``q`` has shape ``(n_samples, n_dof)`` with columns in :attr:`RobotModel.active_joint_names`
order; link poses come out as ``(n_samples, n_links, 4, 4)`` in :attr:`RobotModel.link_names`
order, expressed in the root link's frame. There is a Python loop over joints (tens), never
over samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from setup_assist.model.types import RobotModel, frozen_array

_REVOLUTE, _PRISMATIC, _FIXED = 0, 1, 2


@dataclass(frozen=True)
class Kinematics:
    """Precomputed kinematic tree of a :class:`RobotModel`.

    Attributes:
        link_names: Output order of :meth:`forward`.
        joint_names: Single-DOF joints (active and mimic), the columns of :meth:`joint_values`.
        n_dof: Number of active joints (columns of ``q``).
    """

    link_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    n_dof: int
    _root: int
    _steps: tuple[tuple[int, int, int, int], ...]  # (parent link, child link, motion kind, joint value column)
    _origins: np.ndarray  # (n_steps, 4, 4)
    _axes: np.ndarray  # (n_steps, 3)
    _jv_source: np.ndarray  # (n_joint_values,) active column each single-DOF joint follows
    _jv_mult: np.ndarray  # (n_joint_values,)
    _jv_off: np.ndarray  # (n_joint_values,)

    @classmethod
    def from_model(cls, model: RobotModel) -> Kinematics:
        """Build the tree once; reuse it for every batch."""
        active = model.active_joint_names
        single = [j for j in model.joints if j.is_single_dof]
        jv_names = tuple(j.name for j in single)
        by_name = {j.name: j for j in model.joints}
        src, mult, off = [], [], []
        for j in single:
            m, o, cur = 1.0, 0.0, j
            while cur.mimic is not None:  # value = m * master + o, resolved down to an active joint
                m, o = m * cur.mimic.multiplier, o + m * cur.mimic.offset
                cur = by_name[cur.mimic.joint]
            src.append(active.index(cur.name))
            mult.append(m)
            off.append(o)
        link_idx = {n: i for i, n in enumerate(model.link_names)}
        children: dict[str, list] = {}
        for j in model.joints:
            children.setdefault(j.parent, []).append(j)
        steps, origins, axes = [], [], []
        stack = [model.root_link]
        while stack:  # depth-first: every parent before its children
            ln = stack.pop()
            for j in reversed(children.get(ln, [])):
                if j.type in ("revolute", "continuous"):
                    kind = _REVOLUTE
                elif j.type == "prismatic":
                    kind = _PRISMATIC
                else:
                    kind = _FIXED  # fixed; floating/planar held at identity (model.multidof expands moved ones)
                col = jv_names.index(j.name) if j.is_single_dof else -1
                steps.append((link_idx[j.parent], link_idx[j.child], kind, col))
                origins.append(j.origin)
                axes.append(j.axis)
                stack.append(j.child)
        return cls(
            link_names=model.link_names,
            joint_names=jv_names,
            n_dof=len(active),
            _root=link_idx[model.root_link],
            _steps=tuple(steps),
            _origins=frozen_array(np.array(origins).reshape(-1, 4, 4)),
            _axes=frozen_array(np.array(axes).reshape(-1, 3)),
            _jv_source=frozen_array(src, np.int64),
            _jv_mult=frozen_array(mult),
            _jv_off=frozen_array(off),
        )

    def joint_values(self, q: np.ndarray) -> np.ndarray:
        """``(n, n_dof)`` active values → ``(n, n_single_dof)`` values with mimic joints derived."""
        q = np.asarray(q, dtype=np.float64)
        return q[:, self._jv_source] * self._jv_mult + self._jv_off

    def forward(self, q: np.ndarray) -> np.ndarray:
        """Link poses for a batch of configurations.

        Args:
            q: ``(n, n_dof) float`` joint values [rad] / [m]; a ``(n_dof,)`` vector is accepted.

        Returns:
            ``(n, n_links, 4, 4) float`` poses of every link in the root frame
            (``(n_links, 4, 4)`` for a vector input).
        """
        q = np.asarray(q, dtype=np.float64)
        single = q.ndim == 1
        if single:
            q = q[None, :]
        if q.ndim != 2 or q.shape[1] != self.n_dof:
            raise ValueError(f"q must have shape (n, {self.n_dof}), got {q.shape}")
        n = q.shape[0]
        jv = self.joint_values(q)
        out = np.empty((n, len(self.link_names), 4, 4))
        out[:, self._root] = np.eye(4)
        local = np.empty((n, 4, 4))
        local[:, 3] = (0.0, 0.0, 0.0, 1.0)
        for k, (parent, child, kind, col) in enumerate(self._steps):
            o = self._origins[k]
            if kind == _FIXED:
                np.matmul(out[:, parent], o, out=out[:, child])
                continue
            a = self._axes[k]
            v = jv[:, col]
            if kind == _REVOLUTE:
                c, s = np.cos(v), np.sin(v)
                # Rodrigues: R = c I + s [a]x + (1 - c) a a^T, then origin @ R
                K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
                oR = o[:3, :3]
                local[:, :3, :3] = (
                    c[:, None, None] * oR + s[:, None, None] * (oR @ K) + (1.0 - c)[:, None, None] * (oR @ np.outer(a, a))
                )
                local[:, :3, 3] = o[:3, 3]
            else:  # prismatic: origin @ Trans(a * v)
                local[:, :3, :3] = o[:3, :3]
                local[:, :3, 3] = o[:3, 3] + v[:, None] * (o[:3, :3] @ a)
            np.matmul(out[:, parent], local, out=out[:, child])
        return out[0] if single else out
