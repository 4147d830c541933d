"""``ocp reproduce`` keeps an experiment finished with the same inputs and
runs one again whose inputs changed: its claims are never judged on the
results of other inputs (a schema that gained a setting once left the whole
summary on the earlier code's results, each experiment "not run")."""
from __future__ import annotations

import json

from ocp.scenario.execute import SCENARIO_KEY
from ocp.scenario.progress import Progress
from ocp.scenario.reproduce import reproduce

from .test_run_records import _inputs


def _written(folder):
    return (folder / "metrics.json").stat().st_mtime_ns


def test_reproduce_keeps_the_same_inputs_and_reruns_changed_ones(tmp_path):
    paper = tmp_path / "paper"
    path = _inputs(paper)
    path.write_text(path.read_text().split("sweep:")[0])          # one run: the hold at full strength
    out = tmp_path / "results"
    reproduce(out, folder=paper, figures=False)
    run = out / path.stem
    first = _written(run)
    reproduce(out, folder=paper, figures=False)
    assert _written(run) == first                                  # kept: the same inputs
    manifest = json.loads((run / "manifest.json").read_text())
    manifest["scenario_sha256"] = "0" * 64                         # as if made of other settings
    (run / "manifest.json").write_text(json.dumps(manifest))
    seen = Progress(quiet=True)
    reproduce(out, folder=paper, figures=False, progress=seen)
    assert any("its inputs changed since its last run: running it again" in line for line in seen.lines), seen.lines
    again = json.loads((run / "manifest.json").read_text())
    assert _written(run) != first and again["scenario_sha256"] != "0" * 64
    assert json.loads((run / "metrics.json").read_text())["converged"] is True
    assert SCENARIO_KEY not in again["inputs"]


def test_the_digest_reads_only_the_settings_that_differ_from_their_defaults():
    """A setting a later ocp adds at its default changes no finished run's
    digest: the digest is of the settings that differ from their defaults,
    at every depth."""
    from ocp.config import to_dict
    from ocp.convert.options import ConversionOptions, SolverOptions
    assert to_dict(ConversionOptions(), changed_only=True) == {}
    changed = ConversionOptions(solver=SolverOptions(tolerance=1e-8))
    assert to_dict(changed, changed_only=True) == {"solver": {"tolerance": 1e-8}}
    assert to_dict(changed)["solver"]["max_iterations"] == SolverOptions().max_iterations   # the full dump
