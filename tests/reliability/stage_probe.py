"""Run the ``ocp`` command line unchanged, noting in a file (``argv[1]``)
when each stage of a conversion starts, so that a test can send a signal
during the stage it wants:

    build     IpoptSolver.__init__ (the NLP functions being built)
    solve-1   the first IPOPT solve (a tracking conversion's only one: it
              starts from the closing forces, ocp.convert.solve)
    solve-2   the second (after an initial inverse solve: initialize "inverse")

    python -m tests.reliability.stage_probe STAGES_FILE convert default front-kick --out OUT
"""
from __future__ import annotations

import sys

from ocp.cli.main import main
from ocp.convert import ipopt


def _note(path: str, text: str) -> None:
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(text + "\n")


def _probe(path: str) -> None:
    init, solve = ipopt.IpoptSolver.__init__, ipopt.IpoptSolver.solve
    count = [0]

    def traced_init(self, *a, **kw):
        _note(path, "build")
        init(self, *a, **kw)

    def traced_solve(self, *a, **kw):
        count[0] += 1
        _note(path, f"solve-{count[0]}")
        return solve(self, *a, **kw)

    ipopt.IpoptSolver.__init__ = traced_init
    ipopt.IpoptSolver.solve = traced_solve


if __name__ == "__main__":
    _probe(sys.argv[1])
    sys.exit(main(sys.argv[2:]))
