"""The benchmark harness's own logic (make bench is not run in CI): how
speed-ups to "the same J" are computed, including the lower bound when the
baseline never gets there and the rule that an iterate counts only with its
feet on their footprints."""
from __future__ import annotations

import numpy as np
import pytest

from bench import fit_exponent, table
from bench.bench_solvers import KINEMATIC_TOL, METHODS, _compare, _options, time_to


def _run(history, J_final, solve_s, drift_at=None):
    """One run as _solve_method makes it; rows (t, f, J, x) where x is the
    row index, and ``drift_at`` maps row index → foot drift (default 0)."""
    rows = [(t, J, J, i) for i, (t, J) in enumerate(history)]
    drift = (lambda x: (drift_at or {}).get(x, 0.0))
    return {"J_scaled": J_final, "solve_s": solve_s, "footprint_drift_max_m": 0.0,
            "_history": rows, "_drift": drift}


def _method(*args, **kw):
    """A method run once."""
    return [_run(*args, **kw)]


def test_speedup_to_the_same_J():
    res = {"exact": _method([(1.0, 1e-6), (2.0, 1e-9)], 1e-9, 2.0),
           "bfgs": _method([(10.0, 1e-6), (100.0, 1.005e-9)], 1.005e-9, 300.0)}
    c = _compare(res, "exact", ("bfgs",))
    assert c["J_best_scaled"] == 1e-9
    assert c["speedups"]["bfgs_J"] == {"ratio": pytest.approx(50.0), "relation": "="}
    assert c["meets_target_50x"] is True


def test_a_baseline_that_never_gets_there_gives_a_lower_bound():
    res = {"exact": _method([(1.0, 1e-6), (4.0, 1e-9)], 1e-9, 4.0),
           "bfgs": _method([(10.0, 1e-6), (290.0, 1e-8)], 1e-8, 300.0)}
    c = _compare(res, "exact", ("bfgs",))
    assert c["speedups"]["bfgs_J"] == {"ratio": pytest.approx(75.0), "relation": "≥"}
    assert c["t_to_s"]["bfgs"]["J"] is None


def test_an_iterate_with_the_feet_off_their_footprints_does_not_count():
    # BFGS touches the target J at t = 20 with a foot 1 mm off, then at t = 150 on it.
    res = {"exact": _method([(1.0, 1e-6), (3.0, 1e-9)], 1e-9, 3.0),
           "bfgs": _method([(20.0, 1e-9), (150.0, 1e-9)], 1e-9, 300.0, drift_at={0: 1e-3})}
    c = _compare(res, "exact", ("bfgs",))
    assert c["t_to_s"]["bfgs"]["J"] == 150.0
    assert c["t_to_s"]["bfgs"]["J_feet_anywhere"] == 20.0
    assert c["speedups"]["bfgs_J"]["ratio"] == pytest.approx(50.0)
    assert 1e-3 > KINEMATIC_TOL


def test_the_exact_method_slower_is_reported_as_a_ratio_below_one():
    res = {"exact": _method([(10.0, 1e-9)], 1e-9, 10.0), "bfgs": _method([(5.0, 1e-9)], 1e-9, 5.0)}
    c = _compare(res, "exact", ("bfgs",))
    assert c["speedups"]["bfgs_J"]["ratio"] == pytest.approx(0.5) and c["meets_target_50x"] is False


def test_the_median_of_the_repeats_is_compared():
    # Exact: 1, 2, 9 s to the target (median 2); BFGS: 90, 100, 400 s (median 100).
    ex = [_run([(t, 1e-9)], 1e-9, t) for t in (9.0, 1.0, 2.0)]
    bf = [_run([(t, 1e-9)], 1e-9, t) for t in (400.0, 90.0, 100.0)]
    c = _compare({"exact": ex, "bfgs": bf}, "exact", ("bfgs",))
    assert c["t_to_s"]["exact"]["J"] == 2.0 and c["t_to_s"]["bfgs"]["J"] == 100.0
    assert c["speedups"]["bfgs_J"] == {"ratio": pytest.approx(50.0), "relation": "="}
    # Two of three BFGS runs never get there: the median is a lower bound.
    bf = [_run([(90.0, 1e-9)], 1e-9, 90.0), _run([(1.0, 1e-6)], 1e-6, 300.0), _run([(1.0, 1e-6)], 1e-6, 310.0)]
    c = _compare({"exact": ex, "bfgs": bf}, "exact", ("bfgs",))
    assert c["speedups"]["bfgs_J"] == {"ratio": pytest.approx(150.0), "relation": "≥"}
    assert c["t_to_s"]["bfgs"]["J"] is None


def test_a_final_J_with_the_feet_off_is_not_the_target():
    # IPOPT ends at a lower J with a foot 1 mm off its footprint: the best J
    # counted is BFGS's, which IPOPT (feet held) never reaches.
    ex = _method([(1.0, 1e-6), (2.0, 1e-9)], 1e-9, 2.0, drift_at={1: 1e-3})
    ex[0]["footprint_drift_max_m"] = 1e-3
    bf = _method([(50.0, 1e-8)], 1e-8, 50.0)
    c = _compare({"exact": ex, "bfgs": bf}, "exact", ("bfgs",))
    assert c["J_best_scaled"] == 1e-8
    assert c["t_to_s"]["exact"]["J"] is None
    assert c["speedups"]["bfgs_J"]["ratio"] is None and c["meets_target_50x"] is False


def test_time_to_and_helpers():
    rows = [(0.5, 3.0, 2.0), (1.5, 1.0, 0.5)]
    assert time_to(rows, 1.0, 1) == 1.5 and time_to(rows, 2.0, 2) == 0.5 and time_to(rows, 0.1, 2) is None
    n = np.array([25, 50, 100, 200])
    assert fit_exponent(n, 0.01 * n) == pytest.approx(1.0)
    assert fit_exponent(n, 1e-4 * n ** 2) == pytest.approx(2.0)
    text = table(["a", "b"], [[1.23456, None], [True, 1e-7]])
    assert "1.235" in text and "—" in text and "yes" in text and "1.000e-07" in text


def test_activation_rms_against_a_peer():
    from types import SimpleNamespace
    from bench.bench_peers import activation_rms
    # ocp: a(t) = t for muscle "m1", 0.5 for "m2", on t = 0, 0.5, 1 (linear
    # interpolation is exact); the peer at t = 0.25, 0.75 and 2 (outside
    # ocp's window: not compared), with m1 off by +0.1 and -0.1 and m2 exact;
    # "m3" exists only in the peer.
    sol = SimpleNamespace(t=np.array([0.0, 0.5, 1.0]), muscles=("m1", "m2"),
                          activations=np.array([[0.0, 0.5], [0.5, 0.5], [1.0, 0.5]]))
    peer = {"times": [0.25, 0.75, 2.0], "muscles": ["m3", "m2", "m1"],
            "activations": [[9.0, 0.5, 0.35], [9.0, 0.5, 0.65], [9.0, 0.5, 7.0]]}
    r = activation_rms(sol, peer)
    assert r["muscles_compared"] == 2 and r["times_compared"] == 2
    assert r["per_muscle_max"] == pytest.approx(0.1) and r["worst_muscle"] == "m1"
    assert r["rms"] == pytest.approx(np.sqrt(0.02 / 4))


@pytest.mark.parametrize("method", sorted(METHODS))
def test_every_compared_method_has_valid_options(method):
    """The options each method runs with pass the option ranges (a BFGS
    capped at 10⁶ iterations once broke the whole comparison)."""
    options = _options(method, 60.0)
    assert options.objective == METHODS[method][1] and options.solver.time_cap_s == 60.0


@pytest.mark.parametrize("activation_dynamics", [True, False])
def test_the_peer_bench_gives_ocp_inverse_options_it_accepts(tmp_path, monkeypatch, activation_dynamics):
    """The command line the peer bench runs ``ocp inverse`` with: every
    ``--options`` file it names loads (an empty one, written for Static
    Optimization, once stopped the whole section)."""
    from bench import bench_peers
    from ocp.convert.options import load_options

    seen = []

    def record(cmd, *args, **kwargs):
        seen.append(cmd)
        raise RuntimeError("recorded")

    monkeypatch.setattr(bench_peers, "_run", record)
    with pytest.raises(RuntimeError, match="recorded"):
        bench_peers._ocp(58, activation_dynamics, tmp_path / "out")
    cmd = seen[0]
    assert cmd[1:4] == ["-m", "ocp", "inverse"]
    files = [cmd[i + 1] for i, a in enumerate(cmd) if a == "--options"]
    assert len(files) == int(activation_dynamics)
    for f in files:
        assert load_options(f).muscles.activation_dynamics == "first-order"
