"""``ocp run``'s progress and the solver's log in the run record, on the cheap
muscle pendulum of tests/scenarios/test_run_records.py: plain lines away
from a terminal (iterations with objective and infeasibility), nothing with
--quiet, a live display on a pseudo-terminal, and ``solver.log`` — IPOPT's
own iteration table, listed in manifest.json — whose last solve has as many
iterations as metrics.json says (a series: one section per repetition)."""
from __future__ import annotations

import contextlib
import io
import json
import os
import pty
import re
import select
import subprocess
import sys

import pytest

from ocp.cli.main import main
from ocp.io.solver_log import iteration_rows, parse_iteration, sections
from tests.conftest import PROJECT
from tests.scenarios.test_run_records import _inputs, _run, tired_pendulum

ITERATION = re.compile(r"iteration (\d+)(?: \(restoration\))?: objective \S+, inf_pr \S+, inf_du \S+")


def _one_run(folder):
    path = _inputs(folder)
    text = path.read_text()
    path.write_text(text[:text.index("sweep:")])           # one run, no sweep
    return path


@pytest.fixture(scope="module")
def verbose_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("progress")
    path = _one_run(folder)
    out = folder / "run"
    # capsys is function-scoped: the module's one run is captured by hand
    err, std = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(std):
        rc = main(["run", str(path), "--out", str(out), "--verbose"])
    return path, out, rc, std.getvalue(), err.getvalue()


def test_ipopts_table_rows_are_parsed():
    it = parse_iteration("  12r 1.2345678e+00 1.00e-03 2.00e+01  -3.8 4.50e-01    -  1.00e+00 5.00e-01f  2")
    assert (it.index, it.objective, it.inf_pr, it.inf_du, it.restoration) == (12, 1.2345678, 1e-3, 20.0, True)
    assert parse_iteration("iter    objective    inf_pr   inf_du lg(mu)  ||d||  lg(rg) alpha_du") is None
    assert parse_iteration("Number of Iterations....: 12") is None


def test_plain_lines_show_iterations_with_objective_and_infeasibility(tmp_path, capsys):
    path = _one_run(tmp_path)
    rc, stdout, stderr = _run(capsys, "run", path, "--out", tmp_path / "run")
    assert rc == 0, stderr
    assert "\x1b[" not in stderr                           # no terminal codes in a pipe
    lines = stderr.splitlines()
    assert all(re.match(r"\d\d:\d\d:\d\d ", line) for line in lines), lines
    shown = [line for line in lines if ITERATION.search(line)]
    # each solve's first iteration at least (then one every 10 s), and its end
    assert any("conversion: iteration 0: objective" in line for line in shown), lines
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    end = [line for line in lines if "conversion: " in line and " after " in line]
    assert len(end) == 1 and f"{m['status']} after {m['iterations']} iterations, objective" in end[0]
    assert "inf_pr" in end[0] and "inf_du" in end[0]
    assert json.loads(stdout)["status"] == "finished"      # stdout: the result line only


def test_quiet_prints_no_progress(tmp_path, capsys):
    path = _one_run(tmp_path)
    rc, stdout, stderr = _run(capsys, "run", path, "--out", tmp_path / "run", "--quiet")
    assert rc == 0 and stderr == ""
    assert json.loads(stdout)["status"] == "finished"
    assert (tmp_path / "run" / "solver.log").is_file()    # the record keeps the log anyway


def test_verbose_prints_every_iteration_and_the_log_holds_ipopts_table(verbose_run):
    path, out, rc, stdout, stderr = verbose_run
    assert rc == 0, stderr
    m = json.loads((out / "metrics.json").read_text())
    shown = [int(ITERATION.search(line).group(1)) for line in stderr.splitlines()
             if "] conversion: iteration" in line]
    assert shown == list(range(m["iterations"] + 1))
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["solver_log"] == ["solver.log"]
    log = (out / "solver.log").read_text()
    parts = sections(log)
    # the start is the closing point (no IPOPT solve: ocp.convert.solve), so one section
    assert [title for title, _ in parts] == ["conversion"]
    assert "iter    objective    inf_pr   inf_du" in parts[-1][1]      # IPOPT's own header
    rows = iteration_rows(parts[-1][1])
    assert [r.index for r in rows] == list(range(m["iterations"] + 1))
    assert f"--- {m['status']} after {m['iterations']} iterations" in log
    # the last row is IPOPT's own final point (the NLP's whole objective; IPOPT prints 8 digits),
    # recorded beside the reported solution, whose forces are each point's optimum at its motion
    stats = json.loads((out / "solution" / "solution.json").read_text())["stats"]
    assert rows[-1].objective == pytest.approx(stats["forces"]["objective_ipopt"], rel=1e-7)
    assert m["objective_terms"]["total"] == pytest.approx(stats["forces"]["objective_ipopt"], rel=1e-3)
    # IPOPT's own last line (its optimum, or the watch's plateau: "as requested by user")
    assert re.search(r"^EXIT: (Optimal Solution Found|Stopping optimization at current point as requested "
                     r"by user)\.$", parts[-1][1], re.M)


def test_a_series_keeps_one_log_with_its_repetitions_marked(tmp_path, capsys):
    path = tired_pendulum(tmp_path)
    out = tmp_path / "out"
    rc, _, stderr = _run(capsys, "run", path, "--out", out)
    assert rc == 0, stderr
    assert "repetition 3/3" in stderr and "ETA" in stderr
    log = (out / "series" / "solver.log").read_text()
    marks = [line for line in log.splitlines() if line.startswith("##### ")]
    assert marks == [f"##### repetition {i} of 3" for i in (1, 2, 3)]
    reps = json.loads((out / "metrics.json").read_text())["repetitions"]
    for i, chunk in enumerate(log.split("##### ")[1:]):
        last = sections(chunk)[-1][1]
        assert iteration_rows(last)[-1].index == reps[i]["iterations"]
    for kept in ("rep-001", "rep-003"):
        own = (out / "series" / kept / "solver.log").read_text()
        m = json.loads((out / "series" / kept / "metrics.json").read_text())
        assert iteration_rows(sections(own)[-1][1])[-1].index == m["iterations"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["solver_log"] == ["series/rep-001/solver.log", "series/rep-003/solver.log",
                                      "series/solver.log"]


def _on_a_terminal(argv, timeout=600):
    """Run ``argv`` with stdout and stderr on a pseudo-terminal: (rc, output)."""
    master, slave = pty.openpty()
    env = dict(os.environ, COLUMNS="160", LINES="40", TERM="xterm-256color")
    env.pop("NO_COLOR", None)
    proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=slave, stderr=slave, cwd=PROJECT, env=env)
    os.close(slave)
    chunks = []
    try:
        while True:
            ready, _, _ = select.select([master], [], [], timeout)
            if not ready:
                proc.kill()
                raise AssertionError("no output for too long: " + b"".join(chunks).decode(errors="replace"))
            try:
                data = os.read(master, 65536)
            except OSError:        # EIO: the other side is closed
                break
            if not data:
                break
            chunks.append(data)
    finally:
        os.close(master)
    return proc.wait(timeout=60), b"".join(chunks).decode("utf-8", errors="replace")


def test_on_a_terminal_a_live_display_shows_the_iterations(tmp_path):
    path = _one_run(tmp_path)
    rc, text = _on_a_terminal([sys.executable, "-m", "ocp", "run", str(path), "--out", str(tmp_path / "run")])
    assert rc == 0, text
    assert "Traceback" not in text
    assert "\x1b[" in text                                 # drawn as a live display, with cursor moves
    assert ITERATION.search(text), text                    # the live line: iteration, objective, infeasibility
    assert re.search(r"conversion: (Solve_Succeeded|Feasible_Objective_Plateau) after", text)
    assert '"status": "finished"' in text
