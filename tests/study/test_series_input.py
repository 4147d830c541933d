"""A repetition series refuses bad input before any solve starts: one line
(exit 2 from the CLI), and no solver is built, no folder made."""
from __future__ import annotations

import json

import pytest

from ocp.body import BodyChanges, MuscleScale, SpringSpec
from ocp.cli.main import main
from ocp.convert.options import ConversionOptions
from ocp.errors import OcpError
from ocp.model import load_model
from ocp.motion.source import MotionSpec
from ocp.physics.fatigue import FatigueOptions, MotionFatigueOptions
from ocp.study import series
from ocp.study.jobs import ConvertJob, SeriesJob
from ocp.study.series import run_series


@pytest.fixture(scope="module")
def model():
    return load_model("default")


@pytest.fixture(autouse=True)
def no_solver(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("a solver was built for bad input")
    monkeypatch.setattr(series, "IpoptSolver", refuse)


def job(model, *, body=BodyChanges(), repetitions=3, options=ConversionOptions(), report=()):
    return SeriesJob(ConvertJob(model, MotionSpec("front-kick"), options=options, body=body),
                     FatigueOptions(), repetitions, report)


def one_line(exc: OcpError) -> str:
    text = exc.line()
    assert "\n" not in text and exc.exit_code == 2
    return text


@pytest.mark.parametrize("kwargs,expect", [
    ({"repetitions": 0}, "repetitions: must be an integer between 1 and 10000, got 0"),
    ({"repetitions": -4}, "repetitions: must be an integer between 1 and 10000, got -4"),
    ({"repetitions": 2.5}, "repetitions: must be an integer between 1 and 10000, got 2.5"),
    ({"repetitions": 10 ** 26}, f"repetitions: must be an integer between 1 and 10000, got {10 ** 26}"),
    ({"report": (0, 3)}, "report: report lists repetition 0; expected numbers from 1 to 3"),
    ({"body": BodyChanges(muscles=(MuscleScale("hip_flexer", 0.5),))},
     "body.muscles[0].select: muscle selector 'hip_flexer' matches no muscle"),
    ({"body": BodyChanges(springs=(SpringSpec("ankle_r", 100.0),))},
     "body.springs[0].body: no body 'ankle_r' in model"),
    ({"options": ConversionOptions(objective="paper", goals={"effort": 0.0})},   # the preset's tie-break removed
     "goals: a fatigue series needs a declared rule that shares force among the muscles"),
    ({"options": ConversionOptions(fatigue=MotionFatigueOptions())},   # fatigue counted twice
     "fatigue: the series integrates fatigue between repetitions"),
])
def test_bad_jobs_are_one_line_errors_before_any_solve(model, tmp_path, kwargs, expect):
    out = tmp_path / "series"
    with pytest.raises(OcpError) as info:
        run_series(job(model, **kwargs), out)
    assert expect in one_line(info.value)
    assert not out.exists()


def test_a_paper_objective_with_a_declared_effort_goal_is_accepted(model):
    assert series.check_series(job(model, options=ConversionOptions(objective="paper",
                                                                    goals={"effort": 1e-9}))) == (1, 3)


def test_fatigue_options_refuse_bad_values_themselves():
    with pytest.raises(ValueError, match="threshold must lie in"):
        FatigueOptions(threshold=1.0)
    with pytest.raises(ValueError, match="parameter_set 'wrist' is not a giat parameter set"):
        FatigueOptions(parameter_set="wrist")
    with pytest.raises(ValueError, match="rest_activation is the 3cc-r model's"):
        FatigueOptions(rest_activation=0.1)


@pytest.mark.parametrize("argv,expect", [
    (["--threshold", "1.5"], "ocp: error: fatigue: threshold must lie in (0, 1), got 1.5"),
    (["--threshold", "0"], "ocp: error: fatigue: threshold must lie in (0, 1), got 0.0"),
    (["--parameter-set", "wrist"], "ocp: error: fatigue: parameter_set 'wrist' is not a giat parameter set"),
    (["--fatigue-model", "3cc-r", "--parameter-set", "giat1993"],
     "parameter_set 'giat1993' is not a 3cc-r parameter set; known: ankle"),
    (["--muscle-scale", "right_leg=0"], "--muscle-scale right_leg=0: scale must be a positive number, got 0"),
    (["--muscle-scale", "right_leg=-0.5"], "scale must be a positive number, got -0.5"),
    (["--muscle-scale", "nosuch_*=0.5"], "muscle selector 'nosuch_*' matches no muscle"),
    (["--rest", "-1"], "rest_s must be a finite number ≥ 0, got -1.0"),
    (["--fatigue-model", "3cc-r", "--threshold", "0.4"],
     "ocp: error: fatigue: threshold is the giat model's; 3cc-r rests at or below rest_activation"),
    (["--report", "1,x"], "--report takes repetition numbers separated by commas"),
    (["-n", "0"], "repetitions: must be an integer between 1 and 10000, got 0"),
])
def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, expect):
    out = tmp_path / "series"
    args = ["series", "default", "front-kick", "-n", "3", "-o", str(out), *argv]
    rc = main(args)
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and expect in err, err
    assert not out.exists()


def test_cli_refuses_an_existing_series_without_resume_or_overwrite(tmp_path, capsys):
    out = tmp_path / "series"
    out.mkdir()
    (out / "series.json").write_text('{"done": 1, "total": 2, "complete": false}')
    rc = main(["series", "default", "front-kick", "-n", "2", "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1, err
    assert "holds an unfinished series (1 of 2 repetitions); pass --resume to continue or extend it, " \
        "--overwrite to start again" in err
    (out / "series.json").write_text('{"done": 2, "total": 2, "complete": true}')
    rc = main(["series", "default", "front-kick", "-n", "2", "-o", str(out)])
    assert rc == 2 and "holds a finished series of 2 repetitions; pass --resume" in capsys.readouterr().err
    assert json.loads((out / "series.json").read_text())["complete"] is True


def test_a_folder_of_another_kind_of_result_is_named(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    for name in ("manifest.json", "metrics.json", "scenario.yaml"):
        (out / name).write_text("{}")
    rc = main(["series", "default", "front-kick", "-n", "2", "-o", str(out), "--resume"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert "holds an `ocp run` record (manifest.json), not what this command writes (series.json)" in err


def test_cli_refuses_leftovers_of_an_unfinished_series(tmp_path, capsys):
    out = tmp_path / "series"
    (out / "rep-001").mkdir(parents=True)
    rc = main(["series", "default", "front-kick", "-n", "2", "-o", str(out)])
    err = capsys.readouterr().err
    # without series.json nothing says these are ocp's: never replaced (see docs/reliability.md)
    assert rc == 2 and "holds files but no ocp result (rep-001); they are never replaced" in err
    assert (out / "rep-001").is_dir()


def test_resume_needs_the_checkpoint(tmp_path, capsys):
    out = tmp_path / "series"
    out.mkdir()
    (out / "series.json").write_text("{}")
    rc = main(["series", "default", "front-kick", "-n", "2", "-o", str(out), "--resume"])
    err = capsys.readouterr().err
    assert rc == 2 and "holds series.json but no checkpoint.npz to resume from" in err
    assert (out / "series.json").read_text() == "{}"


def test_an_interrupted_series_command_says_how_to_go_on(tmp_path, capsys, monkeypatch):
    """Ctrl-C during ``ocp series``: exit 130 and a line saying that the
    same command with --resume goes on (every finished repetition is
    checkpointed)."""
    import ocp.cli.series_cmd as series_cmd
    from ocp.cli.main import main as cli

    def interrupted(*a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(series_cmd, "run_series", interrupted)
    rc = cli(["series", "default", "front-kick", "-n", "3", "-o", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert rc == 130, err
    assert "--resume" in err and err.rstrip().endswith("ocp: interrupted by SIGINT"), err
