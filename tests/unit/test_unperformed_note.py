"""A conversion the body does not perform is said so (ocp.study.record):
IPOPT called a gravity of 1e5 m/s² converged, τ_ext RMS 34 694 N·m, and the
run's folder said nothing."""
from ocp.study.record import unperformed_note


def test_a_motion_the_body_does_not_perform_gets_a_note():
    assert unperformed_note({"tau_ext_rms": 0.02, "balance_residual_rms": 1e-4}) is None
    note = unperformed_note({"tau_ext_rms": 34694.0, "balance_residual_rms": 0.01})
    assert "does not perform" in note and "τ_ext RMS 3.47e+04 N·m" in note and "\n" not in note
    assert "balance residual RMS 0.5" in unperformed_note({"tau_ext_rms": 0.0, "balance_residual_rms": 0.5})
    assert "not computable" in unperformed_note({"tau_ext_rms": None, "balance_residual_rms": 0.0})
