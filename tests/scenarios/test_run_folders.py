"""Where ``ocp run`` may write (ocp.scenario.folders), on the muscle
pendulum's cheap hold: a sweep only into a folder of its own, a run replaced
only when nothing of the user's lies in it, no symbolic link as --out, and
a folder the system refuses is one line — each a new user's lost files or
traceback (2026-12-18)."""
from __future__ import annotations

import json
import os

import pytest

from tests.scenarios.test_run_records import _inputs, _run, _snapshot


def _single(tmp_path):
    path = _inputs(tmp_path)
    text = path.read_text()
    path.write_text(text[:text.index("sweep:")])            # one run, no sweep
    return path


def test_a_sweep_writes_only_into_a_folder_of_its_own(tmp_path, capsys):
    sweep = _inputs(tmp_path / "in")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "sweep.json").write_text('{"my": "notes"}')
    rc, _, stderr = _run(capsys, "run", sweep, "--out", mine)
    assert rc == 2 and stderr.count("\n") == 1 and "not an ocp sweep" in stderr, stderr
    assert (mine / "sweep.json").read_text() == '{"my": "notes"}' and len(list(mine.iterdir())) == 1
    one = tmp_path / "one"
    assert _run(capsys, "run", _single(tmp_path / "in1"), "--out", one, "--quiet")[0] == 0
    before = _snapshot(one)
    rc, _, stderr = _run(capsys, "run", sweep, "--out", one)
    assert rc == 2 and "holds a single run" in stderr, stderr
    assert _snapshot(one) == before


def test_a_run_with_the_users_files_in_it_is_not_replaced(tmp_path, capsys):
    path = _single(tmp_path)
    out = tmp_path / "one"
    assert _run(capsys, "run", path, "--out", out, "--quiet")[0] == 0
    assert "metrics.json" in json.loads((out / "manifest.json").read_text())["files"]
    (out / "MY_NOTES.txt").write_text("keep me")
    (out / "my_plots").mkdir()
    for flags in (["--force"], ["--resume"]):
        if flags == ["--resume"]:
            (out / "metrics.json").unlink()                 # unfinished: --resume would run it again
        rc, _, stderr = _run(capsys, "run", path, "--out", out, *flags)
        assert rc == 2 and stderr.count("\n") == 1, stderr
        assert "holds files the run did not write (MY_NOTES.txt, my_plots/)" in stderr
        assert (out / "MY_NOTES.txt").read_text() == "keep me" and (out / "my_plots").is_dir()
    (out / "MY_NOTES.txt").unlink()
    (out / "my_plots").rmdir()
    (out / "metrics.json").write_text(json.dumps({"converged": True}))     # finished again
    (out / "solution" / "notes.txt").write_text("mine too")           # inside the run's own folder
    rc, _, stderr = _run(capsys, "run", path, "--out", out, "--force")
    assert rc == 2 and "holds files the run did not write (solution/notes.txt)" in stderr, stderr
    assert (out / "solution" / "notes.txt").read_text() == "mine too"
    (out / "solution" / "notes.txt").unlink()
    (out / "metrics.json").unlink()
    rc, stdout, stderr = _run(capsys, "run", path, "--out", out, "--resume", "--quiet")
    assert rc == 0 and json.loads(stdout)["status"] == "finished", stderr


def test_a_symbolic_link_as_out_is_one_line(tmp_path, capsys):
    path = _single(tmp_path)
    out = tmp_path / "one"
    assert _run(capsys, "run", path, "--out", out, "--quiet")[0] == 0
    link = tmp_path / "link"
    link.symlink_to(out)
    before = _snapshot(out)
    rc, _, stderr = _run(capsys, "run", path, "--out", link, "--force")
    assert rc == 2 and stderr.count("\n") == 1 and "is a symbolic link" in stderr and str(out) in stderr
    assert link.is_symlink() and _snapshot(out) == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="no /proc")
def test_a_folder_the_system_refuses_is_one_line(tmp_path, capsys):
    rc, _, stderr = _run(capsys, "run", _single(tmp_path), "--out", "/proc/ocp-x")
    assert rc == 2 and stderr.count("\n") == 1 and "cannot write in '/proc'" in stderr, stderr
