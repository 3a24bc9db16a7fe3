"""Kinematic constraints of a request (``moveit_msgs/Constraints``), evaluated as MoveIt does.

:class:`PathConstraints` holds joint, position and orientation constraints configured like
``kinematic_constraints::KinematicConstraintSet`` (moveit_core/kinematic_constraints), and decides
them for batches of full configurations with one batched forward kinematics call:

* **JointConstraint**: ``position - tolerance_below <= q <= position + tolerance_above`` (2 eps
  slack); a continuous joint compares the wrapped difference. A non-continuous target out of the
  joint's bounds by more than its tolerance is moved onto the bound with an eps tolerance (MoveIt's
  "Assuming minimum bounds instead").
* **PositionConstraint**: the point ``target_point_offset`` (link frame) of ``link_name`` lies inside
  one of the ``constraint_region`` primitives (box, sphere, cylinder), each posed in
  ``header.frame_id`` (the planning frame, or a robot link: then the region moves with that link).
* **OrientationConstraint**: ``diff = (R_frame · R_desired)ᵀ · R_link``; with
  ``parameterization: 0`` (XYZ_EULER_ANGLES) the intrinsic X-Y-Z Euler angles of ``diff`` (MoveIt's
  ``calcEulerAngles``, singularities handled as MoveIt does), each folded into [0, π], i.e.
  tolerances about the axes of the desired (link) frame; with ``1`` (ROTATION_VECTOR) the
  rotation vector of ``diff`` expressed in ``header.frame_id``'s axes (``R_desired · v``).
  Each absolute value must be below its ``absolute_*_axis_tolerance`` (+ eps).

``weight`` only scales MoveIt's constraint distance, never whether a state satisfies: it is
read, checked and kept, nothing more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from setup_assist.errors import PlanningError
from setup_assist.model.pinchain import pinocchio_chain

EPS = float(np.finfo(float).eps)
#: Up to this many states, :meth:`PathConstraints.satisfied` uses pinocchio's per-state FK of the
#: constrained links instead of the batched numpy FK of every link.
SMALL_BATCH = 8


class UnsupportedRequest(PlanningError):
    """Part of a request MoveIt handles and the bundled runtime does not (not a defect of the package)."""


XYZ_EULER_ANGLES = 0
ROTATION_VECTOR = 1
#: shape_msgs/SolidPrimitive types
BOX, SPHERE, CYLINDER, CONE, PRISM = 1, 2, 3, 4, 5
_PRIMITIVE_NAMES = {BOX: "BOX", SPHERE: "SPHERE", CYLINDER: "CYLINDER", CONE: "CONE", PRISM: "PRISM"}


@dataclass(frozen=True)
class JointConstraint:
    """One configured joint constraint (``index`` into the model's active joints)."""

    joint: str
    index: int
    position: float
    tolerance_above: float
    tolerance_below: float
    continuous: bool = False
    weight: float = 1.0
    where: str = ""

    def error(self, Q: np.ndarray) -> np.ndarray:
        """``(n,)`` signed difference ``q - position`` (wrapped for a continuous joint)."""
        q = Q[:, self.index]
        if not self.continuous:
            return q - self.position
        d = _normalize_angle(q) - self.position
        return np.where(d > math.pi, 2 * math.pi - d, np.where(d < -math.pi, d + 2 * math.pi, d))

    def satisfied(self, Q: np.ndarray) -> np.ndarray:
        d = self.error(Q)
        return (d <= self.tolerance_above + 2 * EPS) & (d >= -self.tolerance_below - 2 * EPS)


@dataclass(frozen=True)
class Region:
    """One primitive of a position constraint's region, posed in the constraint's frame."""

    kind: int
    dims: tuple[float, ...]
    pose: np.ndarray  # (4, 4)

    def contains(self, P: np.ndarray) -> np.ndarray:
        """``P (n, 3)`` points in the region's frame's parent → ``(n,) bool``."""
        local = (P - self.pose[:3, 3]) @ self.pose[:3, :3]
        if self.kind == BOX:
            return np.all(np.abs(local) <= np.asarray(self.dims) / 2.0, axis=1)
        if self.kind == SPHERE:
            return np.einsum("ij,ij->i", local, local) <= self.dims[0] ** 2
        # cylinder: dims = (height, radius), axis z
        return (np.abs(local[:, 2]) <= self.dims[0] / 2.0) & (local[:, 0] ** 2 + local[:, 1] ** 2 <= self.dims[1] ** 2)

    def describe(self) -> str:
        c = ", ".join(f"{x:.4g}" for x in self.pose[:3, 3])
        return f"{_PRIMITIVE_NAMES[self.kind].lower()} {list(self.dims)} at ({c})"


@dataclass(frozen=True)
class PositionConstraint:
    link: str
    link_index: int
    offset: np.ndarray  # (3,) in the link frame
    regions: tuple[Region, ...]
    frame_index: int | None = None  # None: the planning frame; else a robot link (moves with the state)
    frame: str = ""
    weight: float = 1.0
    where: str = ""

    def points(self, T: np.ndarray) -> np.ndarray:
        """Constrained point of every state, in the constraint frame ``(n, 3)``."""
        Tl = T[:, self.link_index]
        P = Tl[:, :3, 3] + Tl[:, :3, :3] @ self.offset
        if self.frame_index is not None:
            F = T[:, self.frame_index]
            P = np.einsum("nji,nj->ni", F[:, :3, :3], P - F[:, :3, 3])
        return P

    def satisfied_fk(self, T: np.ndarray) -> np.ndarray:
        P = self.points(T)
        ok = np.zeros(len(P), dtype=bool)
        for r in self.regions:
            ok |= r.contains(P)
        return ok


@dataclass(frozen=True)
class OrientationConstraint:
    link: str
    link_index: int
    desired: np.ndarray  # (3, 3) in the header frame
    tolerance: tuple[float, float, float]
    parameterization: int = XYZ_EULER_ANGLES
    frame_index: int | None = None
    frame: str = ""
    weight: float = 1.0
    where: str = ""

    def errors_fk(self, T: np.ndarray) -> np.ndarray:
        """``(n, 3)`` absolute errors about x, y, z, as MoveIt's ``OrientationConstraint::decide``."""
        R = T[:, self.link_index, :3, :3]
        if self.frame_index is None:
            D = self.desired.T[None] @ R
        else:
            Rd = T[:, self.frame_index, :3, :3] @ self.desired
            D = np.transpose(Rd, (0, 2, 1)) @ R
        if self.parameterization == ROTATION_VECTOR:
            return np.abs(_rotvec(D) @ self.desired.T)
        e, regular = _euler_xyz(D)
        sing = ~regular & (_abs_angle(e[:, 0]) > self.tolerance[2] + EPS)
        e[sing, 2] = e[sing, 0]
        e[sing, 0] = 0.0
        return _abs_angle(e)

    def satisfied_fk(self, T: np.ndarray) -> np.ndarray:
        e = self.errors_fk(T)
        return np.all(e < np.asarray(self.tolerance) + EPS, axis=1)

    def errors_one(self, R: np.ndarray, R_frame: np.ndarray | None = None) -> tuple[float, float, float]:
        """:meth:`errors_fk` for one state from the link's (and a mobile frame's) rotation: the
        projection calls it per state, where numpy's per-call overhead dominates."""
        Rd = self.desired if R_frame is None else R_frame @ self.desired
        D = Rd.T @ R
        if self.parameterization == ROTATION_VECTOR:
            v = self.desired @ _rotvec(D[None])[0]
            return abs(float(v[0])), abs(float(v[1])), abs(float(v[2]))
        d = D.tolist()
        rsum = math.sqrt((d[0][0] ** 2 + d[0][1] ** 2 + d[1][2] ** 2 + d[2][2] ** 2) / 2)
        b = math.atan2(d[0][2], rsum)
        if rsum > 4 * EPS:
            a, c = math.atan2(-d[1][2], d[2][2]), math.atan2(-d[0][1], d[0][0])
        else:
            if d[0][2] > 0:
                a = math.atan2(d[1][0] + d[2][1], d[1][1] - d[2][0])
            else:
                a = math.atan2(d[2][1] - d[1][0], d[1][1] + d[2][0])
            c = 0.0
            if _abs_angle1(a) > self.tolerance[2] + EPS:
                a, c = 0.0, a
        return _abs_angle1(a), _abs_angle1(b), _abs_angle1(c)


@dataclass(frozen=True)
class PathConstraints:
    """A configured ``moveit_msgs/Constraints`` (all of its constraints must hold).

    Attributes:
        name: The message's ``name`` (Pilz CIRC reads ``interim`` / ``center`` from it).
        joint, position, orientation: The configured constraints.
        notes: What was adjusted while configuring, as MoveIt warns (a target moved onto a bound,
            a near-zero tolerance or weight, an unnormalized quaternion).
    """

    name: str = ""
    joint: tuple[JointConstraint, ...] = ()
    position: tuple[PositionConstraint, ...] = ()
    orientation: tuple[OrientationConstraint, ...] = ()
    notes: tuple[str, ...] = field(default=(), compare=False)
    _poses: object = field(default=None, compare=False, repr=False)

    @property
    def empty(self) -> bool:
        return not (self.joint or self.position or self.orientation)

    def __bool__(self) -> bool:
        return not self.empty

    def _fk(self, pm, Q: np.ndarray) -> np.ndarray | None:
        return pm.kin.forward(Q) if (self.position or self.orientation) else None

    def satisfied(self, pm, Q: np.ndarray) -> np.ndarray:
        """``Q (n, n_dof)`` full configurations → ``(n,) bool``: every constraint holds."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        ok = np.ones(len(Q), dtype=bool)
        for c in self.joint:
            ok &= c.satisfied(Q)
        if (self.position or self.orientation) and ok.any():
            idx = np.flatnonzero(ok)
            T = self._link_poses(pm).forward(Q[idx]) if len(idx) <= SMALL_BATCH else pm.kin.forward(Q[idx])
            sub = np.ones(len(idx), dtype=bool)
            for c in self.position:
                sub &= c.satisfied_fk(T)
            for c in self.orientation:
                sub &= c.satisfied_fk(T)
            ok[idx] = sub
        return ok

    def _link_poses(self, pm) -> LinkPoses:
        """Pinocchio FK of the constrained links (built once per model): planners check one state at a time."""
        lp = self._poses
        if lp is None or lp.pm is not pm:
            cs = (*self.position, *self.orientation)
            links = [c.link_index for c in cs] + [c.frame_index for c in cs if c.frame_index is not None]
            lp = LinkPoses(pm, links)
            object.__setattr__(self, "_poses", lp)
        return lp

    def explain(self, pm, q: np.ndarray) -> str | None:
        """Which constraints configuration ``q`` violates, with values (None if all hold)."""
        Q = np.atleast_2d(np.asarray(q, dtype=float))
        out = []
        for c in self.joint:
            if not bool(c.satisfied(Q)[0]):
                out.append(
                    f"joint constraint {c.where}: {c.joint} = {Q[0, c.index]:.6g}, allowed "
                    f"[{c.position - c.tolerance_below:.6g}, {c.position + c.tolerance_above:.6g}]"
                )
        T = self._fk(pm, Q)
        for c in self.position:
            if not bool(c.satisfied_fk(T)[0]):
                p = c.points(T)[0]
                frame = c.frame or "the planning frame"
                out.append(
                    f"position constraint {c.where}: link {c.link}'s point is at ({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}) in {frame}, "
                    f"outside {' and '.join(r.describe() for r in c.regions)}"
                )
        for c in self.orientation:
            if not bool(c.satisfied_fk(T)[0]):
                e = c.errors_fk(T)[0]
                kind = "rotation vector" if c.parameterization == ROTATION_VECTOR else "XYZ Euler"
                out.append(
                    f"orientation constraint {c.where}: link {c.link} is off by x={e[0]:.4g}, y={e[1]:.4g}, z={e[2]:.4g} rad "
                    f"({kind}), allowed {c.tolerance[0]:.4g}, {c.tolerance[1]:.4g}, {c.tolerance[2]:.4g}"
                )
        return "; ".join(out) or None

    def to_dict(self) -> dict:
        """Summary for JSON output."""
        return {
            "name": self.name,
            "joint_constraints": [c.joint for c in self.joint],
            "position_constraints": [c.link for c in self.position],
            "orientation_constraints": [c.link for c in self.orientation],
        }


class LinkPoses:
    """Poses of a few links for a few configurations, by pinocchio's C++ forward kinematics.

    The projection evaluates the constraints one configuration at a time (OMPL calls back per
    state), where the batched numpy FK costs its fixed overhead every call. The pinocchio model is
    built from our :class:`~setup_assist.model.types.RobotModel` as the collision checker's fast
    path builds it (one joint per single-DOF joint, fixed joints folded into placements), so it poses
    links as :class:`~setup_assist.model.Kinematics` does; without pinocchio, that FK is used.
    """

    def __init__(self, pm, links):
        self.pm = pm
        self.links = sorted(set(int(x) for x in links))
        self.n_links = len(pm.model.link_names)
        try:
            self._build()
        except Exception:  # noqa: BLE001 - pinocchio missing or the model unsupported: numpy FK
            self._pin = None

    def _build(self) -> None:
        import pinocchio as pin

        kin = self.pm.kin
        chain = pinocchio_chain(self.pm.model, kin)
        pmod, joint_of, in_joint = chain.model, chain.joint_of, chain.in_joint
        self._perm = chain.perm
        names = kin.link_names
        self._where = [(k, joint_of[names[k]], in_joint[names[k]]) for k in self.links]
        self._pin, self._pmod, self._pdata = pin, pmod, pmod.createData()

    def single(self, q: np.ndarray) -> dict[int, np.ndarray]:
        """``{link index: (4, 4)}`` of the requested links for one configuration."""
        if self._pin is None:
            T = self.pm.kin.forward(q[None])[0]
            return {k: T[k] for k in self.links}
        jv = self.pm.kin.joint_values(q[None])[0, self._perm]
        self._pin.forwardKinematics(self._pmod, self._pdata, jv)
        oMi = self._pdata.oMi
        return {k: oMi[jid].homogeneous @ off for k, jid, off in self._where}

    def forward(self, Q: np.ndarray) -> np.ndarray:
        """``(n, n_links, 4, 4)``; only the requested links are filled (unless pinocchio is absent)."""
        if self._pin is None:
            return self.pm.kin.forward(Q)
        jv = self.pm.kin.joint_values(Q)[:, self._perm]
        T = np.empty((len(Q), self.n_links, 4, 4))
        fk, pmod, data = self._pin.forwardKinematics, self._pmod, self._pdata
        for i in range(len(Q)):
            fk(pmod, data, jv[i])
            for k, jid, off in self._where:
                T[i, k] = data.oMi[jid].homogeneous @ off
        return T


# ---------------------------------------------------------------------------------------------
# configuring from a message (a dict as request_msg parses it; every field present)


def planning_frames(pm) -> set[str]:
    """Names of the planning frame: the root link, and the parent frames of fixed virtual joints."""
    out = {pm.model.root_link}
    for v in getattr(pm.srdf, "virtual_joints", ()):
        if getattr(v, "type", "fixed") == "fixed":
            out.add(v.parent_frame)
    return out


def resolve_frame(pm, frame_id: str, where: str) -> tuple[int | None, str]:
    f = frame_id.lstrip("/")
    if f in planning_frames(pm):
        return None, ""
    if pm.model.has_link(f):
        return pm.model.link_index(f), f
    raise PlanningError(
        f"{where}.header.frame_id: unknown frame '{frame_id}'; use the planning frame "
        f"({', '.join(sorted(planning_frames(pm)))}) or a robot link"
    )


def _link(pm, name: str, where: str) -> int:
    if not pm.model.has_link(name):
        raise PlanningError(f"{where}.link_name: the robot has no link '{name}'")
    return pm.model.link_index(name)


def pose_from_msg(p: dict) -> np.ndarray:
    """``geometry_msgs/Pose`` dict → ``(4, 4)`` (quaternion normalized)."""
    from setup_assist.runtime.scene import pose_matrix

    o, q = p["position"], p["orientation"]
    quat = np.array([q["x"], q["y"], q["z"], q["w"]], dtype=float)
    n = float(np.linalg.norm(quat))
    if n < 1e-9:
        # an orientation left out of the YAML is the message default (0, 0, 0, 0); tf2::fromMsg's
        # Eigen rotation of it is the identity (1 - 2(y^2 + z^2) = 1, off-diagonals 0), so MoveIt
        # reads it as no rotation: so do we
        quat, n = np.array([0.0, 0.0, 0.0, 1.0]), 1.0
    return pose_matrix([o["x"], o["y"], o["z"]], list(quat / n))


def configure_constraints(pm, msg: dict, where: str) -> PathConstraints:
    """A ``moveit_msgs/Constraints`` dict → :class:`PathConstraints`, configured as MoveIt does.

    Raises:
        PlanningError: a constraint MoveIt cannot configure (unknown joint or link, negative
            tolerance, empty region, unknown frame), or one the bundled runtime does not support
            (visibility constraints, cone/prism/mesh regions, multi-DOF joints), with its field path.
    """
    notes: list[str] = []
    if msg.get("visibility_constraints"):
        raise UnsupportedRequest(f"{where}.visibility_constraints: visibility constraints are not supported by the bundled runtime")
    names = pm.model.active_joint_names
    joints = []
    for i, jc in enumerate(msg.get("joint_constraints", [])):
        w = f"{where}.joint_constraints[{i}]"
        jn = jc["joint_name"]
        if jc["tolerance_above"] < 0 or jc["tolerance_below"] < 0:
            raise PlanningError(f"{w}: JointConstraint tolerance values must be positive (MoveIt refuses the constraint)")
        if jn not in names:
            raise PlanningError(f"{w}.joint_name: '{jn}' is not a single-DOF active joint of the robot; joints: {', '.join(names)}")
        k = names.index(jn)
        joint = pm.model.active_joints[k]
        pos, above, below = float(jc["position"]), float(jc["tolerance_above"]), float(jc["tolerance_below"])
        cont = joint.type == "continuous"
        if cont:
            pos = float(_normalize_angle(np.array([pos]))[0])
        else:
            lo, hi = pm.limits.position[k]
            if lo > pos + above:
                notes.append(f"{w}: joint {jn} is constrained to be below the minimum bounds; MoveIt assumes the minimum bound")
                pos, above = float(lo), EPS
            elif hi < pos - below:
                notes.append(f"{w}: joint {jn} is constrained to be above the maximum bounds; MoveIt assumes the maximum bound")
                pos, below = float(hi), EPS
        joints.append(JointConstraint(jn, k, pos, above, below, cont, _weight(jc["weight"], w, notes), w))
    positions = []
    for i, pc in enumerate(msg.get("position_constraints", [])):
        w = f"{where}.position_constraints[{i}]"
        li = _link(pm, pc["link_name"], w)
        if not pc["header"]["frame_id"]:
            raise PlanningError(f"{w}.header.frame_id: no frame specified for the position constraint on link '{pc['link_name']}' (MoveIt refuses it)")
        fi, fname = resolve_frame(pm, pc["header"]["frame_id"], w)
        cr = pc["constraint_region"]
        if cr.get("meshes"):
            raise UnsupportedRequest(f"{w}.constraint_region.meshes: mesh regions are not supported by the bundled runtime (use primitives)")
        regions = []
        for k, prim in enumerate(cr["primitives"]):
            pw = f"{w}.constraint_region.primitives[{k}]"
            if k >= len(cr["primitive_poses"]):
                notes.append(f"{pw}: no primitive pose for it; MoveIt skips it")
                continue
            regions.append(Region(prim["type"], _dims(prim, pw), pose_from_msg(cr["primitive_poses"][k])))
        if not regions:
            raise PlanningError(f"{w}.constraint_region: no primitive with a pose: MoveIt cannot configure the position constraint")
        o = pc["target_point_offset"]
        off = np.array([o["x"], o["y"], o["z"]], dtype=float)
        positions.append(PositionConstraint(pc["link_name"], li, off, tuple(regions), fi, fname, _weight(pc["weight"], w, notes), w))
    orients = []
    for i, oc in enumerate(msg.get("orientation_constraints", [])):
        w = f"{where}.orientation_constraints[{i}]"
        li = _link(pm, oc["link_name"], w)
        q = oc["orientation"]
        quat = np.array([q["x"], q["y"], q["z"], q["w"]], dtype=float)
        if abs(float(np.linalg.norm(quat)) - 1.0) > 1e-3:
            notes.append(f"{w}.orientation: quaternion of norm {np.linalg.norm(quat):.4g}: MoveIt assumes identity instead")
            quat = np.array([0.0, 0.0, 0.0, 1.0])
        from scipy.spatial.transform import Rotation

        Rd = Rotation.from_quat(quat / np.linalg.norm(quat)).as_matrix()
        fi, fname = resolve_frame(pm, oc["header"]["frame_id"], w) if oc["header"]["frame_id"] else (None, "")
        tol = tuple(abs(float(oc[f"absolute_{a}_axis_tolerance"])) for a in "xyz")
        for a, t in zip("xyz", tol):
            if t < EPS:
                notes.append(f"{w}.absolute_{a}_axis_tolerance: near-zero value (MoveIt warns; almost no state satisfies it)")
        par = oc["parameterization"]
        if par not in (XYZ_EULER_ANGLES, ROTATION_VECTOR):
            notes.append(f"{w}.parameterization: unknown value {par}; MoveIt uses XYZ_EULER_ANGLES (0)")
            par = XYZ_EULER_ANGLES
        orients.append(OrientationConstraint(oc["link_name"], li, Rd, tol, par, fi, fname, _weight(oc["weight"], w, notes), w))
    return PathConstraints(msg.get("name", ""), tuple(joints), tuple(positions), tuple(orients), tuple(notes))


def _weight(wt: float, where: str, notes: list[str]) -> float:
    if wt <= EPS:
        notes.append(f"{where}.weight: near zero; MoveIt sets it to 1.0")
        return 1.0
    return float(wt)


def _dims(prim: dict, where: str) -> tuple[float, ...]:
    t, d = prim["type"], tuple(float(x) for x in prim["dimensions"])
    need = {BOX: 3, SPHERE: 1, CYLINDER: 2}
    if t in (CONE, PRISM):
        raise UnsupportedRequest(f"{where}.type: {_PRIMITIVE_NAMES[t]} regions are not supported by the bundled runtime (use BOX 1, SPHERE 2 or CYLINDER 3)")
    if t not in need:
        raise PlanningError(f"{where}.type: {t} is not a shape_msgs/SolidPrimitive type (BOX 1, SPHERE 2, CYLINDER 3, CONE 4, PRISM 5)")
    if len(d) < need[t]:
        raise PlanningError(f"{where}.dimensions: a {_PRIMITIVE_NAMES[t]} needs {need[t]} dimensions, got {len(d)}")
    if any(x < 0 for x in d[: need[t]]):
        raise PlanningError(f"{where}.dimensions: negative dimension {list(d)}")
    return d[: need[t]]


# ---------------------------------------------------------------------------------------------
# rotation helpers (batched)


def _normalize_angle(a: np.ndarray) -> np.ndarray:
    v = np.fmod(a, 2 * math.pi)
    return np.where(v < -math.pi, v + 2 * math.pi, np.where(v > math.pi, v - 2 * math.pi, v))


def _abs_angle(a: np.ndarray) -> np.ndarray:
    """MoveIt's ``normalizeAbsoluteAngle``: |a| folded into [0, π]."""
    v = np.fmod(np.abs(a), 2 * math.pi)
    return np.minimum(2 * math.pi - v, v)


def _abs_angle1(a: float) -> float:
    v = math.fmod(abs(a), 2 * math.pi)
    return min(2 * math.pi - v, v)


def _euler_xyz(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """MoveIt's ``calcEulerAngles`` (intrinsic X-Y-Z) for ``(n, 3, 3)`` → angles ``(n, 3)``, regular ``(n,)``."""
    rsum = np.sqrt((R[:, 0, 0] ** 2 + R[:, 0, 1] ** 2 + R[:, 1, 2] ** 2 + R[:, 2, 2] ** 2) / 2)
    e = np.empty((len(R), 3))
    e[:, 1] = np.arctan2(R[:, 0, 2], rsum)
    regular = rsum > 4 * EPS
    e[:, 0] = np.arctan2(-R[:, 1, 2], R[:, 2, 2])
    e[:, 2] = np.arctan2(-R[:, 0, 1], R[:, 0, 0])
    if not regular.all():
        s = ~regular
        pos = R[:, 0, 2] > 0
        a_pos = np.arctan2(R[:, 1, 0] + R[:, 2, 1], R[:, 1, 1] - R[:, 2, 0])
        a_neg = np.arctan2(R[:, 2, 1] - R[:, 1, 0], R[:, 1, 1] + R[:, 2, 0])
        e[s, 0] = np.where(pos, a_pos, a_neg)[s]
        e[s, 2] = 0.0
    return e, regular


def _rotvec(R: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_rotvec()
