"""What ``ocp run`` shows while it works, on stderr.

Stage lines (``08:38:02 [kick] converting front-kick (ipopt, …)``), IPOPT's
iterations (objective, primal and dual infeasibility), the repetitions of a
series and the runs of a sweep, with an ETA.  On a terminal a live status
line (rich) under the stage lines; elsewhere (a pipe, a file, CI) plain
lines: every stage, the first iteration of each solve, then at most one
iteration line every :data:`PLAIN_EVERY_S` seconds (every iteration with
``verbose``), and each solve's end.  ``quiet``: nothing at all.

The solver never prints: it is handed :meth:`Progress.solver_events`
(:class:`~ocp.io.solver_log.SolverEvents`), which lands here.
"""
from __future__ import annotations

import datetime as _dt
import sys
import time

from rich.console import Console
from rich.live import Live
from rich.text import Text

from ..io.solver_log import Iteration, SolverEvents

#: Plain output: seconds between iteration lines (without ``verbose``).
PLAIN_EVERY_S = 10.0


def _clock() -> str:
    return _dt.datetime.now().strftime("%H:%M:%S")


def _g(v: float) -> str:
    return f"{v:.3e}"


def eta_text(seconds: float | None) -> str:
    if seconds is None:
        return "ETA unknown"
    if seconds < 90:
        return f"ETA {seconds:.0f} s"
    if seconds < 5400:
        return f"ETA {seconds / 60:.0f} min"
    return f"ETA {seconds / 3600:.1f} h"


def iteration_text(it: Iteration) -> str:
    return (f"iteration {it.index}{' (restoration)' if it.restoration else ''}: objective "
            f"{_g(it.objective)}, inf_pr {it.inf_pr:.2e}, inf_du {it.inf_du:.2e}")


class Progress:
    """Stage lines and live progress on ``stream`` (stderr); ``tty`` None:
    a live display when the stream is a terminal.  Call :meth:`close` at the
    end (the CLI does)."""

    def __init__(self, *, quiet: bool = False, verbose: bool = False, stream=None, tty: bool | None = None):
        self.quiet, self.verbose = quiet, verbose
        self.stream = stream or sys.stderr
        if tty is None:
            isatty = getattr(self.stream, "isatty", None)
            tty = bool(isatty and isatty())
        self.tty = tty and not quiet
        self.lines: list[str] = []          # the stage lines, for the run's log.txt
        self._console = Console(file=self.stream, force_terminal=True, soft_wrap=True) if self.tty else None
        self._live: Live | None = None
        self._drawn = 0.0
        self._solve = ""                    # the live line of the solve running now
        self._overall = ""                  # repetitions / sweep members and ETA

    # -- stage lines ------------------------------------------------------
    def __call__(self, text: str) -> None:
        line = f"{_clock()} {text}"
        self.lines.append(line)
        self._say(line)

    def _say(self, line: str) -> None:
        if self.quiet:
            return
        if self._console is not None:
            self._console.print(Text(line))
        else:
            print(line, file=self.stream, flush=True)

    # -- the live status (a terminal) -------------------------------------
    def _refresh(self, force: bool = False) -> None:
        if self._console is None:
            return
        text = "\n".join(t for t in (self._solve, self._overall) if t)
        if self._live is None:
            if not text:
                return
            self._live = Live(Text(text), console=self._console, refresh_per_second=4, transient=True,
                              redirect_stdout=False, redirect_stderr=False)
            self._live.start(refresh=True)
            self._drawn = time.perf_counter()
        else:
            # drawn now if the last drawing is old (a fast solve shows too), else at the next tick
            now = time.perf_counter()
            draw = force or now - self._drawn > 0.1
            self._live.update(Text(text), refresh=draw)
            if draw:
                self._drawn = now

    def overall(self, text: str) -> None:
        """How far the whole run is (repetitions, sweep members, ETA): the
        live status's second line on a terminal, a stage line elsewhere."""
        if self._console is not None:
            self._overall = f"{_clock()} {text}"
            self.lines.append(self._overall)
            self._console.print(Text(self._overall))
            self._refresh()
        else:
            self(text)

    def solver_events(self, title: str) -> SolverEvents | None:
        """The events object a solver of the run ``title`` reports to."""
        return None if self.quiet else _SolveDisplay(self, title)

    def close(self) -> None:
        if self._live is not None:
            self._live.stop()
            self._live = None


class _SolveDisplay(SolverEvents):
    def __init__(self, progress: Progress, title: str):
        self.p = progress
        self.title = title
        self.solve = ""
        self._t0 = time.perf_counter()
        self._last_line = 0.0
        self._last: Iteration | None = None

    def solve_started(self, title):
        self.solve = title
        self._t0 = time.perf_counter()
        self._last_line = 0.0
        self._last = None
        if self.p.tty:
            self.p._solve = f"[{self.title}] {title}: starting"
            self.p._refresh(force=True)

    def iteration(self, it):
        self._last = it
        now = time.perf_counter()
        text = f"[{self.title}] {self.solve}: {iteration_text(it)}"
        if self.p.tty:
            self.p._solve = f"{text} ({now - self._t0:.0f} s)"
            self.p._refresh(force=it.index == 0)      # each solve's start is drawn, however fast
        elif self.p.verbose or self._last_line == 0.0 or now - self._last_line >= PLAIN_EVERY_S:
            self._last_line = now
            self.p._say(f"{_clock()} {text}")

    def solve_finished(self, status, iterations):
        it = self._last
        tail = f", objective {_g(it.objective)}, inf_pr {it.inf_pr:.2e}, inf_du {it.inf_du:.2e}" if it else ""
        self.p(f"[{self.title}] {self.solve}: {status} after {iterations} iterations{tail} "
               f"({time.perf_counter() - self._t0:.1f} s)")
        if self.p.tty:
            self.p._solve = ""
            self.p._refresh(force=True)
