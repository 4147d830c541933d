import numpy as np
import pytest

from ocp.errors import MotionError
from ocp.convert.options import TranscriptionOptions
from ocp.motion.bspline import BSplineBasis, fit_trajectory


def test_basis_partition_of_unity_and_clamping():
    b = BSplineBasis(5)
    s = np.linspace(0, 1, 37)
    M = b.matrix(s)
    assert M.shape == (37, 8)
    assert np.allclose(M.sum(axis=1), 1.0)
    assert np.allclose(M[0], np.eye(8)[0]) and np.allclose(M[-1], np.eye(8)[-1])
    assert np.allclose(b.matrix(s, 1).sum(axis=1), 0.0, atol=1e-12)


def test_gauss_points_integrate_cubics_exactly():
    b = BSplineBasis(4)
    s, w = b.collocation(2)
    assert len(s) == 8 and np.all(np.diff(s) > 0)
    assert w.sum() == pytest.approx(1.0)
    assert np.dot(w, s**3) == pytest.approx(0.25)


def test_fit_recovers_derivatives_of_a_smooth_motion():
    t = np.linspace(0.2, 1.4, 121)
    y = np.column_stack([np.sin(3 * t), 0.1 * t**2])
    tr = fit_trajectory(t, y, ["a", "b"], rotational=[True, False])
    tt = np.linspace(0.3, 1.3, 11)
    assert np.max(np.abs(tr.q(tt)[:, 0] - np.sin(3 * tt))) < np.radians(0.25)
    assert np.max(np.abs(tr.qd(tt)[:, 0] - 3 * np.cos(3 * tt))) < 0.05  # 1.7 % of the peak speed
    assert np.max(np.abs(tr.qdd(tt)[:, 1] - 0.2)) < 1e-6
    assert tr.basis.n_spans < 30  # chosen from content, not one per frame


def test_fit_unwraps_angles_and_rejects_nan():
    t = np.linspace(0, 1, 50)
    ang = np.angle(np.exp(1j * (4 * t)))  # wraps at pi
    tr = fit_trajectory(t, ang[:, None], ["r"], n_spans=10)
    assert np.max(np.abs(np.diff(tr.q(t)[:, 0]))) < 0.2
    bad = np.sin(t)[:, None].copy()
    bad[20] = np.nan
    with pytest.raises(MotionError, match="t = 0.40"):
        fit_trajectory(t, bad, ["x"])


def test_the_transcription_spline_is_a_6_hz_low_pass():
    """The capture's smoothing (docs/real_captures.md): the least-squares
    cubic B-spline at the default 0.08 s knot spacing passes 5 Hz, halves
    about 6.5 Hz (−3 dB near 6.2 Hz) and stops 8 Hz."""
    spacing = TranscriptionOptions().knot_spacing_s
    t = np.arange(0.0, 4.0 + 1e-9, 1 / 120)
    inner = (t > 0.5) & (t < 3.5)

    def gain(f):
        amps = []
        for ph in np.linspace(0.0, np.pi, 5):
            sp = fit_trajectory(t, np.sin(2 * np.pi * f * t + ph)[:, None], ["x"], rotational=[False],
                                n_spans=int(round(4.0 / spacing)))
            amps.append(np.std(np.asarray(sp.q(t[inner])).ravel()) * np.sqrt(2))
        return float(np.mean(amps))
    assert gain(4.0) > 0.99 and gain(5.0) > 0.95
    assert 0.7 < gain(6.0) < 0.9 and 0.5 < gain(6.5) < 0.7
    assert gain(8.0) < 0.15


@pytest.mark.parametrize("spans,degree", [(1, 3), (5, 3), (17, 3), (4, 1), (6, 2), (7, 5)])
def test_basis_matches_scipys_bspline_with_every_derivative(spans, degree):
    """The basis is ocp's own Cox–de Boor (no scipy.interpolate on a
    conversion's start-up); SciPy's BSpline is the reference, at random
    points, on every knot and at both ends, for every derivative."""
    from scipy.interpolate import BSpline
    b = BSplineBasis(spans, degree)
    s = np.concatenate([np.random.default_rng(spans).uniform(0, 1, 100), np.linspace(0, 1, spans + 1)])
    for d in range(degree + 2):
        ref = BSpline(b.knots, np.eye(b.n_coefficients), degree, extrapolate=False)
        expected = ref.derivative(d)(s) if 0 < d <= degree else ref(s) if d == 0 else np.zeros((s.size, b.n_coefficients))
        expected[np.isnan(expected)] = 0.0
        got = b.matrix(s, d)
        assert got.shape == expected.shape
        assert np.abs(got - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max())
