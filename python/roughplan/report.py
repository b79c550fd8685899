"""Table output (Markdown and CSV) for the command line and the reports."""

from __future__ import annotations

import csv
import math
from typing import Any, Dict, List, Optional, Sequence

from roughplan.files import atomic_write


def fmt(value: Any, digits: int = 3) -> str:
    """A number for a Markdown table ('–' for missing or not finite)."""
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return "–"
        return f"{value:.{digits}f}"
    return str(value)


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[Any]], align: Optional[str] = None) -> str:
    """A Markdown table; ``align`` is one character per column ('l' or 'r')."""
    align = align or ("l" + "r" * (len(header) - 1))
    sep = ["---:" if a == "r" else "---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(sep) + " |"]
    for row in rows:
        lines.append("| " + " | ".join(str(c) for c in row) + " |")
    return "\n".join(lines)


def write_csv(path: str, rows: List[Dict[str, Any]], columns: Sequence[str]) -> None:
    """Writes rows (dicts) with the given columns; missing values are empty, floats in full precision."""
    with atomic_write(path, newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for row in rows:
            out = []
            for c in columns:
                v = row.get(c)
                if v is None or (isinstance(v, float) and not math.isfinite(v)):
                    out.append("")
                elif isinstance(v, float):
                    out.append(repr(float(v)))
                else:
                    out.append(str(v))
            w.writerow(out)


def read_csv(path: str) -> List[Dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))
