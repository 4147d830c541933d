"""The compiled-function cache (ocp.numerics.compiled): a compiled function
computes what CasADi's virtual machine computes, is compiled once and loaded
after, gets a new entry when its content changes, and a missing or failing
compiler is one clear error."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ocp.errors import OcpError
from ocp.numerics import compiled

PROJECT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None,
                                reason="no C compiler")


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("CC", raising=False)
    compiled.compiler.cache_clear()
    yield tmp_path / "cache"
    compiled.compiler.cache_clear()


def _fn(k: float = 2.0) -> ca.Function:
    x = ca.SX.sym("x", 3)
    y = ca.vertcat(ca.sin(x[0]) * x[1] ** k, ca.exp(-x[2]) + x[0] * x[1], ca.sqrt(1 + x[2] ** 2))
    return ca.Function("block", [x], [y, ca.jacobian(y, x)])


def test_a_compiled_function_computes_what_the_virtual_machine_does(cache):
    fn = _fn()
    done = compiled.compile_function(fn)
    assert done.compile_s > 0 and not done.cached
    assert done.path.parent == cache and done.path.exists()
    for x in np.random.default_rng(1).uniform(-2, 2, (20, 3)):
        for a, b in zip(fn(x), done.function(x)):
            np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-14, atol=1e-15)


def test_the_second_time_it_is_loaded_from_the_cache_and_a_change_gets_its_own_entry(cache):
    first = compiled.compile_function(_fn())
    again = compiled.compile_function(_fn())
    assert again.cached and again.path == first.path
    other = compiled.compile_function(_fn(3.0))
    assert not other.cached and other.path != first.path
    # nothing half-written is left behind: only the two libraries
    assert sorted(p.name for p in cache.iterdir()) == sorted([first.path.name, other.path.name])
    np.testing.assert_allclose(np.asarray(other.function([0.5, 2.0, 0.0])[0]).ravel()[0],
                               np.sin(0.5) * 8.0, rtol=1e-14)


def test_no_compiler_is_one_clear_error(monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.raises(OcpError, match="needs a C compiler"):
        compiled.compile_function(_fn())


def test_a_compiler_that_fails_is_named_with_its_complaint(tmp_path, monkeypatch):
    bad = tmp_path / "cc"
    bad.write_text("#!/bin/sh\n[ \"$1\" = --version ] && { echo 'bad cc 1.0'; exit 0; }\n"
                   "echo 'error: out of disk' >&2\nexit 1\n")
    bad.chmod(0o755)
    monkeypatch.setenv("CC", str(bad))
    with pytest.raises(OcpError, match="could not compile block: error: out of disk"):
        compiled.compile_function(_fn())
    assert not any(p.suffix == ".so" for p in (tmp_path / "cache").iterdir())


def test_the_cache_folder_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.delenv("OCP_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert compiled.cache_dir() == tmp_path / "xdg" / "ocp" / "compiled"


def test_an_unwritable_cache_is_one_clear_error(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("OCP_CACHE_DIR", str(blocker / "cache"))
    with pytest.raises(OcpError, match="cannot write the compiled-function cache.*OCP_CACHE_DIR"):
        compiled.compile_function(_fn())


def test_a_damaged_entry_is_compiled_again(cache):
    # The entry comes from another process: this one must not have loaded
    # the library before (a loaded library stays mapped under its name).
    code = ("import sys; sys.path.insert(0, %r); from tests.unit.test_compiled import _fn; "
            "from ocp.numerics.compiled import compile_function; print(compile_function(_fn()).path)"
            % str(PROJECT))
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          env=dict(os.environ, OCP_CACHE_DIR=str(cache)), cwd=PROJECT)
    path = Path(done.stdout.strip())
    path.write_bytes(b"truncated")
    again = compiled.compile_function(_fn())
    assert not again.cached and again.path == path
    np.testing.assert_allclose(np.asarray(again.function([0.5, 2.0, 0.0])[0]).ravel()[0], np.sin(0.5) * 4.0,
                               rtol=1e-14)


def test_a_derived_function_is_keyed_by_what_determines_it_and_a_hit_builds_nothing(cache):
    """compile_derived: the first call builds and compiles; the same key
    loads the library without calling the builder; another key is another
    entry."""
    built = []

    def build(k=2.0):
        built.append(k)
        return _fn(k)
    first = compiled.compile_derived("block", b"k=2", build)
    assert built == [2.0] and not first.cached and first.path.parent == cache
    again = compiled.compile_derived("block", b"k=2", lambda: pytest.fail("built on a cache hit"))
    assert again.cached and again.path == first.path
    other = compiled.compile_derived("block", b"k=3", lambda: build(3.0))
    assert built == [2.0, 3.0] and other.path != first.path
    assert sorted(p.name for p in cache.iterdir()) == sorted([first.path.name, other.path.name])
    x = [0.5, 2.0, 0.0]
    for a, b in zip(_fn(3.0)(x), other.function(x)):
        np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-14, atol=1e-15)
    with pytest.raises(ValueError, match="built 'block' for the cache entry 'other'"):
        compiled.compile_derived("other", b"k=2", build)
