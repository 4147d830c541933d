"""What a solver says while it runs: its own log, and its iterations as events.

IPOPT (through CasADi) writes its output through Python's ``sys.stdout``,
a line at a time.  :func:`captured` takes that stream for the length of a
solve and hands every line to a :class:`SolverEvents` object; the lines of
IPOPT's iteration table also arrive parsed, as :class:`Iteration` s
(objective, primal and dual infeasibility).  The solver layers only call
the events object they were given: what becomes of the lines (a file, a
terminal display, nothing) is the caller's (:class:`SolverLog` writes them
to a run folder's ``solver.log`` and passes them on).
"""
from __future__ import annotations

import contextlib
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

#: The file of a run folder that holds the solver's own output.
SOLVER_LOG = "solver.log"
#: IPOPT's print level that prints its iteration table (and the final statistics).
TABLE_PRINT_LEVEL = 5

_NUM = r"[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|inf|nan)"
# "   12r 1.2345678e+00 1.00e-03 2.00e+01  -3.8 4.5e-01    -  1.00e+00 5.00e-01f  2"
_ROW = re.compile(rf"^\s*(\d+)(r?)\s+({_NUM})\s+({_NUM})\s+({_NUM})\s+(?:{_NUM}|-)\s")
#: The line that starts a solve's section in solver.log.
SECTION = "=== "


@dataclass(frozen=True)
class Iteration:
    """One row of IPOPT's iteration table (``restoration``: IPOPT's
    feasibility restoration phase, marked ``r``)."""
    index: int
    objective: float
    inf_pr: float
    inf_du: float
    restoration: bool = False


def parse_iteration(line: str) -> Iteration | None:
    """The iteration of a row of IPOPT's table, or None for any other line."""
    m = _ROW.match(line)
    if m is None:
        return None
    return Iteration(int(m.group(1)), float(m.group(3)), float(m.group(4)), float(m.group(5)),
                     restoration=m.group(2) == "r")


def iteration_rows(text: str) -> list[Iteration]:
    """Every row of the iteration tables in ``text`` (a solver.log)."""
    return [it for it in map(parse_iteration, text.splitlines()) if it is not None]


def sections(text: str) -> list[tuple[str, str]]:
    """solver.log's sections: (title, text) of each solve, in order."""
    out: list[tuple[str, list[str]]] = []
    for line in text.splitlines():
        if line.startswith(SECTION):
            out.append((line[len(SECTION):].rstrip("= ").strip(), []))
        elif out:
            out[-1][1].append(line)
    return [(title, "\n".join(lines)) for title, lines in out]


class SolverEvents:
    """What a solve reports; every method does nothing here (subclass it)."""

    def solve_started(self, title: str) -> None:
        """A solve begins (``title``: what it solves)."""

    def line(self, text: str) -> None:
        """A line of the solver's own output (without its newline)."""

    def iteration(self, it: Iteration) -> None:
        """An iteration is done."""

    def solve_finished(self, status: str, iterations: int) -> None:
        """The solve ended with ``status`` after ``iterations`` iterations."""


class _Lines:
    """A text stream that hands whole lines to ``events``."""

    def __init__(self, events: SolverEvents):
        self.events = events
        self._part = ""

    def write(self, text: str) -> int:
        self._part += text
        *lines, self._part = self._part.split("\n")
        for line in lines:
            self._line(line)
        return len(text)

    def _line(self, line: str) -> None:
        self.events.line(line)
        it = parse_iteration(line)
        if it is not None:
            self.events.iteration(it)

    def flush(self) -> None:
        pass

    def close(self) -> None:
        if self._part:
            self._line(self._part)
            self._part = ""


@contextlib.contextmanager
def captured(events: SolverEvents | None, title: str) -> Iterator[None]:
    """The solver's output (``sys.stdout``) goes to ``events`` while the
    block runs; with ``events`` None nothing is taken."""
    if events is None:
        yield
        return
    events.solve_started(title)
    stream = _Lines(events)
    previous, sys.stdout = sys.stdout, stream
    try:
        yield
    finally:
        sys.stdout = previous
        stream.close()


class Forward(SolverEvents):
    """Passes every event on to ``target`` (None: nowhere)."""

    def __init__(self, target: SolverEvents | None = None):
        self.target = target

    def solve_started(self, title):
        if self.target is not None:
            self.target.solve_started(title)

    def line(self, text):
        if self.target is not None:
            self.target.line(text)

    def iteration(self, it):
        if self.target is not None:
            self.target.iteration(it)

    def solve_finished(self, status, iterations):
        if self.target is not None:
            self.target.solve_finished(status, iterations)


class SolverLog(Forward):
    """Writes the solver's output to ``path`` (appended and flushed line by
    line, so an interrupted run keeps what was said), a section line
    before each solve (:data:`SECTION`), and passes every event on to
    ``target``.  :meth:`mark` starts a part of the log (a repetition of a
    series); :meth:`since_mark` is its text."""

    def __init__(self, path: str | Path, target: SolverEvents | None = None):
        super().__init__(target)
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "a", encoding="utf-8")
        self._part: list[str] = []

    def _write(self, text: str) -> None:
        self._fh.write(text + "\n")
        self._fh.flush()
        self._part.append(text)

    def mark(self, title: str) -> None:
        self._part = []
        self._write(f"##### {title}")

    def since_mark(self) -> str:
        return "\n".join(self._part) + "\n"

    def solve_started(self, title):
        self._write(f"{SECTION}{title} ===")
        super().solve_started(title)

    def line(self, text):
        self._write(text)
        super().line(text)

    def solve_finished(self, status, iterations):
        self._write(f"--- {status} after {iterations} iterations")
        super().solve_finished(status, iterations)

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> "SolverLog":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
