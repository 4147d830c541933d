"""Shared test fixtures.

Tests that read public data or OpenSim reference outputs get them from
``../shared`` (never copied into the project).  When that folder is missing
they skip -- unless ``OCP_REQUIRE_SHARED=1`` (set by ``.ci/run``), in which case
they fail, so CI can never pass by skipping the comparisons that matter.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

# pytest-xdist runs two workers side by side on two cores: each converts on one
# thread (ocp/convert/assembly.py reads OCP_THREADS when ocp is imported, after
# this file), and the commands the tests start inherit it.
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("OCP_THREADS", "1")

PROJECT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("OCP_SHARED", PROJECT.parent / "shared"))


def _need(path: Path) -> Path:
    if path.exists():
        return path
    msg = f"needs {path} (the shared data folder beside the project)"
    if os.environ.get("OCP_REQUIRE_SHARED") == "1":
        pytest.fail(msg + " and OCP_REQUIRE_SHARED=1")
    pytest.skip(msg)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    return _need(SHARED / "data")


@pytest.fixture(scope="session")
def shared_reference() -> Path:
    return _need(SHARED / "reference")


def shared_file(*parts: str) -> Path:
    """Path to a file under ../shared, failing or skipping as above."""
    return _need(SHARED.joinpath(*parts))
