"""Scalar formatting for hand-templated YAML (deterministic, and read back exactly by PyYAML).

Templates write YAML as text (to keep MoveIt's comments and key order), so every value goes
through these filters: floats always carry a ``.`` or an exponent that YAML 1.1 parsers
(PyYAML, used by ``launch_param_builder``) read as floats, not strings (``1e-09`` is a string
to PyYAML; ``1.0e-09`` is a float).
"""

from __future__ import annotations

import math
import re

_PLAIN_RE = re.compile(r"^[A-Za-z0-9_/.(][A-Za-z0-9_./:()\-,@+ ]*$")
_RESERVED = {"true", "false", "yes", "no", "on", "off", "null", "y", "n", "~"}


def yaml_float(v: float) -> str:
    """``2.175`` → ``2.175``, ``0`` → ``0.0``, ``1e-9`` → ``1.0e-09``, inf → ``.inf``."""
    v = float(v)
    if math.isnan(v):
        return ".nan"
    if math.isinf(v):
        return ".inf" if v > 0 else "-.inf"
    r = repr(v)
    if "e" in r:
        mant, _, exp = r.partition("e")
        if "." not in mant:
            mant += ".0"
        sign = exp[0] if exp[0] in "+-" else "+"
        digits = exp.lstrip("+-")
        return f"{mant}e{sign}{digits.zfill(2)}"
    if "." not in r:
        r += ".0"
    return r


def yaml_scalar(v: object) -> str:
    """Any scalar as YAML text: bools ``true``/``false``, numbers, strings quoted when needed."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return yaml_float(v)
    if v is None:
        return "null"
    s = str(v)
    if (
        s
        and _PLAIN_RE.match(s)
        and not s.endswith((" ", ":"))
        and ": " not in s
        and " #" not in s
        and s.lower() not in _RESERVED
        and not _looks_numeric(s)
        and _reads_back(s)
    ):
        return s
    return '"' + _DQ_ESC_RE.sub(_dq_escape, s) + '"'


#: What a double-quoted YAML scalar cannot hold raw: ``\``, ``"``, line breaks (they would be
#: folded to spaces), and what YAML readers refuse as non-printable (they reject the file).
_DQ_ESC_RE = re.compile('[\\\\"\x00-\x1f\x7f-\x9f\u2028\u2029\ufeff\ufffe\uffff\ud800-\udfff]')
_DQ_NAMED = {"\\": "\\\\", '"': '\\"', "\n": "\\n", "\t": "\\t", "\r": "\\r", "\x00": "\\0"}


def _dq_escape(m: re.Match) -> str:
    ch = m.group()
    if ch in _DQ_NAMED:
        return _DQ_NAMED[ch]
    c = ord(ch)
    return f"\\x{c:02x}" if c < 0x100 else f"\\u{c:04x}"


def _reads_back(s: str) -> bool:
    """Whether PyYAML reads ``s`` unquoted as the same string (no int/float/bool/date surprise)."""
    import yaml

    try:
        return yaml.safe_load("k: " + s) == {"k": s}
    except yaml.YAMLError:
        return False


def _looks_numeric(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True
