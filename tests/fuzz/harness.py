"""What every fuzz test shares: seeds cut from real files, mutations, and the
property a reader must keep on any input.

The property: reading a mutated file either succeeds (exit 0, nothing on
stderr) or ends with exactly one ``ocp`` error line naming the file, exit 2;
never a traceback, a warning, another exit code, or a file written.
Mutations that are invalid by construction (empty, a folder, random bytes,
a cut inside a section that must be complete) must end in the error.

Hypothesis runs derandomized (a fixed seed), without its example database,
so that CI is deterministic.  ``make test`` runs :data:`EXAMPLES` examples
per property (30: the fuzz files were a third of the suite's time at 100);
``make fuzz`` runs them with ``OCP_FUZZ_EXAMPLES=300``.
"""
from __future__ import annotations

import contextlib
import gc
import io
import os
import re
import warnings
from pathlib import Path

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from ocp.cli.main import main
from ocp.errors import OcpError

#: Examples per property (``OCP_FUZZ_EXAMPLES``, default 30).
_examples = os.environ.get("OCP_FUZZ_EXAMPLES", "").strip()
EXAMPLES = int(_examples) if _examples.isdigit() and int(_examples) > 0 else 30

FUZZ = settings(derandomize=True, database=None, deadline=None, max_examples=EXAMPLES,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

#: What a number may become.
BAD_NUMBERS = ("nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e308", "-1e308", "1e999",
               "9" * 40, "", "0", "-0", "x", "1.2.3", "0x10", "--1")

_NUMBER = re.compile(rb"(?<![A-Za-z_\d.])[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


def generated(tmp_path_factory, name: str) -> Path:
    """One folder per test file for the generated inputs, shared by all its
    examples (a tmp_path per Hypothesis example would cost a folder each)."""
    folder = tmp_path_factory.getbasetemp() / f"fuzz_{name}_generated"
    folder.mkdir(exist_ok=True)
    return folder


def snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = os.path.join(root, name)
            st_ = os.lstat(p)
            out[p] = (st_.st_size, st_.st_mtime_ns)
    return out


def run_cli(*argv) -> tuple[int, str, str, list[str]]:
    """``ocp *argv`` in this process: (exit code, stdout, stderr, warnings)."""
    out, err = io.StringIO(), io.StringIO()
    # Garbage of earlier tests (an unclosed file's ResourceWarning) is
    # collected before, the command's own at the end, inside the capture.
    gc.collect()
    with warnings.catch_warnings(record=True) as caught, \
            contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        warnings.simplefilter("always")
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as exc:   # argparse
            rc = exc.code
        gc.collect()
    return rc, out.getvalue(), err.getvalue(), [str(w.message) for w in caught]


def check_cli(path: Path, *argv, must_fail: bool = False) -> int:
    """Run the command on ``path`` and assert the property; returns the exit code."""
    folder = path.parent
    before = snapshot(folder)
    rc, out, err, caught = run_cli(*argv)
    assert caught == [], caught
    assert "Traceback" not in err
    if rc == 0:
        assert not must_fail, f"accepted an invalid file: {out[:300]}"
        assert err == "" and out
    else:
        assert rc == 2, (rc, err)
        lines = err.splitlines()
        assert len(lines) == 1, err
        assert lines[0].startswith("ocp: error: "), err
        assert out == ""
    assert snapshot(folder) == before        # nothing written
    return rc


def check_call(fn, path: Path, *, must_fail: bool = False):
    """A library reader on ``path``: returns, or raises one OcpError line
    (exit code 2) naming the file."""
    folder = path.parent
    before = snapshot(folder)
    gc.collect()                     # earlier tests' garbage, outside the capture
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            fn(path)
            failed = None
        except OcpError as exc:
            failed = exc
        gc.collect()                 # the reader's own, inside it
    assert [str(w.message) for w in caught] == []
    if failed is None:
        assert not must_fail, "accepted an invalid file"
    else:
        line = failed.line()
        assert failed.exit_code == 2 and "\n" not in line
        assert str(path) in line or path.name in line, line
    assert snapshot(folder) == before


# ------------------------------------------------------------------ mutations
def truncate(data: bytes, at: int) -> bytes:
    return data[:at]


def line_starts(data: bytes) -> list[int]:
    """Offsets where each line starts (a cut there ends on a line boundary)."""
    return [0] + [m.end() for m in re.finditer(rb"\n", data)]


@st.composite
def mutated(draw, seed: bytes, *, columns: bool = False):
    """The seed changed in one of the ways users and tools break files."""
    kind = draw(st.sampled_from(("cut", "splice", "number", "dup_line", "drop_line", "bytes")
                                + (("swap_columns",) if columns else ())))
    if kind == "cut":
        return seed[:draw(st.integers(0, len(seed)))]
    if kind == "splice":
        i = draw(st.integers(0, len(seed)))
        j = draw(st.integers(i, min(len(seed), i + 64)))
        return seed[:i] + draw(st.binary(max_size=64)) + seed[j:]
    if kind == "number":
        spans = [m.span() for m in _NUMBER.finditer(seed[:200_000])]
        if not spans:
            return seed
        a, b = spans[draw(st.integers(0, len(spans) - 1))]
        return seed[:a] + draw(st.sampled_from(BAD_NUMBERS)).encode() + seed[b:]
    lines = seed.split(b"\n")
    k = draw(st.integers(0, max(len(lines) - 1, 0)))
    if kind == "dup_line":
        return b"\n".join(lines[:k + 1] + lines[k:])
    if kind == "drop_line":
        return b"\n".join(lines[:k] + lines[k + 1:])
    if kind == "swap_columns":
        fields = lines[k].split(b"\t")
        if len(fields) > 2:
            i, j = draw(st.integers(0, len(fields) - 1)), draw(st.integers(0, len(fields) - 1))
            fields[i], fields[j] = fields[j], fields[i]
            lines[k] = b"\t".join(fields)
        return b"\n".join(lines)
    return draw(st.binary(max_size=4096))


def huge(seed: bytes, value: bytes = b"1e300") -> bytes:
    """Every number of the seed (after its first 5 lines) replaced by ``value``."""
    lines = seed.split(b"\n")
    body = b"\n".join(lines[5:])
    return b"\n".join(lines[:5]) + b"\n" + _NUMBER.sub(value, body)
