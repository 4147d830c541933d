"""The NLP of a transcription, with exact derivatives assembled point by point.

One point's constraint rows g (every constraint's ``rows``), its objective
density φ (Σ goal weight · integrand, times the quadrature weight) and their
exact first and second derivatives are SX functions of the point's local
vector y; mapped over the points (on two threads) they give the NLP's
Jacobian and the Hessian of its Lagrangian by the chain rule through y(x):

    ∇²L = Sᵀ H_blk S + Σ (∂L/∂y)·∇²y(x),   S = ∂y/∂x,

which only the duration makes nonlinear.  Building one point's Hessian
symbolically and mapping it is what makes exact Hessians affordable;
``tests/analytic/test_nlp_derivatives.py`` checks the assembly against
CasADi's own AD.  Terminal goal terms (functions of the duration and the
states' end values) are differentiated directly.
"""
from __future__ import annotations

import inspect
import marshal
import os

import casadi as ca
import numpy as np

from ..numerics.buffered import BufferedMap
from ..numerics.compiled import compile_derived
from .goals import End
from .states.quadrature import Quadrature


def _threads() -> int:
    """Worker threads for the per-point maps: ``OCP_THREADS`` when set to a
    positive integer (a blank, non-numeric or ≤ 0 value counts as unset, as
    OpenBLAS treats its own variables), else two where there are two cores.
    Processes that run side by side (pytest's workers, a sweep's) set it to 1
    so that their threads do not contend for the same cores."""
    value = os.environ.get("OCP_THREADS", "").strip()
    if value.isdigit() and int(value) > 0:
        return int(value)
    return max(1, min(2, os.cpu_count() or 1))


THREADS = _threads()


def objective_density(pt, goals) -> ca.SX:
    """φ of one point: its quadrature weight × Σ goal weight · integrand."""
    terms = [gl.weighted(pt) for gl in goals]
    return pt.weight * (sum(terms[1:], terms[0]) if terms else ca.SX(0))


def point_functions(tr, goals=None, *, hessian: str | None = None, only_hessian: bool = False) -> dict:
    """One point's g (all rows of every constraint), φ and their derivatives,
    as SX Functions of (y, pp); ``goals`` defaults to the problem's,
    ``hessian`` ("exact" or "gauss-newton") to the one the options start with.
    ``only_hessian``: the Hessian block alone."""
    goals = tr.goals if goals is None else goals
    hessian = hessian or tr.problem.options.first_hessian
    y, pp = tr.space.symbols()
    pt = tr.space.point(y, pp)
    g = ca.vertcat(*[c.rows(pt) for c in tr.constraints])
    phi = objective_density(pt, goals)
    sf = ca.SX.sym("sigma_f")
    mu = ca.SX.sym("mu", g.numel())
    if hessian == "gauss-newton":
        keep = ca.DM(np.concatenate([np.full(c.size(tr), 1.0 if c.gauss_newton_curvature else 0.0)
                                     for c in tr.constraints]))
        lag = sf * phi + ca.dot(keep * mu, g)
    else:
        lag = sf * phi + ca.dot(mu, g)
    # Derivatives by the differentiated part of y, placed back into y's columns
    # (the motion's columns structurally zero when it is held).
    idx = tr.differentiated
    yd = y if idx.size == tr.ny else ca.vertcat(*[y[int(i)] for i in idx])
    place = ca.DM(ca.Sparsity.triplet(int(idx.size), tr.ny, list(range(idx.size)), idx.tolist()),
                  1.0) if idx.size < tr.ny else None
    to_y = (lambda d: d) if place is None else (lambda d: ca.mtimes(d, place))
    F = ca.Function("point_F", [y, pp], [g, phi])

    h_name = "point_H_gauss_newton" if hessian == "gauss-newton" else "point_H"

    def point_H():
        hess, grad = ca.hessian(lag, yd)
        if place is not None:
            hess, grad = ca.mtimes(place.T, ca.mtimes(hess, place)), ca.mtimes(place.T, grad)
        return ca.Function(h_name, [y, pp, sf, mu], [hess, grad])

    def recipe() -> tuple[bytes, ...]:
        # A compiled block's key: what it is derived from — F (g and φ), the
        # part of y differentiated, the rows whose curvature is kept — and how.
        kept = np.asarray(keep, float) if hessian == "gauss-newton" else np.zeros(0)
        return (F.serialize().encode(), idx.astype(np.int64).tobytes(), kept.tobytes(), _recipe_text())
    if only_hessian:
        return {"H": compiled_block(tr, h_name, point_H, recipe), "n_g": g.numel()}
    J = compiled_block(tr, "point_J", lambda: ca.Function("point_J", [y, pp], [to_y(ca.jacobian(g, yd))]),
                       recipe)
    return {"F": F, "J": J, "H": compiled_block(tr, h_name, point_H, recipe), "n_g": g.numel(),
            "grad": ca.Function("point_grad", [y, pp], [to_y(ca.gradient(phi, yd).T).T])}


def _recipe_text() -> bytes:
    """How :func:`point_functions` derives its blocks: its source, or its
    bytecode where the source is not installed."""
    try:
        return inspect.getsource(point_functions).encode()
    except (OSError, TypeError):
        return marshal.dumps(point_functions.__code__)


# The blocks worth compiling (``solver.compiled``): at -O0 the Jacobian
# runs 3.1 × and the exact Hessian 2.4 × faster than on CasADi's virtual
# machine; the Gauss–Newton Hessian and φ's gradient gain nothing, and g
# with φ (1.6 ×) must stay differentiable: CasADi builds the Lagrangian's
# gradient from it (docs/compiled.md).
COMPILED_BLOCKS = ("point_J", "point_H")


def compiled_block(tr, name: str, build, recipe) -> ca.Function:
    """The point block ``build()`` makes, named ``name``: compiled when the
    solver options ask for it and it is one of :data:`COMPILED_BLOCKS` —
    loaded from the on-disk cache under the key of ``recipe()`` (what the
    block is derived from) without building it, or built and compiled into
    it; the seconds spent compiling go to ``tr.compile_log``."""
    solver = tr.problem.options.solver
    if not solver.compiled or name not in COMPILED_BLOCKS:
        return build()
    if name == "point_H" and solver.hessian == "limited-memory":
        return build()                 # IPOPT never calls it
    done = compile_derived(name, b"\0".join((name.encode(), *recipe())), build)
    tr.compile_log.append({"function": name, "library": done.path.name, "compile_s": done.compile_s})
    return done.function


def map_points(tr, fn: ca.Function) -> ca.Function:
    """Map a point function over the points, on the worker threads (the
    expensive derivative blocks are independent per point)."""
    return _mapped(fn, tr.N)


def buffered_points(tr, fn: ca.Function) -> BufferedMap:
    """A point function over the points as a callable of NumPy arrays
    (:class:`~ocp.numerics.buffered.BufferedMap`), on the worker threads."""
    return BufferedMap(fn, tr.N, _mapped)


def _mapped(fn: ca.Function, n: int) -> ca.Function:
    if THREADS > 1 and n >= 2 * THREADS:
        return fn.map(n, "thread", THREADS)
    return fn.map(n)


def end_values(tr, parts) -> End:
    """The terminal goals' view of x: duration factor and states at the ends."""
    q = Quadrature.of(tr)
    ini = {s.name: q.initial(parts[s.name], parts[f"{s.name}_start"]) for s in tr.states if s.name in parts}
    fin = {s.name: q.final(parts[s.name], parts[f"{s.name}_start"]) for s in tr.states if s.name in parts}
    C = parts.get("C")
    poses = None if C is None else (C[0, :].T, C[-1, :].T)      # clamped: the ends are the end coefficients
    feet = None if C is None else tuple(tr.end_footprint_drift(pose, s, parts.get("fp"))
                                        for pose, s in zip(poses, (0.0, 1.0)))
    return End(parts["T"], ini, fin, poses, tr.capture_end_poses, tr.q_scale, feet, 1.0 / tr.N)


def terminal_expr(tr, parts, goals=None):
    goals = tr.goals if goals is None else goals
    end = end_values(tr, parts)
    terms = [g.weight * t for g in goals for t in [g.terminal(end)] if t is not None]
    return sum(terms[1:], terms[0]) if terms else None


def _selection(tr, n_g: int) -> list[int]:
    """Indices into vec(G) (n_g × N) of the NLP's rows: constraint by
    constraint, point by point (as :attr:`BSplineCollocation.rows`)."""
    offset, out = 0, []
    for c in tr.constraints:
        act = c.active(tr)
        out += [j * n_g + offset + i for j in range(tr.N) for i in np.flatnonzero(act[:, j])]
        offset += c.size(tr)
    return out


def evaluation(tr) -> dict:
    """x, p, their local vectors, f and the report function, without any
    derivative: all a solution's report needs, and what :func:`assemble`
    builds the NLP on.  A problem solved without an NLP solver (inverse mode
    by the per-point least squares) never pays for the Hessian blocks."""
    x = ca.MX.sym("x", tr.layout.n)
    p = ca.MX.sym("p", tr.p_layout.n)
    Y, PP, parts = tr.x_local_vectors(x, p)
    y, pp = tr.space.symbols()
    phi = ca.Function("point_phi", [y, pp], [objective_density(tr.space.point(y, pp), tr.goals)])
    # f from φ's own map: taken from the rows' function, every evaluation of
    # f (and of grad_f, twice an iteration) would compute all the rows g too.
    f = ca.sum2(map_points(tr, phi)(Y, PP))
    f_end = terminal_expr(tr, parts)
    if f_end is not None:
        f = f + f_end
    return {"x": x, "p": p, "Y": Y, "PP": PP, "parts": parts, "f": f, "f_end": f_end,
            "report": report_function(tr, x, p, Y, PP, parts)}


def assemble(tr) -> dict:
    N, ny = tr.N, tr.ny
    pw = point_functions(tr)
    ng = pw["n_g"]
    ev = tr.evaluation
    x, p, Y, PP, parts, f, f_end = (ev[k] for k in ("x", "p", "Y", "PP", "parts", "f", "f_end"))
    G = map_points(tr, pw["F"])(Y, PP)[0]
    sel = _selection(tr, ng)
    g_glob = global_rows(tr, parts)
    g = ca.vertcat(ca.vec(G)[sel], g_glob)
    lbg, ubg = tr.row_bounds()
    # ---- exact derivatives by the chain rule through y(x)
    vecY = ca.vec(Y)
    S = ca.jacobian(vecY, x)                      # sparse, depends on T only
    JG = map_points(tr, pw["J"])(Y, PP)
    GPHI = map_points(tr, pw["grad"])(Y, PP)
    Jblk = ca.diagcat(*ca.horzsplit(JG, ny))
    jac_g = ca.vertcat(ca.mtimes(Jblk, S)[sel, :], global_jacobian(tr, parts, x))
    grad_f = ca.mtimes(S.T, ca.vec(GPHI))
    if f_end is not None:
        grad_f = grad_f + ca.gradient(f_end, x)
    funcs = {
        # Dense: CasADi's IPOPT interface copies this output's nonzeros into
        # IPOPT's dense gradient, so a structural zero (a variable no goal
        # reads: a state's span starts) would leave that entry uninitialised
        # memory, and IPOPT's path would change from run to run.
        "grad_f": ca.Function("nlp_grad_f", [x, p], [f, ca.densify(grad_f)], ["x", "p"], ["f", "grad_f_x"]),
        "jac_g": ca.Function("nlp_jac_g", [x, p], [g, jac_g], ["x", "p"], ["g", "jac_g_x"]),
        "hess_lag": _hessian_of_lagrangian(tr, pw["H"], x, p, parts, Y, PP, S, sel, ng, f_end, g_glob),
    }
    return {"x": x, "p": p, "f": f, "g": g, "lbg": lbg, "ubg": ubg, "derivatives": funcs,
            "report": ev["report"]}


def _hessian_of_lagrangian(tr, point_H, x, p, parts, Y, PP, S, sel, ng, f_end, g_glob) -> ca.Function:
    """IPOPT's hess_lag: the points' blocks by the chain rule through y(x),
    plus the terminal goals' and the global rows' curvature."""
    N, ny = tr.N, tr.ny
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", len(sel) + g_glob.numel())
    # The selected rows' multipliers back on their points.
    P = ca.DM.triplet(sel, list(range(len(sel))), ca.DM.ones(len(sel)), ng * N, len(sel))
    mu_full = ca.mtimes(P, lam_g[:len(sel)])
    HL, GL = map_points(tr, point_H)(Y, PP, ca.repmat(lam_f, 1, N), ca.reshape(mu_full, ng, N))
    Hblk = ca.diagcat(*ca.horzsplit(HL, ny))
    vecY = ca.vec(Y)
    gl = ca.MX.sym("gl", ny * N)
    second = ca.Function("second_order", [x, gl], [ca.hessian(ca.dot(gl, vecY), x)[0]])
    H = ca.mtimes([S.T, Hblk, S]) + second(x, ca.vec(GL))
    if f_end is not None:
        H = H + lam_f * ca.hessian(f_end, x)[0]
    if g_glob.numel():
        H = H + global_hessian(tr, parts, x, lam_g[len(sel):])
    return ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [ca.triu(H)],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])


def lagrangian_hessian(tr, hessian: str) -> ca.Function:
    """hess_lag with the ``hessian`` ("exact", or "gauss-newton": the
    dynamics rows' curvature dropped; ocp.convert.options.SolverOptions.hessian)
    of the NLP ``tr.nlp``, whatever Hessian its options name: a warm-started
    re-solve can use another (ocp.convert.ipopt.IpoptSolver, ``warm_hessian``),
    and the exact Hessian continues a Gauss–Newton solve that did not converge."""
    pw = point_functions(tr, hessian=hessian, only_hessian=True)
    x = ca.MX.sym("x", tr.layout.n)
    p = ca.MX.sym("p", tr.p_layout.n)
    Y, PP, parts = tr.x_local_vectors(x, p)
    S = ca.jacobian(ca.vec(Y), x)
    g_glob = global_rows(tr, parts)
    return _hessian_of_lagrangian(tr, pw["H"], x, p, parts, Y, PP, S, _selection(tr, pw["n_g"]), pw["n_g"],
                                  terminal_expr(tr, parts), g_glob)


def global_rows(tr, parts) -> ca.MX:
    """The global constraints' rows, one after the other."""
    rows = [c.rows(tr, parts) for c in tr.global_constraints]
    return ca.vertcat(*rows) if rows else ca.MX(0, 1)


def global_jacobian(tr, parts, x) -> ca.MX:
    """∂(global rows)/∂x: of a pointwise constraint per instant, by the
    pose, chained through the poses' (constant) Jacobian; by AD through x
    for the others."""
    blocks = []
    for c in tr.global_constraints:
        pw = c.pointwise(tr, parts)
        if pw is None:
            blocks.append(ca.jacobian(c.rows(tr, parts), x))
            continue
        fn, Q, SQ, kept = _pointwise(pw, parts, x)
        q = ca.SX.sym("q", Q.size1())
        jq = ca.Function(f"{fn.name()}_jacobian", [q], [ca.jacobian(fn(q), q)])
        Jq = jq.map(Q.size2())(Q)                                    # (m × nq·n)
        blocks.append(ca.mtimes(ca.diagcat(*ca.horzsplit(Jq, Q.size1())), SQ)[kept, :])
    return ca.vertcat(*blocks) if blocks else ca.MX(0, x.numel())


def global_hessian(tr, parts, x, lam) -> ca.MX:
    """∂²(lam · global rows)/∂x², of a pointwise constraint per instant as
    in :func:`global_jacobian`."""
    H, offset = ca.MX(x.numel(), x.numel()), 0
    for c in tr.global_constraints:
        n = c.size(tr)
        mu = lam[offset:offset + n]
        offset += n
        pw = c.pointwise(tr, parts)
        if pw is None:
            H = H + ca.hessian(ca.dot(mu, c.rows(tr, parts)), x)[0]
            continue
        fn, Q, SQ, kept = _pointwise(pw, parts, x)
        nq, m, npts = Q.size1(), fn.size1_out(0), Q.size2()
        q, w = ca.SX.sym("q", nq), ca.SX.sym("w", m)
        hq = ca.Function(f"{fn.name()}_hessian", [q, w], [ca.hessian(ca.dot(w, fn(q)), q)[0]])
        # the kept rows' multipliers back in their places of vec(fn.map(n)(Q))
        place = ca.DM(ca.Sparsity.triplet(m * npts, len(kept), kept, list(range(len(kept)))), 1.0)
        Hq = hq.map(npts)(Q, ca.reshape(ca.mtimes(place, mu), m, npts))   # (nq × nq·n)
        H = H + ca.mtimes([SQ.T, ca.diagcat(*ca.horzsplit(Hq, nq)), SQ])
    return H


def _pointwise(pw, parts, x):
    """(fn, the poses Q = (B C)ᵀ, their constant Jacobian ∂vec(Q)/∂x, the
    rows kept) of a pointwise constraint's (fn, B, kept)."""
    fn, B, kept = pw
    Q = ca.mtimes(B, parts["C"]).T                                   # (nq × n), linear in x
    return fn, Q, ca.jacobian(ca.vec(Q), x), kept


def report_function(tr, x, p, Y, PP, parts) -> ca.Function:
    """Everything per point a solution reports, and each goal's value
    (unweighted: ∫ integrand ds + terminal), as one Function of (x, p)."""
    y, pp = tr.space.symbols()
    pt = tr.space.point(y, pp)
    goal_densities = [pt.weight * gl.integrand(pt) for gl in tr.goals]
    outs = [pt.dynamics_residual, pt.muscle_forces, pt.contact_positions, pt.activation, pt.excitation,
            pt.foot_points]
    names = ["residual", "f", "contact", "activation", "excitation", "points"]
    fn = ca.Function("point_report", [y, pp], outs + goal_densities)
    values = fn.map(tr.N)(Y, PP)
    end = end_values(tr, parts)
    goal_values = []
    for gl, dens in zip(tr.goals, values[len(outs):]):
        v = ca.sum2(dens)
        t = gl.terminal(end)
        goal_values.append(v if t is None else v + t)
    yv = tr.y_layout.blocks
    q = {b.name: Y[tr.y_layout.slice(b.name), :] for b in yv if b.name in ("q", "qd", "qdd")}
    # Each state at the points, and at the motion's end (on Gauss points the
    # last span boundary, which is no point: a series carries it on).
    states = [parts[s.name] for s in tr.states] + [end.final[s.name] for s in tr.states]
    state_names = [f"state_{s.name}" for s in tr.states] + [f"state_{s.name}_end" for s in tr.states]
    return ca.Function("report", [x, p],
                       list(values[:len(outs)]) + [q["q"], q["qd"], q["qdd"], tr.T_capture * parts["T"]]
                       + states + goal_values,
                       ["x", "p"], names + ["q", "qd", "qdd", "T"] + state_names
                       + [f"goal_{gl.name}" for gl in tr.goals])
