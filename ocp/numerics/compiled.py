"""Point functions compiled to machine code, cached on disk under a key of their content.

CasADi's virtual machine evaluates an SX function one instruction at a time;
the same function as C, compiled, runs several times faster — for the
constraint Jacobian of one point of the default model 3 × faster at -O0
(measured in docs/compiled.md).  Compiling costs seconds to minutes, so the
library is written once per distinct function, under a key that also holds
the compiler's identity, its flags and CasADi's version:

* :func:`compile_function` keys a function by its serialized content;
* :func:`compile_derived` keys a function by what determines it (a derivative
  block: the function it is derived from, serialized, and how), so a later
  run loads the library without building the block at all — building the
  default model's Jacobian block symbolically and generating its C code cost
  more than the compiled block saves a single solve.

A changed model, motion fit, option or CasADi gives a new entry and an
unchanged one is loaded, by later runs and by every repetition of a series
alike.

The cache lives in ``$OCP_CACHE_DIR`` when set, else
``$XDG_CACHE_HOME/ocp/compiled`` (``~/.cache/ocp/compiled``).  Entries are
written under a temporary name and renamed into place, so processes that
compile the same function at once (a sweep's workers) never load a
half-written library; any entry may be deleted at any time.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable

import casadi as ca

from ..errors import OcpError

# -O0: gcc's optimisation passes cost far more than they give on CasADi's
# straight-line code (the Jacobian block: -O0 10 s for 3.1 ×, -Og 28 s for
# 3.5 ×; docs/compiled.md).
FLAGS = ("-O0", "-shared", "-fPIC")
COMPILE_TIMEOUT_S = 3600


def cache_dir() -> Path:
    env = os.environ.get("OCP_CACHE_DIR", "").strip()
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    return (Path(xdg).expanduser() if xdg else Path.home() / ".cache") / "ocp" / "compiled"


@lru_cache(maxsize=None)
def compiler() -> tuple[str, str]:
    """The C compiler (``$CC``, else gcc, else cc) and its version line."""
    cc = os.environ.get("CC", "").strip() or shutil.which("gcc") or shutil.which("cc")
    if not cc or not shutil.which(cc):
        raise OcpError("solver.compiled needs a C compiler (gcc or cc on the PATH, or $CC); "
                       "none was found — set compiled: false")
    out = subprocess.run([cc, "--version"], capture_output=True, text=True, check=False)
    return cc, (out.stdout.splitlines() or [""])[0]


@dataclass(frozen=True)
class Compiled:
    """A compiled function, and what it cost: ``compile_s`` is 0 when the
    library came from the cache."""
    function: ca.Function
    path: Path
    compile_s: float

    @property
    def cached(self) -> bool:
        return self.compile_s == 0.0


def _source(fn: ca.Function, workdir: Path) -> Path:
    gen = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": False})
    gen.add(fn)
    gen.generate(f"{workdir}{os.sep}")
    return workdir / f"{fn.name()}.c"


def key_of(content: bytes, cc_version: str) -> str:
    h = hashlib.sha256()
    for part in (content, cc_version.encode(), " ".join(FLAGS).encode(), ca.__version__.encode()):
        h.update(part)
        h.update(b"\0")
    return h.hexdigest()


def compile_function(fn: ca.Function) -> Compiled:
    """``fn`` as a compiled CasADi Function with the same inputs and outputs,
    from the cache or compiled into it, keyed by its serialized content."""
    return compile_derived(fn.name(), fn.serialize().encode(), lambda: fn)


def compile_derived(name: str, determined_by: bytes, build: Callable[[], ca.Function]) -> Compiled:
    """The function ``build()`` makes (named ``name``), compiled, from the
    cache under a key of ``determined_by`` — everything its content depends
    on — or built, compiled and stored there; a hit never calls ``build``.
    A compiler that fails is an error naming the function and the
    compiler's first line of complaint."""
    cc, version = compiler()
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        lib = folder / f"{name}-{key_of(determined_by, version)[:24]}.so"
        return _compile_into(name, lib, build, cc)
    except OSError as exc:
        raise OcpError(f"cannot write the compiled-function cache ({exc.strerror or exc}); set "
                       "OCP_CACHE_DIR to a writable folder, or solver.compiled: false", source=folder) from None


def _compile_into(name: str, lib: Path, build, cc: str) -> Compiled:
    seconds = 0.0
    if not lib.exists():
        fn = build()
        if fn.name() != name:
            raise ValueError(f"built {fn.name()!r} for the cache entry {name!r}")
        with tempfile.TemporaryDirectory(prefix=".ocp-cc-", dir=lib.parent) as tmp:
            src = _source(fn, Path(tmp))
            part = Path(tmp) / lib.name
            t0 = time.perf_counter()
            try:
                done = subprocess.run([cc, *FLAGS, str(src), "-o", str(part), "-lm"], capture_output=True,
                                      text=True, check=False, timeout=COMPILE_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                raise OcpError(f"compiling {name} took over {COMPILE_TIMEOUT_S} s; set "
                               "solver.compiled: false", source=cc) from None
            if done.returncode != 0:
                first = next((ln for ln in done.stderr.splitlines() if ln.strip()), "no message")
                raise OcpError(f"could not compile {name}: {first}", source=cc)
            seconds = time.perf_counter() - t0
            os.replace(part, lib)
    try:
        return Compiled(ca.external(name, str(lib)), lib, seconds)
    except RuntimeError:
        if seconds:
            raise OcpError(f"the compiled {name} does not load", source=lib) from None
        lib.unlink(missing_ok=True)      # a damaged entry: compile it again
        return _compile_into(name, lib, build, cc)
