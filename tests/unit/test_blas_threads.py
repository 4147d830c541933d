"""BLAS threads: ocp's programs and IPOPT solves run one BLAS thread unless
the user's environment asks for more (see ocp/blas_threads.py)."""
import os
import subprocess
import sys

import pytest

from ocp.blas_threads import casadi_blas_threads

CHILD = """
import os
import ocp.cli.main
from ocp.blas_threads import casadi_blas_threads, pin_casadi_blas
print(os.environ["OPENBLAS_NUM_THREADS"], os.environ["OMP_NUM_THREADS"], pin_casadi_blas(), casadi_blas_threads())
"""


def _child(env_update):
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    env.update(env_update)
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, check=True)
    return out.stdout.split()


bundled = pytest.mark.skipif(casadi_blas_threads() is None, reason="this CasADi build has no bundled OpenBLAS")


@bundled
def test_the_cli_pins_both_openblas_to_one_thread():
    assert _child({}) == ["1", "1", "True", "1"]


@bundled
def test_a_users_thread_count_is_respected():
    env, omp, pinned, threads = _child({"OPENBLAS_NUM_THREADS": "2"})
    assert (env, omp, pinned) == ("2", "1", "False")
    assert threads == "2"


SOLVER_CHILD = """
from ocp.blas_threads import casadi_blas_threads
from ocp.convert.ipopt import IpoptSolver
from ocp.convert.transcription import BSplineCollocation
from tests.convert.test_known_cases import pendulum_problem, swing
before = casadi_blas_threads()
IpoptSolver(BSplineCollocation(pendulum_problem(swing, 1.0, n_spans=4)))
print(before, casadi_blas_threads())
"""


@bundled
@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: OpenBLAS starts one thread anyway")
def test_building_an_ipopt_solver_pins_casadis_openblas():
    # A plain process (not the CLI): OpenBLAS starts a thread per core, and
    # the solver brings it down to one.
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    out = subprocess.run([sys.executable, "-c", SOLVER_CHILD], env=env, cwd=root,
                         capture_output=True, text=True, check=True)
    before, after = map(int, out.stdout.split())
    assert before > 1
    assert after == 1
