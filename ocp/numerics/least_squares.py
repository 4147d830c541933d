"""Bounded nonlinear least squares by IPOPT with a Gauss–Newton Hessian.

For min ½‖r(x)‖² the Gauss–Newton matrix JᵀJ is a good, positive
semi-definite Hessian that costs one Jacobian — far cheaper to build than the
exact second derivatives of r, and IPOPT handles the bounds properly.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..blas_threads import pin_casadi_blas
from ..io import signals
from .interrupt import stop_callback


def solve_least_squares(r: ca.SX, x: ca.SX, x0, lbx=None, ubx=None, *, tol: float = 1e-10,
                        max_iter: int = 200) -> tuple[np.ndarray, dict]:
    n = x.numel()
    J = ca.jacobian(r, x)
    fr = ca.Function("r", [x], [r, J])
    xm = ca.MX.sym("x", n)
    rm, Jm = fr(xm)
    f = 0.5 * ca.sumsqr(rm)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", 0)
    p = ca.MX.sym("p", 0)
    stop = stop_callback(n, 0, 0)   # Ctrl-C / SIGTERM stop IPOPT (see .interrupt)
    opts = {
        "ipopt": {"print_level": 0, "sb": "yes", "tol": tol, "max_iter": max_iter,
                  "mu_strategy": "adaptive"},
        "print_time": False, "error_on_fail": False,
        "iteration_callback": stop,
        "grad_f": ca.Function("nlp_grad_f", [xm, p], [f, ca.densify(ca.mtimes(Jm.T, rm))],
                              ["x", "p"], ["f", "grad_f_x"]),
        "hess_lag": ca.Function("nlp_hess_l", [xm, p, lam_f, lam_g],
                                [ca.triu(lam_f * ca.mtimes(Jm.T, Jm))],
                                ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]),
    }
    pin_casadi_blas()
    solver = ca.nlpsol("least_squares", "ipopt", {"x": xm, "f": f}, opts)
    lbx = -np.inf * np.ones(n) if lbx is None else np.asarray(lbx, float)
    ubx = np.inf * np.ones(n) if ubx is None else np.asarray(ubx, float)
    with signals.quiet():   # a signal stops IPOPT, then raises Interrupted here
        out = solver(x0=np.clip(np.asarray(x0, float), lbx, ubx), lbx=lbx, ubx=ubx)
    st = solver.stats()
    return np.asarray(out["x"]).ravel(), {"status": st.get("return_status"),
                                          "iterations": st.get("iter_count"),
                                          "cost": float(out["f"])}
