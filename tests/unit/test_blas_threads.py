"""BLAS threads: ocp's programs and IPOPT solves run one BLAS thread unless
the user's environment sets a count (see ocp/blas_threads.py)."""
import os
import subprocess
import sys

import pytest

from ocp.blas_threads import casadi_blas_threads

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ENV = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")


def _cpus() -> int:
    # OpenBLAS counts the CPUs this process may run on, not the machine's.
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _child(code: str, **env_update) -> list[str]:
    env = {k: v for k, v in os.environ.items() if k not in ENV}
    env.update(env_update)
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True,
                         check=True)
    return out.stdout.split()


bundled = pytest.mark.skipif(casadi_blas_threads() is None, reason="this CasADi build has no bundled OpenBLAS")
multicore = pytest.mark.skipif(_cpus() < 2, reason="one CPU: OpenBLAS starts one thread anyway")

CLI = """
import os
import ocp.cli.main
from ocp.blas_threads import casadi_blas_threads, pin_casadi_blas
print(os.environ.get("OPENBLAS_NUM_THREADS"), os.environ.get("OMP_NUM_THREADS"), pin_casadi_blas(),
      casadi_blas_threads())
"""


@bundled
def test_the_cli_pins_both_openblas_to_one_thread():
    assert _child(CLI) == ["1", "1", "True", "1"]


@bundled
@multicore
@pytest.mark.parametrize("name", ENV)
def test_a_users_thread_count_is_respected(name):
    env, omp, pinned, threads = _child(CLI, **{name: "2"})
    assert pinned == "False"
    assert threads == "2"
    # Nothing was set over the user's choice.
    assert (env, omp) == {"OPENBLAS_NUM_THREADS": ("2", "None"), "GOTO_NUM_THREADS": ("None", "None"),
                          "OMP_NUM_THREADS": ("None", "2")}[name]


def test_blank_or_zero_counts_as_unset(monkeypatch):
    from ocp.blas_threads import user_threads
    for name in ENV:
        monkeypatch.delenv(name, raising=False)
    assert user_threads() is None
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", " ")
    monkeypatch.setenv("OMP_NUM_THREADS", "0")
    assert user_threads() is None
    monkeypatch.setenv("GOTO_NUM_THREADS", "3")
    assert user_threads() == 3
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")   # read first, as OpenBLAS does
    assert user_threads() == 2


SOLVER = """
import casadi
from ocp.blas_threads import casadi_blas_threads
if {plugin_first}:
    casadi.load_nlpsol("ipopt")      # the library MUMPS uses is already mapped
from ocp.convert.ipopt import IpoptSolver
from ocp.convert.transcription import BSplineCollocation
from tests.convert.test_known_cases import pendulum_problem, swing
before = casadi_blas_threads()
IpoptSolver(BSplineCollocation(pendulum_problem(swing, 1.0, n_spans=4)))
copies = sorted({{l.split()[-1] for l in open("/proc/self/maps") if "libcasadi-tp-openblas" in l}})
print(before, casadi_blas_threads(), len(copies))
"""


@bundled
@multicore
@pytest.mark.skipif(not os.path.exists("/proc/self/maps"), reason="needs Linux's /proc to count loaded copies")
@pytest.mark.parametrize("plugin_first", [False, True])
def test_building_an_ipopt_solver_pins_the_openblas_mumps_uses(plugin_first):
    # A plain process (not the CLI): OpenBLAS starts a thread per CPU, and
    # the solver brings the one copy IPOPT's MUMPS uses down to one.
    before, after, copies = map(int, _child(SOLVER.format(plugin_first=plugin_first)))
    assert before > 1
    assert after == 1
    assert copies == 1
