"""Ctrl-C in the middle of a sweep on a local Dask cluster: a real SIGINT to
an ``ocp run`` process once its first run is in place.  The command stops
with status 130, leaves only finished result folders (the runs it stopped
leave hidden staging folders at most), no worker process outlives it, and
``ocp run --resume`` does the rest, giving the results of an uninterrupted
run."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time

import psutil
import pytest

from ocp.cli.main import main
from tests.conftest import PROJECT
from tests.scenarios.test_run_records import _inputs

SCALES = (1.0, 0.9, 0.8, 0.7, 0.6, 0.5)


def _sweep(folder):
    path = _inputs(folder)
    text = path.read_text()
    members = "\n".join(f"    - [{{select: lifter, scale: {s}}}]" for s in SCALES)
    path.write_text(text[:text.index("sweep:")].replace("n_spans: 12", "n_spans: 60")
                    + f"sweep:\n  changes.muscles:\n{members}\n")
    return path


def _finished(out):
    return sorted(p.name for p in out.iterdir() if p.is_dir() and (p / "metrics.json").is_file()) \
        if out.is_dir() else []


@pytest.mark.parametrize("to", ["process", "group"])
def test_ctrl_c_stops_a_dask_sweep_cleanly_and_resume_finishes_it(to, tmp_path, capsys):
    """``to``: the signal goes to the ``ocp run`` process only, or (as a
    terminal's Ctrl-C does) to its whole process group, workers included."""
    path = _sweep(tmp_path)
    out = tmp_path / "sweep"
    argv = [sys.executable, "-m", "ocp", "run", str(path), "--out", str(out), "--workers", "2"]
    proc = subprocess.Popen(argv, cwd=PROJECT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    seen = set()
    deadline = time.monotonic() + 600
    try:
        while not _finished(out):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no run finished in 10 minutes"
            try:
                seen |= {c.pid for c in psutil.Process(proc.pid).children(recursive=True)}
            except psutil.NoSuchProcess:
                pass
            time.sleep(0.05)
        seen |= {c.pid for c in psutil.Process(proc.pid).children(recursive=True)}
        if to == "group":
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    assert stderr.rstrip().endswith("ocp: interrupted by SIGINT") and "--resume" in stderr, stderr
    assert re.search(r"interrupted with \d of 6 runs finished", stderr), stderr
    assert "Traceback" not in stderr, stderr
    assert "distributed." not in stderr, stderr             # no Dask log lines either
    assert len(seen) >= 2                                   # the cluster's processes were there
    time.sleep(1.0)
    alive = [p for p in seen if psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]
    assert alive == [], f"left running: {alive}"
    done = _finished(out)
    assert 1 <= len(done) < len(SCALES), done             # stopped mid-way
    for p in out.iterdir():                                 # nothing half-written in sight
        if p.is_dir() and not p.name.startswith("."):
            assert p.name in done
            manifest = json.loads((p / "manifest.json").read_text())
            assert manifest["status"] == "finished" and manifest["finished"]
    before = {n: (out / n / "metrics.json").read_bytes() for n in done}

    rc = main(["run", str(path), "--out", str(out), "--resume", "--workers", "2"])
    stdout, stderr = capsys.readouterr()
    assert rc == 0, stderr
    statuses = {json.loads(line)["run"]: json.loads(line)["status"] for line in stdout.splitlines()}
    assert sorted(k for k, v in statuses.items() if v == "skipped") == done
    assert len(_finished(out)) == len(SCALES)
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []
    assert all((out / n / "metrics.json").read_bytes() == before[n] for n in done)   # kept as they were

    serial = tmp_path / "serial"
    rc = main(["run", str(path), "--out", str(serial), "--scheduler", "serial", "--quiet"])
    capsys.readouterr()
    assert rc == 0
    for name in _finished(serial):
        a, b = (json.loads((d / name / "metrics.json").read_text()) for d in (serial, out))
        assert a["converged"] and b["converged"]
        assert b["iterations"] == a["iterations"]
        assert b["tracking_rms_deg"] == pytest.approx(a["tracking_rms_deg"], rel=1e-6, abs=1e-9)
        assert b["objective_terms"]["total"] == pytest.approx(a["objective_terms"]["total"], rel=1e-6)
