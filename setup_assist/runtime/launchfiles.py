"""Read ``MoveItConfigsBuilder`` chains out of a package's launch files, statically.

Launch files are Python, and they are untrusted input: they are parsed with :mod:`ast` and never
imported or executed. What a chain such as::

    MoveItConfigsBuilder("panda", package_name="panda_moveit_config")
        .robot_description(file_path="config/panda.urdf.xacro", mappings={"hw": "mock"})
        .robot_description_semantic(file_path="config/panda.srdf")
        .trajectory_execution(file_path="config/gripper_moveit_controllers.yaml")
        .planning_pipelines(pipelines=["ompl"])

passes is recorded when it is a literal (strings, ``os.path.join`` / ``+`` / ``Path(...) /`` of
strings, dicts of strings, lists of strings); ``get_package_share_directory("pkg")`` reads as
``package://pkg``, which the caller resolves through its package map (``--package-path``, the
config package's siblings), never through ament. Anything else (``LaunchConfiguration(...)``, variables) cannot be
known without running the launch; it is listed in :attr:`BuilderCall.unresolved` and the
caller falls back to what MoveIt does when the value is absent (for a xacro mapping: the
``xacro:arg`` default).

The chain may also be split over statements (``b = MoveItConfigsBuilder(...)``,
``b.robot_description(...)``, ``b = b.joint_limits(...)``): calls on the same name in the same
file are joined.
"""

from __future__ import annotations

import ast
import logging
from dataclasses import dataclass, field
from pathlib import Path

from setup_assist.errors import SetupAssistError
from setup_assist.readers import read_text_capped

log = logging.getLogger(__name__)

#: Builder methods whose ``file_path`` names a package file, and the role that file plays.
FILE_METHODS = {
    "robot_description": "urdf",
    "robot_description_semantic": "srdf",
    "robot_description_kinematics": "kinematics",
    "joint_limits": "joint_limits",
    "trajectory_execution": "controllers",
    "pilz_cartesian_limits": "pilz_cartesian_limits",
    "sensors_3d": "sensors_3d",
    "moveit_cpp": "moveit_cpp",
}
_UNKNOWN = object()
#: ``get_package_share_directory("pkg")`` reads as ``package://pkg`` (resolved by the caller's package map).
PACKAGE_PREFIX = "package://"


@dataclass(frozen=True)
class BuilderCall:
    """One ``MoveItConfigsBuilder`` chain found in a launch file.

    Attributes:
        file: The launch file.
        line: Line of the ``MoveItConfigsBuilder(`` call.
        robot_name: First argument (``robot_name=``), None if not a literal.
        package_name: ``package_name=`` (None: MoveIt's default ``<robot_name>_moveit_config``).
        files: ``{role: (relative file_path, line)}`` from the ``file_path`` arguments.
        mappings: ``{role: {name: value}}`` of the literal ``mappings=`` entries (urdf, srdf).
        pipelines: ``planning_pipelines(pipelines=[...])`` when literal.
        unresolved: ``"role.what"`` descriptions of arguments that are not literals.
    """

    file: Path
    line: int
    robot_name: str | None
    package_name: str | None
    files: dict[str, tuple[str, int]] = field(default_factory=dict)
    mappings: dict[str, dict[str, str]] = field(default_factory=dict)
    pipelines: tuple[str, ...] | None = None
    unresolved: tuple[str, ...] = ()

    @property
    def effective_package(self) -> str | None:
        """The package the chain configures (``package_name`` or MoveIt's default)."""
        if self.package_name:
            return self.package_name
        return f"{self.robot_name}_moveit_config" if self.robot_name else None

    def where(self, role: str | None = None) -> str:
        """``launch/demo.launch.py:12`` for messages (the line of ``role``'s call if known)."""
        ln = self.files.get(role, (None, self.line))[1] if role else self.line
        return f"{self.file}:{ln}"


def _literal(node: ast.AST):
    """The value of a literal-ish expression, or ``_UNKNOWN``."""
    try:
        return ast.literal_eval(node)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        pass
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add):
        a, b = _literal(node.left), _literal(node.right)
        if isinstance(a, str) and isinstance(b, str):
            return a + b
        return _UNKNOWN
    if isinstance(node, ast.Call) and _dotted(node.func).split(".")[-1] == "get_package_share_directory" and len(node.args) == 1:
        name = _literal(node.args[0])  # resolved later through the package map, never by ament
        return f"{PACKAGE_PREFIX}{name}" if isinstance(name, str) and name and "/" not in name else _UNKNOWN
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):  # Path(...) / "config" / "x.yaml"
        a, b = _literal(node.left), _literal(node.right)
        if isinstance(a, str) and isinstance(b, str):
            import posixpath

            return posixpath.join(a, b)
        return _UNKNOWN
    if isinstance(node, ast.Call) and _dotted(node.func) in ("os.path.join", "join", "str") and not node.keywords:
        parts = [_literal(a) for a in node.args]
        if parts and all(isinstance(p, str) for p in parts):
            import posixpath

            return posixpath.join(*parts) if _dotted(node.func) != "str" else parts[0]
        return _UNKNOWN
    if isinstance(node, ast.Call) and _dotted(node.func) in ("Path", "pathlib.Path") and not node.keywords:
        parts = [_literal(a) for a in node.args]
        if parts and all(isinstance(p, str) for p in parts):
            import posixpath

            return posixpath.join(*parts)
    if isinstance(node, ast.Dict):
        out = {}
        for k, v in zip(node.keys, node.values, strict=True):
            kk = _literal(k) if k is not None else _UNKNOWN
            if not isinstance(kk, str):
                return _UNKNOWN
            out[kk] = _literal(v)
        return out
    return _UNKNOWN


def _dotted(node: ast.AST) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        inner = _dotted(node.value)
        return f"{inner}.{node.attr}" if inner else ""
    return ""


def _is_builder(call: ast.AST) -> bool:
    return isinstance(call, ast.Call) and _dotted(call.func).split(".")[-1] == "MoveItConfigsBuilder"


def _unroll(node: ast.AST) -> tuple[ast.AST, list[tuple[str, ast.Call]]]:
    """``X.a(..).b(..)`` → (X, [("a", call), ("b", call)])."""
    steps: list[tuple[str, ast.Call]] = []
    while isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
        steps.append((node.func.attr, node))
        node = node.func.value
    steps.reverse()
    return node, steps


def _arg(call: ast.Call, pos: int, name: str):
    """(present, node) of argument ``name`` (or positional ``pos``)."""
    for kw in call.keywords:
        if kw.arg == name:
            return True, kw.value
    if pos < len(call.args) and not any(isinstance(a, ast.Starred) for a in call.args[: pos + 1]):
        return True, call.args[pos]
    return False, None


class _Chain:
    def __init__(self, file: Path, call: ast.Call):
        self.file = file
        self.line = call.lineno
        self.unresolved: list[str] = []
        ok, n = _arg(call, 0, "robot_name")
        self.robot_name = self._str(n, "robot_name") if ok else None
        ok, n = _arg(call, 2, "package_name")
        self.package_name = self._str(n, "package_name") if ok else None
        self.files: dict[str, tuple[str, int]] = {}
        self.mappings: dict[str, dict[str, str]] = {}
        self.pipelines: tuple[str, ...] | None = None

    def _str(self, node, what: str) -> str | None:
        v = _literal(node)
        if isinstance(v, str):
            return v
        if v is not None:
            self.unresolved.append(what)
        return None

    def apply(self, method: str, call: ast.Call) -> None:
        role = FILE_METHODS.get(method)
        if role is not None:
            ok, n = _arg(call, 0, "file_path")
            if ok:
                v = self._str(n, f"{method}.file_path")
                if v is not None:
                    self.files[role] = (v, call.func.end_lineno or call.lineno)
            if role in ("urdf", "srdf"):
                ok, n = _arg(call, 1, "mappings")
                if ok:
                    v = _literal(n)
                    if isinstance(v, dict):
                        good = {k: x for k, x in v.items() if isinstance(x, str)}
                        self.unresolved += [f"{method}.mappings[{k!r}]" for k, x in v.items() if not isinstance(x, str)]
                        self.mappings[role] = good
                    elif v is not None:
                        self.unresolved.append(f"{method}.mappings")
        elif method == "planning_pipelines":
            ok, n = _arg(call, 1, "pipelines")
            if ok:
                v = _literal(n)
                if isinstance(v, (list, tuple)) and all(isinstance(x, str) for x in v):
                    self.pipelines = tuple(v)
                elif v is not None:
                    self.unresolved.append("planning_pipelines.pipelines")

    def freeze(self) -> BuilderCall:
        return BuilderCall(
            file=self.file,
            line=self.line,
            robot_name=self.robot_name,
            package_name=self.package_name,
            files=dict(self.files),
            mappings={k: dict(v) for k, v in self.mappings.items()},
            pipelines=self.pipelines,
            unresolved=tuple(self.unresolved),
        )


def read_launch_file(path: Path, text: str | None = None) -> tuple[list[BuilderCall], str | None]:
    """Every ``MoveItConfigsBuilder`` chain in one launch file, and an error text if it does not parse."""
    try:
        src = read_text_capped(path, what="launch file", kind="text") if text is None else text
        tree = ast.parse(src, filename=str(path))
    except SetupAssistError as e:  # too large, a FIFO or device, unreadable
        return [], e.message
    except (OSError, SyntaxError, ValueError, RecursionError, MemoryError) as e:
        line = getattr(e, "lineno", None)
        return [], f"cannot parse as Python ({type(e).__name__}: {getattr(e, 'msg', e)}{f', line {line}' if line else ''})"
    chains: dict[int, _Chain] = {}
    by_name: dict[str, _Chain] = {}
    inner: set[int] = set()  # ids of calls that are part of a longer chain

    def chain_for(root: ast.AST) -> _Chain | None:
        if _is_builder(root):
            c = chains.get(id(root))
            if c is None:
                c = chains[id(root)] = _Chain(path, root)  # type: ignore[arg-type]
            return c
        if isinstance(root, ast.Name):
            return by_name.get(root.id)
        return None

    # statements in source order so that `b = MoveItConfigsBuilder(..)` precedes `b.x(..)`
    for node in sorted(
        (n for n in ast.walk(tree) if isinstance(n, ast.Call)), key=lambda n: (n.lineno, n.col_offset)
    ):
        if id(node) in inner:
            continue
        root, steps = _unroll(node)
        for _, c in steps:
            inner.add(id(c))
        c = chain_for(root)
        if c is None:
            continue
        inner.add(id(root))
        for method, call in steps:
            c.apply(method, call)
    # names bound to a chain: `b = MoveItConfigsBuilder(...)...`; `b = b.x(...)` keeps the binding
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            root, _ = _unroll(node.value)
            c = chain_for(root)
            if c is not None:
                by_name[node.targets[0].id] = c
    if by_name:  # second pass: calls on bound names (order of statements within a file)
        seen = set()
        for node in sorted(
            (n for n in ast.walk(tree) if isinstance(n, ast.Call)), key=lambda n: (n.lineno, n.col_offset)
        ):
            root, steps = _unroll(node)
            if isinstance(root, ast.Name) and root.id in by_name and id(node) not in seen:
                for _, c in steps:
                    seen.add(id(c))
                for method, call in steps:
                    by_name[root.id].apply(method, call)
    return [c.freeze() for c in sorted(chains.values(), key=lambda c: c.line)], None


#: Launch files MoveIt's own packages start from, most authoritative first.
_PREFERRED = ("demo.launch.py", "move_group.launch.py", "moveit.launch.py")


def read_launch_dir(root: Path) -> tuple[list[BuilderCall], list[tuple[Path, str]]]:
    """Chains of every ``launch/*.py`` of a package (preferred files first) and files that did not parse."""
    launch = root / "launch"
    if not launch.is_dir():
        return [], []
    files = sorted(p for p in launch.glob("*.py") if p.is_file())
    files.sort(key=lambda p: (_PREFERRED.index(p.name) if p.name in _PREFERRED else len(_PREFERRED), p.name))
    out: list[BuilderCall] = []
    bad: list[tuple[Path, str]] = []
    for f in files:
        try:
            if f.stat().st_size > 2_000_000:
                bad.append((f, "larger than 2 MB; not read"))
                continue
        except OSError as e:
            bad.append((f, f"cannot read: {e}"))
            continue
        calls, err = read_launch_file(f)
        if err:
            bad.append((f, err))
        out += calls
    return out, bad
