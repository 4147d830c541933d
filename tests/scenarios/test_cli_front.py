"""``ocp list``, ``ocp --version`` and the help text of the scenario commands."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from ocp import __version__
from ocp.cli.main import build_parser, main


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"ocp {__version__}"


def test_list_names_models_motions_bodies_and_scenarios(capsys, monkeypatch, tmp_path):
    from ocp.model.store import PROJECT_ROOT
    monkeypatch.chdir(PROJECT_ROOT)
    assert main(["list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows["models"][0] == "default"
    assert rows["motions"] == ["front-kick", "side-kick", "walk", "walk-two-cycles", "soccer-kick", "soccer-kick-capture"]
    assert rows["bodies"] == ["skinny", "macho", "more_macho", "child", "giant", "limp", "slope"]
    assert "scenarios/paper/kick_skinny.yaml" in rows["scenarios"]
    assert "scenarios/real/gait_limp.yaml" in rows["scenarios"]
    assert not any(Path(s).name.startswith("_") for s in rows["scenarios"])    # bases are not runs
    # from elsewhere the paths still open: absolute
    monkeypatch.chdir(tmp_path)
    assert main(["list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)["scenarios"]
    assert str(PROJECT_ROOT.resolve() / "scenarios/paper/kick_skinny.yaml") in listed
    assert all(Path(s).is_file() for s in listed)
    assert main(["list"]) == 0
    assert "  front-kick" in capsys.readouterr().out


def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    return {}


@pytest.mark.parametrize("command", ["run", "validate", "list", "reproduce"])
def test_every_argument_has_help(command):
    sub = _subparsers(build_parser())[command]
    for action in sub._actions:
        assert action.help, (command, action.dest)


def test_one_spelling_of_the_output_flag():
    """Every command that writes takes -o/--out."""
    for name, sub in _subparsers(build_parser()).items():
        parsers = [sub] + list(_subparsers(sub).values())
        for p in parsers:
            flags = {s for a in p._actions for s in a.option_strings}
            if "--output" in flags or "--out" in flags:
                assert {"-o", "--out"} <= flags, p.prog


def test_the_command_line_starts_without_scipy():
    """Building every command's parser imports no SciPy: its splines alone
    took 0.5 s of each `ocp` call when one module imported them at the top
    (the low-pass filter of `ocp inverse --lowpass`, which now imports them
    where it filters)."""
    import subprocess
    import sys
    code = ("import sys\nfrom ocp.cli.main import build_parser\nbuild_parser()\n"
            "print(sorted(m for m in sys.modules if m == 'scipy' or m.startswith('scipy.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip() == "[]", out.stdout
