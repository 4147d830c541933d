"""SIGINT and SIGTERM sent by PID to a real ``ocp convert`` (the front kick,
first second) during building, during the initial inverse solve and during
the main solve: exit 130 / 143, one stderr line, nothing on stdout (never
``converged: true``), no result; then a plain rerun into the same folder
succeeds.

The child runs the unchanged CLI through :mod:`tests.reliability.stage_probe`,
which notes when each stage starts, so that the signal lands in the stage
named, whatever the speed of the machine.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import PROJECT

ARGS = ("convert", "default", "front-kick", "--t1", "1.0")
# The tracking conversion starts from its closing forces: one IPOPT solve.
CASES = [(stage, signum) for stage in ("build", "solve-1")
         for signum in (signal.SIGINT, signal.SIGTERM)]


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    return tmp_path_factory.mktemp("signals") / "kick"


def _start(stages, out):
    return subprocess.Popen([sys.executable, "-m", "tests.reliability.stage_probe", str(stages),
                             *ARGS, "--out", str(out)], cwd=PROJECT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for(stages, stage, proc, timeout=300.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if stages.exists() and stage in stages.read_text().split():
            return
        if proc.poll() is not None:
            pytest.fail(f"the run ended before stage {stage}: {proc.stderr.read()}")
        time.sleep(0.02)
    pytest.fail(f"stage {stage} not reached in {timeout} s")


@pytest.mark.parametrize("stage, signum", CASES, ids=[f"{s}-{signal.Signals(n).name}"
                                                      for s, n in CASES])
def test_a_signal_at_any_stage_ends_the_run_cleanly(tmp_path, out, stage, signum):
    stages = tmp_path / "stages"
    proc = _start(stages, out)
    try:
        _wait_for(stages, stage, proc)
        time.sleep(0.3)                       # well inside the stage
        os.kill(proc.pid, signum)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    name = signal.Signals(signum).name
    assert proc.returncode == 128 + signum, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"ocp: interrupted by {name}"), stderr
    assert stdout == ""                       # no summary, so no "converged": true
    # it stopped in that stage: no later one began
    assert stages.read_text().split()[-1] == stage
    assert not out.exists()                   # nothing half-written
    assert sorted(p.name for p in out.parent.iterdir()) == []     # no staging folder, no lock


def test_a_plain_rerun_after_the_interrupts_succeeds(out):
    proc = subprocess.run([sys.executable, "-m", "ocp", *ARGS, "--out", str(out)], cwd=PROJECT,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["converged"] is True
    assert json.loads((out / "metrics.json").read_text())["converged"] is True


def test_two_conversions_into_one_out_give_one_result_and_one_refusal(tmp_path):
    out = tmp_path / "kick"
    procs = [subprocess.Popen([sys.executable, "-m", "ocp", *ARGS, "--out", str(out)], cwd=PROJECT,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = [(p.wait(600), p.stdout.read(), p.stderr.read()) for p in procs]
    assert sorted(rc for rc, _, _ in results) == [0, 2], results
    (refused,) = [err for rc, _, err in results if rc == 2]
    assert len(refused.strip().splitlines()) == 1 and "another ocp run" in refused
    assert json.loads((out / "metrics.json").read_text())["converged"] is True
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kick"]


def _tree(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


@pytest.mark.parametrize("stage", ("build", "solve-1"))
def test_an_interrupted_overwrite_leaves_the_old_result_intact(tmp_path, out, stage):
    """After the plain rerun above: ``--overwrite`` stopped at any stage
    leaves the old result byte for byte, its manifest included."""
    before = _tree(out)
    assert json.loads(before["metrics.json"])["converged"] is True
    stages = tmp_path / "stages"
    proc = subprocess.Popen([sys.executable, "-m", "tests.reliability.stage_probe", str(stages),
                             *ARGS, "--out", str(out), "--overwrite"], cwd=PROJECT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(stages, stage, proc)
        time.sleep(0.3)
        os.kill(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    (line,) = stderr.strip().splitlines()
    assert line == f"ocp: interrupted by SIGINT; the previous result in {out} is unchanged"
    assert stdout == ""
    assert _tree(out) == before
    assert sorted(p.name for p in out.parent.iterdir()) == ["kick"]
