"""Every option file shipped in scenarios/ loads, and says what it claims."""
from __future__ import annotations

import pytest

from ocp.convert.options import ConversionOptions, load_options
from tests.conftest import PROJECT

FILES = sorted((PROJECT / "scenarios" / "options").glob("*.yaml"))


def test_there_are_option_files():
    assert len(FILES) >= 5


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_option_file_loads_and_changes_something(path):
    opts = load_options(path)
    assert isinstance(opts, ConversionOptions)
    assert opts != ConversionOptions()
    assert path.stem in (PROJECT / "scenarios" / "README.md").read_text()


def test_option_files_mean_what_the_readme_says():
    by = {p.stem: load_options(p) for p in FILES}
    assert by["paper-objective"].objective == "paper" and by["paper-objective"].solver.method == "ipopt"
    assert by["paper-bfgs"].solver.method == "bfgs" and by["paper-bfgs"].solver.time_cap_s == 600
    assert by["limited-memory"].solver.hessian == "limited-memory"
    assert by["gauss-newton"].solver.hessian == "gauss-newton"
    assert by["exact-hessian"].solver.hessian == "exact" and by["exact-hessian"].first_hessian == "exact"
    assert by["fine-grid"].transcription.points_per_span == 3
    assert by["fine-grid"].transcription.knot_spacing_s == 0.04
    assert by["slow-and-steady"].transcription.duration_bounds == (0.8, 2.0)
