"""Fuzzing the model readers through ``ocp model info``: OpenSim .osim (seeds
arm26 and Moco's 2D gait model from ../shared/data, read in place) and the
native .json (the project's default model)."""
from __future__ import annotations

import re

import pytest
from hypothesis import given

from tests.conftest import PROJECT, shared_file
from tests.fuzz.harness import FUZZ, check_cli, generated, mutated


def _arm26() -> bytes:
    return shared_file("data", "opensim-models", "models", "arm26.osim").read_bytes()


def _gait2d() -> bytes:
    return shared_file("data", "opensim-core", "moco_example2DWalking", "2D_gait.osim").read_bytes()


def _native() -> bytes:
    return (PROJECT / "models" / "default.json").read_bytes()


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz_models")


def _info(folder, name, data, must_fail=False):
    path = folder / name
    path.write_bytes(data)
    return check_cli(path, "model", "info", path, must_fail=must_fail)


def test_the_seeds_are_read(folder):
    assert _info(folder, "arm26.osim", _arm26()) == 0
    assert _info(folder, "gait2d.osim", _gait2d()) == 0
    assert _info(folder, "default.json", _native()) == 0


@pytest.mark.parametrize("name", ["empty.osim", "empty.json"])
def test_an_empty_file(folder, name):
    _info(folder, name, b"", must_fail=True)


@pytest.mark.parametrize("name", ["dir.osim", "dir.json"])
def test_a_folder_given_as_the_file(folder, name):
    path = folder / name
    path.mkdir(exist_ok=True)
    check_cli(path, "model", "info", path, must_fail=True)


def _section_ends(seed: bytes) -> list[int]:
    """The end of every element directly below <Model> and of every object
    in its sets: each a place where a file can be cut between sections."""
    out = []
    for m in re.finditer(rb"</(\w+)>", seed):
        out.append(m.end())
    return out


# every 7th closing tag of arm26 (all its set objects and more), every 21st of gait2d
# (its 18 muscles repeat one another's sections), each a malformed document
@pytest.mark.parametrize("seed,stride", [(_arm26, 7), (_gait2d, 21)], ids=["arm26", "gait2d"])
def test_osim_cut_at_every_section_boundary(folder, seed, stride):
    data = seed()
    ends = [e for e in _section_ends(data) if e < len(data) - 30]
    assert len(ends) > 100
    for at in ends[::stride] + [ends[-1]]:
        _info(folder, "cut.osim", data[:at], must_fail=True)


def test_native_cut_at_every_top_level_key(folder):
    data = _native()
    for m in re.finditer(rb'\n  "(\w+)":', data):
        _info(folder, "cut.json", data[:m.start()], must_fail=True)


@pytest.mark.parametrize("value", [b"NaN", b"-1e308", b"1e999", b"inf", b"-0", b"0", b"x"])
def test_every_muscle_parameter_replaced(folder, value):
    """Each Hill parameter of every arm26 muscle set to a bad value at once."""
    data = re.sub(rb"<(max_isometric_force|optimal_fiber_length|tendon_slack_length|"
                  rb"max_contraction_velocity)>[^<]*<", rb"<\1>" + value + rb"<", _arm26())
    _info(folder, "bad.osim", data, must_fail=True)


def test_huge_masses_and_inertias(folder):
    data = re.sub(rb"<(mass|inertia)>([^<]*)<",
                  lambda m: b"<" + m.group(1) + b">" + re.sub(rb"[-\d.e]+", b"1e300", m.group(2)) + b"<",
                  _arm26())
    _info(folder, "huge.osim", data)


@FUZZ
@given(data=mutated(_arm26()))
def test_fuzz_osim(tmp_path_factory, data):
    _info(generated(tmp_path_factory, "models"), "fuzz.osim", data)


@FUZZ
@given(data=mutated(_native()))
def test_fuzz_native(tmp_path_factory, data):
    _info(generated(tmp_path_factory, "models"), "fuzz.json", data)
