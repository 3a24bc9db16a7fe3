"""Read the JSON reports the other stages write into typed records for the HTML report.

The report is decoupled from the stages that compute things: it reads their JSON files (or the
same dicts in memory) and nothing else. The formats, as written by the commands:

* ``setup-assist collisions --json``: ``{"samples", "seed", "geometry", "backend", "elapsed_s",
  "pairs": [{"link1", "link2", "reason", "collisions", "samples", "p_upper_95", "witness"}]}``
  (``reason`` null when the pair stays enabled; ``witness`` ``{joint: value}`` or null).
* ``setup-assist audit --json``: a list of entries, or an object with the entries under
  ``entries`` (or ``pairs``/``results``); each entry has ``link1``, ``link2``, ``reason``,
  ``verdict``, ``witness``, ``min_distance``, ``samples``, ``p_upper_95``.
* ``setup-assist decompose --json``: per collision element ``link``, pieces, and the
  fidelity volumes (``hull_volume``, ``union_volume``, ``original_volume``), at the top level of
  the element or under ``fidelity``.

Readers accept unknown extra keys (shown where useful) and reject malformed files with a
:class:`ReportInputError` naming the file.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from setup_assist.errors import Diagnostic, SetupAssistError

#: A witness: ``(joint name, value)`` pairs in the order the file gives them.
Witness = tuple[tuple[str, float], ...]


class ReportInputError(SetupAssistError):
    """An input file of the report is missing, is not JSON, or does not have the expected shape."""

    exit_code = 2


@dataclass(frozen=True, slots=True)
class AcmPair:
    """One pair of the collision-matrix JSON."""

    link1: str
    link2: str
    reason: str | None
    collisions: int | None = None
    samples: int | None = None
    p_upper_95: float | None = None
    min_distance: float | None = None
    witness: Witness | None = None


@dataclass(frozen=True, slots=True)
class AcmRun:
    """The collision-matrix JSON of ``setup-assist collisions``.

    Attributes:
        extra: Other scalar top-level keys (e.g. ``min_collision_fraction``, ``jobs``), sorted.
    """

    pairs: tuple[AcmPair, ...]
    samples: int | None = None
    seed: int | None = None
    geometry: str | None = None
    backend: str | None = None
    elapsed_s: float | None = None
    robot: str | None = None
    extra: tuple[tuple[str, str], ...] = ()
    diagnostics: tuple[Diagnostic, ...] = ()


@dataclass(frozen=True, slots=True)
class AuditEntry:
    """One entry of the audit JSON.

    Attributes:
        verdict: Normalised to lower case with ``_`` (``unsafe``, ``near_miss``, ``confirmed``,
            or a stale-entry verdict as the audit names it).
        witness: A colliding configuration (unsafe entries).
        closest: The closest collision-free configuration found (near misses).
        message: The audit's one-sentence explanation.
        line: Line of the entry in the audited SRDF.
        details: Other keys of the entry (contact, how it was found), as text, sorted.
    """

    link1: str
    link2: str
    reason: str | None
    verdict: str
    witness: Witness | None = None
    min_distance: float | None = None
    samples: int | None = None
    p_upper_95: float | None = None
    closest: Witness | None = None
    message: str | None = None
    line: int | None = None
    details: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True, slots=True)
class AuditRun:
    """The audit JSON of ``setup-assist audit``."""

    entries: tuple[AuditEntry, ...]
    samples: int | None = None
    seed: int | None = None
    geometry: str | None = None
    elapsed_s: float | None = None
    robot: str | None = None
    extra: tuple[tuple[str, str], ...] = ()
    diagnostics: tuple[Diagnostic, ...] = ()


@dataclass(frozen=True, slots=True)
class DecompositionElement:
    """One collision element of the decomposition report.

    Attributes:
        pieces: Number of convex pieces.
        hull_volume: Volume of the element's single convex hull [m³].
        union_volume: Volume of the union of its pieces [m³].
        original_volume: Volume of the mesh itself [m³] when watertight.
        method: How it was approximated (``coacd``, ``convex``, ``hull``), if given.
        fallback: Why it fell back to the hull, if it did.
    """

    link: str
    label: str
    pieces: int
    hull_volume: float | None = None
    union_volume: float | None = None
    original_volume: float | None = None
    method: str | None = None
    fallback: str | None = None


@dataclass(frozen=True, slots=True)
class DecompositionRun:
    """The decomposition JSON of ``setup-assist decompose``."""

    elements: tuple[DecompositionElement, ...]
    extra: tuple[tuple[str, str], ...] = ()
    diagnostics: tuple[Diagnostic, ...] = ()


# ------------------------------------------------------------------ helpers


def load_json_file(path: str | Path) -> Any:
    """Parse a JSON file, raising :class:`ReportInputError` with the path and line on failure."""
    from setup_assist.readers import read_json_file

    if not Path(path).exists():
        raise ReportInputError("file not found", path=path)
    return read_json_file(path, what="JSON file", error=ReportInputError, named=True)


def as_plain(obj: Any) -> Any:
    """``obj.to_json()`` / ``obj.to_dict()`` for result objects of other stages, else ``obj`` itself."""
    for name in ("to_json", "to_dict"):
        f = getattr(obj, name, None)
        if callable(f):
            return f()
    return obj


def _num(v: Any, what: str, path: str | None, *, integer: bool = False) -> Any:
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ReportInputError(f"{what}: expected a number, got {v!r}", path=path)
    if integer:
        if isinstance(v, float) and not v.is_integer():
            raise ReportInputError(f"{what}: expected an integer, got {v!r}", path=path)
        return int(v)
    f = float(v)
    return f if math.isfinite(f) else None


def _str(v: Any, what: str, path: str | None, *, required: bool = False) -> str | None:
    if v is None:
        if required:
            raise ReportInputError(f"{what} is missing", path=path)
        return None
    if not isinstance(v, str):
        raise ReportInputError(f"{what}: expected a string, got {v!r}", path=path)
    return v


def _witness(v: Any, what: str, path: str | None) -> Witness | None:
    if v is None:
        return None
    if not isinstance(v, Mapping):
        raise ReportInputError(f"{what}: expected an object {{joint: value}}, got {type(v).__name__}", path=path)
    out = []
    for k, x in v.items():
        if isinstance(x, list | tuple) and len(x) == 1:
            x = x[0]
        out.append((str(k), _num(x, f"{what}[{k!r}]", path)))
    return tuple(out)


def _text(v: Any) -> str:
    if isinstance(v, float):
        return format_float(v)
    if isinstance(v, str):
        return v
    return json.dumps(v, sort_keys=True)


def format_float(v: float | None, digits: int = 4) -> str:
    """Deterministic short text for a float (``—`` for None)."""
    if v is None:
        return "\u2014"
    if v == 0:
        return "0"
    return f"{v:.{digits}g}"


def _extra(d: Mapping, known: set[str]) -> tuple[tuple[str, str], ...]:
    return tuple(sorted((str(k), _text(v)) for k, v in d.items() if k not in known and not isinstance(v, list | dict)))


def _diagnostics(v: Any, path: str | None) -> tuple[Diagnostic, ...]:
    if not isinstance(v, list):
        return ()
    out = []
    for d in v:
        if isinstance(d, Mapping) and "message" in d:
            sev = d.get("severity", "warning")
            out.append(
                Diagnostic(
                    severity=sev if sev in ("error", "warning", "info") else "warning",
                    code=str(d.get("code", "")),
                    message=str(d["message"]),
                    path=d.get("path"),
                    line=d.get("line") if isinstance(d.get("line"), int) else None,
                )
            )
    return tuple(out)


def _entries(obj: Any, keys: Sequence[str], what: str, path: str | None) -> tuple[list, Mapping]:
    if isinstance(obj, list):
        return obj, {}
    if isinstance(obj, Mapping):
        for k in keys:
            if isinstance(obj.get(k), list):
                return obj[k], obj
        raise ReportInputError(f"{what}: no list under any of {', '.join(repr(k) for k in keys)}", path=path)
    raise ReportInputError(f"{what}: expected a JSON object or list, got {type(obj).__name__}", path=path)


def _pair_names(e: Any, i: int, what: str, path: str | None) -> tuple[str, str]:
    if not isinstance(e, Mapping):
        raise ReportInputError(f"{what}[{i}]: expected an object, got {type(e).__name__}", path=path)
    a = _str(e.get("link1"), f"{what}[{i}].link1", path, required=True)
    b = _str(e.get("link2"), f"{what}[{i}].link2", path, required=True)
    return a, b  # type: ignore[return-value]


# ------------------------------------------------------------------ parsers


def parse_acm(obj: Any, path: str | Path | None = None) -> AcmRun:
    """Read the collision-matrix JSON (already parsed) into an :class:`AcmRun`."""
    p = str(path) if path is not None else None
    obj = as_plain(obj)
    items, top = _entries(obj, ("pairs",), "collision matrix", p)
    pairs = []
    for i, e in enumerate(items):
        a, b = _pair_names(e, i, "pairs", p)
        w = f"pairs[{i}]"
        pairs.append(
            AcmPair(
                link1=a,
                link2=b,
                reason=_str(e.get("reason"), f"{w}.reason", p) or None,
                collisions=_num(e.get("collisions"), f"{w}.collisions", p, integer=True),
                samples=_num(e.get("samples"), f"{w}.samples", p, integer=True),
                p_upper_95=_num(e.get("p_upper_95"), f"{w}.p_upper_95", p),
                min_distance=_num(e.get("min_distance"), f"{w}.min_distance", p),
                witness=_witness(e.get("witness"), f"{w}.witness", p),
            )
        )
    known = {"pairs", "samples", "seed", "geometry", "backend", "elapsed_s", "diagnostics", "robot"}
    return AcmRun(
        robot=_str(top.get("robot"), "robot", p),
        pairs=tuple(pairs),
        samples=_num(top.get("samples"), "samples", p, integer=True),
        seed=_num(top.get("seed"), "seed", p, integer=True),
        geometry=_text(top["geometry"]) if top.get("geometry") is not None else None,
        backend=_text(top["backend"]) if top.get("backend") is not None else None,
        elapsed_s=_num(top.get("elapsed_s"), "elapsed_s", p),
        extra=_extra(top, known),
        diagnostics=_diagnostics(top.get("diagnostics"), p),
    )


def normalize_verdict(v: str) -> str:
    """``Near-Miss`` → ``near_miss``."""
    return re.sub(r"[\s-]+", "_", v.strip().lower())


def parse_audit(obj: Any, path: str | Path | None = None) -> AuditRun:
    """Read the audit JSON (already parsed) into an :class:`AuditRun`."""
    p = str(path) if path is not None else None
    if not isinstance(obj, Mapping | list) and hasattr(obj, "entries") and hasattr(obj, "options"):
        from setup_assist.audit import report_to_dict  # an AuditReport: its JSON form

        obj = report_to_dict(obj)
    obj = as_plain(obj)
    items, top = _entries(obj, ("entries", "pairs", "results"), "audit", p)
    known_e = {
        "link1",
        "link2",
        "reason",
        "verdict",
        "witness",
        "min_distance",
        "samples",
        "p_upper_95",
        "closest",
        "message",
        "line",
        "contact",
    }
    entries = []
    for i, e in enumerate(items):
        a, b = _pair_names(e, i, "entries", p)
        w = f"entries[{i}]"
        verdict = _str(e.get("verdict"), f"{w}.verdict", p, required=True)
        entries.append(
            AuditEntry(
                link1=a,
                link2=b,
                reason=_str(e.get("reason"), f"{w}.reason", p),
                verdict=normalize_verdict(verdict or ""),
                witness=_witness(e.get("witness"), f"{w}.witness", p),
                min_distance=_num(e.get("min_distance"), f"{w}.min_distance", p),
                samples=_num(e.get("samples"), f"{w}.samples", p, integer=True),
                p_upper_95=_num(e.get("p_upper_95"), f"{w}.p_upper_95", p),
                closest=_witness(e.get("closest"), f"{w}.closest", p),
                message=_str(e.get("message"), f"{w}.message", p),
                line=_num(e.get("line"), f"{w}.line", p, integer=True),
                details=_contact(e.get("contact"))
                + tuple(
                    sorted((str(k), _text(v)) for k, v in e.items() if k not in known_e and v not in (None, False))
                ),
            )
        )
    known = {
        "entries",
        "pairs",
        "results",
        "samples",
        "seed",
        "geometry",
        "elapsed_s",
        "diagnostics",
        "robot",
        "unsafe",
        "srdf",  # the audited file's path: listed under Inputs instead
        "srdf_robot",
    }
    elapsed = top.get("elapsed_s")
    if elapsed is None and isinstance(top.get("timing"), Mapping):
        elapsed = top["timing"].get("total")
    return AuditRun(
        robot=_str(top.get("robot"), "robot", p),
        entries=tuple(entries),
        samples=_num(top.get("samples"), "samples", p, integer=True),
        seed=_num(top.get("seed"), "seed", p, integer=True),
        geometry=_text(top["geometry"]) if top.get("geometry") is not None else None,
        elapsed_s=_num(elapsed, "elapsed_s", p),
        extra=_extra(top, known),
        diagnostics=_diagnostics(top.get("diagnostics"), p),
    )


def _contact(c: Any) -> tuple[tuple[str, str], ...]:
    """The audit's ``contact`` object as one readable detail."""
    if not isinstance(c, Mapping):
        return ()
    depth, geo, dgeo = c.get("depth"), c.get("geometry"), c.get("depth_geometry")
    text = f"{c.get('element1', '?')} \u00d7 {c.get('element2', '?')}"
    if geo:
        text += f" on {geo}"
    if isinstance(depth, int | float):
        text += f", depth {depth * 1000:.2f} mm"
        if dgeo and dgeo != geo:
            text += f" (measured on {dgeo})"
    return (("contact", text),)


_LABEL = re.compile(r"^(?P<link>.+)\[(?P<index>\d+)\](:\w+)?$")


def parse_decomposition(obj: Any, path: str | Path | None = None) -> DecompositionRun:
    """Read the decomposition JSON (already parsed) into a :class:`DecompositionRun`."""
    p = str(path) if path is not None else None
    obj = as_plain(obj)
    items, top = _entries(obj, ("elements", "meshes", "results"), "decomposition", p)
    out = []
    for i, e in enumerate(items):
        w = f"elements[{i}]"
        if not isinstance(e, Mapping):
            raise ReportInputError(f"{w}: expected an object, got {type(e).__name__}", path=p)
        label = _str(e.get("label") or e.get("element"), f"{w}.label", p)
        link = _str(e.get("link"), f"{w}.link", p)
        if label is None and link is not None and isinstance(e.get("index"), int):
            label = f"{link}[{e['index']}]:mesh"
        if link is None and label is not None and (m := _LABEL.match(label)):
            link = m.group("link")
        if link is None:
            raise ReportInputError(f"{w}: no 'link' (or 'label' like 'link[0]:mesh')", path=p)
        fid = e.get("fidelity") if isinstance(e.get("fidelity"), Mapping) else e
        pieces = e.get("pieces", e.get("n_pieces"))
        if isinstance(pieces, list):
            pieces = len(pieces)
        fb = e.get("fallback", e.get("fallback_reason"))
        out.append(
            DecompositionElement(
                link=link,
                label=label or f"{link}[?]",
                pieces=_num(pieces if pieces is not None else 1, f"{w}.pieces", p, integer=True),
                hull_volume=_num(fid.get("hull_volume"), f"{w}.hull_volume", p),
                union_volume=_num(fid.get("union_volume"), f"{w}.union_volume", p),
                original_volume=_num(fid.get("original_volume"), f"{w}.original_volume", p),
                method=_text(e["method"]) if e.get("method") is not None else None,
                fallback=_text(fb) if fb not in (None, False, "") else None,
            )
        )
    return DecompositionRun(
        elements=tuple(out),
        extra=_extra(top, {"elements", "meshes", "results", "diagnostics"}),
        diagnostics=_diagnostics(top.get("diagnostics"), p),
    )


def find_package_srdf(package_dir: str | Path, robot_name: str) -> Path:
    """The SRDF of a MoveIt config package: ``config/<robot>.srdf``, or the only ``config/*.srdf``."""
    pkg = Path(package_dir)
    if not pkg.is_dir():
        raise ReportInputError("not a directory (expected a MoveIt config package)", path=pkg)
    preferred = pkg / "config" / f"{robot_name}.srdf"
    if preferred.is_file():
        return preferred
    found = sorted((pkg / "config").glob("*.srdf")) if (pkg / "config").is_dir() else []
    if len(found) == 1:
        return found[0]
    if not found:
        raise ReportInputError(f"no config/*.srdf in the package (looked for {preferred})", path=pkg)
    names = ", ".join(f.name for f in found)
    raise ReportInputError(f"several SRDFs in config/ ({names}) and none is {robot_name}.srdf; use --srdf", path=pkg)
