"""User-facing errors.

Every mistake a user can make (a bad file, an unknown key, a coordinate the model
lacks, an infeasible solve) is raised as an :class:`OcpError`.  The CLI prints it
as a single line ``ocp: error: <file>: <where>: <what>`` and exits with status 2;
anything else that escapes is a bug and keeps its traceback.
"""
from __future__ import annotations

import os


class OcpError(Exception):
    """A problem with the user's input, described in one line.

    ``source`` is the file (or other origin) concerned, ``where`` the element,
    key, line or column inside it, ``what`` what is wrong and what is expected.
    """

    exit_code = 2

    def __init__(self, what: str, *, source: str | os.PathLike | None = None,
                 where: str | None = None):
        self.what = " ".join(str(what).split())
        self.source = os.fspath(source) if source is not None else None
        self.where = " ".join(str(where).split()) if where is not None else None
        super().__init__(self.line())

    def line(self) -> str:
        parts = [p for p in (self.source, self.where, self.what) if p]
        return ": ".join(parts)


class ModelError(OcpError):
    """The body model is malformed or uses something we do not support."""


class MotionError(OcpError):
    """A motion, marker or force file is malformed or does not fit the model."""


class ScenarioError(OcpError):
    """A scenario or options file is malformed."""


class InputsChanged(ScenarioError):
    """--resume refused: a finished or interrupted run's inputs changed since it was made."""


class SolveError(OcpError):
    """An optimisation failed in a way the user must hear about."""

    exit_code = 3
