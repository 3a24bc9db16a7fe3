"""Expand xacro without ROS, with ``$(find pkg)`` resolved by our :class:`PackageMap`."""

from __future__ import annotations

import contextlib
import errno
import io
import logging
import os
import re
import xml.parsers.expat
from collections.abc import Iterator, Mapping
from pathlib import Path

from lxml import etree

from setup_assist.errors import PackageNotFoundError, XacroError
from setup_assist.model.packages import PackageMap

log = logging.getLogger(__name__)

XACRO_NS = "http://www.ros.org/wiki/xacro"
_SUBST_RE = re.compile(r"\$\{|\$\(")


def needs_xacro(path: Path, tree: etree._ElementTree) -> bool:
    """Whether a description must go through xacro.

    True for ``*.xacro`` files, or when an element is in the xacro namespace or an attribute
    or text uses ``${...}`` / ``$(...)`` (comments do not count: many URDFs mention xacro there).
    """
    if path.suffix == ".xacro":
        return True
    for el in tree.getroot().iter():
        if not isinstance(el.tag, str):
            continue  # comments, processing instructions
        if el.tag.startswith(f"{{{XACRO_NS}}}") or el.tag.startswith("xacro:"):
            return True
        if any(_SUBST_RE.search(v) for v in el.attrib.values()):
            return True
        if el.text and _SUBST_RE.search(el.text):
            return True
    return False


@contextlib.contextmanager
def _find_hook(packages: PackageMap, source: Path) -> Iterator[None]:
    from xacro import substitution_args

    def eval_find(pkg: str) -> str:
        return str(packages.require(pkg, path=str(source)))

    old_fn = substitution_args._eval_find
    old_dict = substitution_args._eval_dict.get("find")
    substitution_args._eval_find = eval_find
    substitution_args._eval_dict["find"] = eval_find
    try:
        yield
    finally:
        substitution_args._eval_find = old_fn
        substitution_args._eval_dict["find"] = old_dict


@contextlib.contextmanager
def _capped_open(opened: list[str] | None = None) -> Iterator[None]:
    """Make xacro read every file it opens (includes, ``xacro.load_yaml``) through
    :func:`~setup_assist.readers.read_capped`: size cap first, no FIFOs or devices, and YAML
    checked for alias bombs and depth before PyYAML sees it. ``opened`` collects the path of
    every file read, in reading order."""
    import xacro

    from setup_assist.errors import SetupAssistError
    from setup_assist.readers import check_yaml_limits, read_capped

    def capped_open(file, mode="r", *args, **kwargs):  # noqa: ANN001, ANN202 - open()'s signature
        if not isinstance(file, (str, os.PathLike)) or any(c in mode for c in "wax+"):
            return open(file, mode, *args, **kwargs)  # noqa: SIM115 - xacro closes it
        if not os.path.lexists(file):  # xacro's own message, and optional includes keep working
            raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), str(file))
        try:
            data = read_capped(file, what="xacro input", kind="xml", error=XacroError)
        except XacroError:
            raise
        except SetupAssistError as e:
            raise XacroError(e.message, path=e.path, line=e.line) from None
        text = data.decode("utf-8", errors="replace")
        if opened is not None and str(file) not in opened:
            opened.append(str(file))
        if str(file).endswith((".yaml", ".yml")):
            import yaml

            try:
                check_yaml_limits(text, file)
            except SetupAssistError as e:
                raise XacroError(e.message, path=e.path, line=e.line) from None
            except yaml.YAMLError:
                pass  # xacro reports syntax errors itself
        return io.BytesIO(data) if "b" in mode else io.StringIO(text)

    xacro.open = capped_open
    try:
        yield
    finally:
        del xacro.open


def _current_file(default: Path) -> str:
    import xacro

    stack = [f for f in (getattr(xacro, "filestack", None) or []) if f]
    return str(stack[-1]) if stack else str(default)


def expand_xacro(
    path: Path, args: Mapping[str, str], packages: PackageMap, *, opened: list[str] | None = None
) -> str:
    """Run xacro on ``path`` with ``args`` and return the URDF text.

    xacro keeps no source positions in its output; ``opened`` (when given) receives the path of
    every file xacro read (the top-level file, its includes, YAML files), so a caller can find
    where an element of the output was written (e.g. :mod:`setup_assist.runtime.ros2_control`).

    Raises:
        XacroError: undefined property, missing argument, bad include, ... with the file
            xacro was processing.
        PackageNotFoundError: a ``$(find pkg)`` names an unknown package.
    """
    import xacro
    from xacro import substitution_args

    stderr = io.StringIO()
    try:
        with (
            _find_hook(packages, path),
            _capped_open(opened),
            contextlib.redirect_stderr(stderr),
            contextlib.redirect_stdout(stderr),
        ):
            doc = xacro.process_file(str(path), mappings=dict(args))
            text = doc.toprettyxml(indent="  ")
    except (PackageNotFoundError, XacroError):
        raise
    except RecursionError as e:
        raise XacroError("xacro recursion too deep (a macro or include calls itself?)", path=path) from e
    except substitution_args.ArgException as e:
        raise XacroError(
            f"xacro argument '{e}' is not set and has no default; pass --xacro-arg {e}:=VALUE",
            path=_current_file(path),
        ) from e
    except xml.parsers.expat.ExpatError as e:
        raise XacroError(f"malformed XML while expanding xacro: {e}", path=_current_file(path), line=e.lineno) from e
    except xacro.XacroException as e:
        if isinstance(e.exc, PackageNotFoundError):
            raise e.exc from e
        if isinstance(e.exc, substitution_args.ArgException):
            raise XacroError(
                f"xacro argument '{e.exc}' is not set and has no default; pass --xacro-arg {e.exc}:=VALUE",
                path=_current_file(path),
            ) from e
        macros = [m.body.getAttribute("name") for m in (getattr(xacro, "macrostack", None) or []) if m.body]
        where = f" (in macro {' <- '.join(reversed(macros))})" if macros else ""
        raise XacroError(f"xacro error{where}: {e}", path=_current_file(path)) from e
    except (NameError, KeyError, TypeError, ValueError, SyntaxError, ZeroDivisionError, RuntimeError) as e:
        raise XacroError(f"xacro error: {type(e).__name__}: {e}", path=_current_file(path)) from e
    finally:
        import xacro as _x

        _x.filestack = []
        _x.macrostack = []
    for line in stderr.getvalue().splitlines():
        if line.strip():
            log.warning("xacro: %s", line.strip())
    return text
