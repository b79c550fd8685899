"""Terminal progress and table output (Markdown and CSV) for the command line."""

from __future__ import annotations

import csv
import math
import sys
import time
from typing import IO, Any, Dict, List, Optional, Sequence

from roughplan.files import atomic_write


class Progress:
    """A one-line progress bar on stderr for batch work.

    On a terminal the bar is redrawn in place; otherwise (a log file, a pipe, a test) one line
    is printed per :meth:`stage` so the log stays short. ``enabled=False`` prints nothing.
    """

    def __init__(self, total: int, stream: Optional[IO[str]] = None, enabled: bool = True, width: int = 28):
        self.total = max(int(total), 1)
        self.done = 0
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.width = width
        self.start = time.perf_counter()
        self.label = ""
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def _line(self) -> str:
        frac = min(self.done / self.total, 1.0)
        filled = int(round(frac * self.width))
        elapsed = time.perf_counter() - self.start
        return (f"[{'#' * filled}{'.' * (self.width - filled)}] {self.done:>4}/{self.total} "
                f"{100 * frac:5.1f}%  {elapsed:6.1f} s  {self.label}")

    def stage(self, label: str) -> None:
        """Names the work that follows (printed as a line when not on a terminal)."""
        self.label = label
        if not self.enabled:
            return
        if self.tty:
            self._draw()
        else:
            print(self._line(), file=self.stream, flush=True)

    def advance(self, n: int = 1) -> None:
        """Counts ``n`` units of work done."""
        self.done += n
        if self.enabled and self.tty:
            self._draw()

    def _draw(self) -> None:
        cols = 100
        self.stream.write("\r" + self._line()[:cols].ljust(cols))
        self.stream.flush()

    def close(self, label: str = "done") -> None:
        self.done = self.total
        self.label = label
        if not self.enabled:
            return
        if self.tty:
            self._draw()
            self.stream.write("\n")
            self.stream.flush()
        else:
            print(self._line(), file=self.stream, flush=True)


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
