"""Reading what the command line writes, to compare it with the package value for value."""

from __future__ import annotations

import csv
import math
from pathlib import Path


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def same_number(text: str, value: float) -> bool:
    """Whether a CSV field (Rust's shortest round-trip form) is exactly `value`."""
    parsed = float(text)
    if math.isnan(parsed):
        return math.isnan(value)
    return parsed == value
