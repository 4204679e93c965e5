"""A small TOML writer for plant files built from Python values.

Python 3.11 reads TOML (``tomllib``) but does not write it; a plant built from NumPy arrays or a
``control.StateSpace`` is written as the text of a plant file and read by the library like any
other file, so that it is checked the same way and its errors name a line of that text.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["to_toml"]

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: object) -> str:
    if not isinstance(k, str):
        raise TypeError(f"TOML keys are strings, not {type(k).__name__} ({k!r})")
    return k if _BARE_KEY.match(k) else _string(k)


def _string(s: str) -> str:
    out = ['"']
    for ch in s:
        code = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif ch == "\r":
            out.append("\\r")
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04X}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _is_table(v: object) -> bool:
    return isinstance(v, Mapping)


def _is_sequence(v: object) -> bool:
    return isinstance(v, Sequence) and not isinstance(v, (str, bytes, bytearray)) or _is_array(v)


def _is_array(v: object) -> bool:
    # NumPy arrays without importing NumPy.
    return hasattr(v, "tolist") and hasattr(v, "shape") and getattr(v, "shape", ()) != ()


def _items(v: Any) -> list[Any]:
    return list(v.tolist()) if _is_array(v) else list(v)


def _is_table_array(v: object) -> bool:
    if not _is_sequence(v):
        return False
    items = _items(v)
    return len(items) > 0 and all(_is_table(x) for x in items)


def _value(v: Any) -> str:
    """A value written inline."""
    if hasattr(v, "item") and not _is_array(v):  # a NumPy scalar
        v = v.item()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if _is_table(v):
        inner = ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items() if x is not None)
        return "{ " + inner + " }" if inner else "{}"
    if _is_sequence(v):
        return "[" + ", ".join(_value(x) for x in _items(v)) + "]"
    raise TypeError(f"cannot write {type(v).__name__} ({v!r}) as a TOML value")


def _table(path: list[str], table: Mapping[str, Any], out: list[str]) -> None:
    """Key/value lines of `table`, then its sub-tables and arrays of tables, TOML's order."""
    subtables: list[tuple[str, Mapping[str, Any]]] = []
    arrays: list[tuple[str, list[Mapping[str, Any]]]] = []
    for k, v in table.items():
        if v is None:
            continue
        if _is_table(v):
            subtables.append((k, v))
        elif _is_table_array(v):
            arrays.append((k, _items(v)))
        else:
            out.append(f"{_key(k)} = {_value(v)}")
    for k, sub in subtables:
        sub_path = path + [_key(k)]
        out.append("")
        out.append("[" + ".".join(sub_path) + "]")
        _table(sub_path, sub, out)
    for k, items in arrays:
        sub_path = path + [_key(k)]
        for item in items:
            out.append("")
            out.append("[[" + ".".join(sub_path) + "]]")
            _table(sub_path, item, out)


def to_toml(document: Mapping[str, Any]) -> str:
    """The TOML text of `document`: tables as ``[name]``, lists of tables as ``[[name]]``.

    Values are strings, numbers (Python's or NumPy's), booleans, lists or arrays of values, and
    dicts; a key whose value is None is left out. Floats are written in Python's shortest
    round-trip form, so a plant's matrices are read back exactly.
    """
    if not _is_table(document):
        raise TypeError("a TOML document is a dict")
    out: list[str] = []
    _table([], document, out)
    return "\n".join(out).lstrip("\n") + "\n"
