"""B-spline collocation: the grid, the variables and the layouts of one conversion.

This object owns the knots, the collocation points and every decision
variable; what is minimised and constrained comes from the problem's parts
(:mod:`.goals`, :mod:`.constraints`, :mod:`.states`), the physics from
:class:`~.pointwise.PointPhysics`, and the NLP with its exact derivatives is
assembled from them by :mod:`.assembly`.  Variables (``x``, all O(1)):

* ``C``   B-spline coefficients of every independent coordinate (rad, m)
* ``T``   duration as a factor of the captured duration
* ``a``   muscle activations at each point, in [0, 1] (f = f_min + a·(f_max − f_min));
          absent when activation dynamics makes them a state
* ``u``   coordinate-actuator controls at each point
* ``e``   τ_ext at each point, divided by body weight × height (N for
          translational coordinates: by body weight)
* ``lam`` ground reaction at each contact point and point, divided by body weight
* ``fp``  footprint positions (only with ``footprints: free``)
* per state: its values and rates at the points, its values at the span
  boundaries (Gauss points only), and its control at each point

Each point sees a local vector ``y`` (:attr:`y_layout`) — its motion, forces,
duration and states, linear in x but for the duration — and parameters
``pp`` (:attr:`pp_layout`).  The NLP's parameters ``p`` (:attr:`p_layout`:
muscle force scales, the captured pose at the points, measured loads)
change without rebuilding.
"""
from __future__ import annotations

from functools import cached_property

import casadi as ca
import numpy as np

from ..body.loads import force_at
from ..motion.bspline import BSplineBasis
from ..physics.balance import ground_wrench_function
from ..physics.hill import HillSettings
from ..physics.path_fit.cache import fit_for_motion
from ..physics.skeleton import Skeleton
from .assembly import assemble, evaluation
from .between import CheckPoints
from .constraints import constraints_of
from .constraints.clearance import BetweenClearance
from .goals import goals_of
from .layout import Block, Layout
from .point import Counts, PointSpace, Scales
from .pointwise import PointPhysics
from .problem import ConversionProblem
from .states import StateDynamics, StateQuadrature, states_of
from .states.quadrature import Quadrature


def body_scales(model, sk: Skeleton) -> tuple[float, float]:
    """(body weight in N, body height in m) used to scale forces and torques.

    Height is estimated as the default-pose centre-of-mass height over 0.55
    (the COM of a standing adult sits at about 55 % of stature), measured from
    the lowest contact point; 1 m when the model has no contact points."""
    g = float(np.linalg.norm(model.gravity)) or 9.81
    weight = model.total_mass * g
    q0 = np.array([model.coordinate(c).default_value for c in sk.coordinates])
    poses = sk.body_poses(ca.DM(q0))
    com = np.asarray(ca.evalf(sk.center_of_mass(poses))).ravel()
    if model.contact_points:
        low = min(float(np.asarray(ca.evalf(sk.point_position(poses, c.body, c.location))).ravel()[1])
                  for c in model.contact_points)
        height = max((com[1] - low) / 0.55, 0.5)
    else:
        height = 1.0
    return weight, height


#: A point's blocks of y that the motion (B-spline coefficients and duration) determines.
MOTION_BLOCKS = ("q", "qd", "qdd", "T")


class BSplineCollocation:
    """Builds the NLP of a checked :class:`ConversionProblem`."""

    def __init__(self, problem: ConversionProblem, *, external_bodies: tuple[str, ...] = (),
                 points: int | None = None, held_motion: bool = False):
        """``points`` replaces the Gauss points by that many uniformly spaced
        samples with trapezoidal weights (inverse mode's "mesh points").
        ``held_motion``: the NLP is only ever solved with the motion held
        (inverse mode), so its derivatives leave out the motion's variables
        (:data:`MOTION_BLOCKS` of a point) — the dynamics rows are linear in
        what stays, and their Jacobian is a fraction of the whole one."""
        self.problem = problem.checked()
        self.held_motion = bool(held_motion)
        opts = problem.options.transcription
        self.model = problem.model
        self.sk = Skeleton(self.model)
        cap = problem.capture
        self.basis = BSplineBasis(opts.n_spans or max(4, int(round(cap.duration / opts.knot_spacing_s))))
        if points is None:
            self.s, self.w = self.basis.collocation(opts.points_per_span)
            self.points_per_span: int | None = opts.points_per_span
        else:
            self.s = np.linspace(0.0, 1.0, int(points))
            self.w = np.full(len(self.s), 1.0 / (len(self.s) - 1))
            self.w[[0, -1]] *= 0.5
            self.points_per_span = None
        self.N = len(self.s)
        self.T_capture = cap.duration
        self._contact_phases(problem)
        self.path_fit = None
        self.compile_log: list[dict] = []    # blocks compiled or loaded (ocp.convert.assembly.compiled_block)
        physics_model = self.model
        if opts.muscle_paths == "polynomial" and any(m.path.kind == "geometry" for m in self.model.muscles):
            t = cap.t0 + np.linspace(0.0, cap.duration, 101)
            self.path_fit = fit_for_motion(self.model, cap.q(t))
            physics_model = self.path_fit.apply(self.model)
        mo = problem.options.muscles
        self.physics = PointPhysics(physics_model, self.sk, self.contact_points, problem.springs,
                                    problem.gravity_vector, external_bodies,
                                    HillSettings(mo.passive, mo.active_width_scale),
                                    tuple((ld.body, ld.point) for ld in problem.loads))
        self.weight, self.height = body_scales(self.model, self.sk)
        self.rotational = np.array([not self.model.is_length(c) for c in self.sk.coordinates])
        self.tau_scale = np.where(self.rotational, self.weight * self.height, self.weight)
        self.q_scale = np.where(self.rotational, 1.0, 0.1)
        self.root = np.array([c in problem.root_coordinates for c in self.sk.coordinates])
        self.layout_counts = Counts(self.sk.nq, self.physics.nm, self.physics.na, len(self.contact_points),
                                    self.physics.ne, self.physics.nl)
        self.goals = goals_of(problem.options)
        self.states = states_of(problem.options, self)
        self.constraints = constraints_of(problem.options) + tuple(StateDynamics(s) for s in self.states)
        # held motion (inverse mode): the motion is data, its feet are not solved for
        between = BetweenClearance.from_options(problem.options) \
            if self.model.contact_points and not self.held_motion else None
        self.global_constraints = tuple(StateQuadrature(s) for s in self.states) + (
            (between,) if between is not None else ())
        self.capture_coefficients = self._refit_capture()
        self.q_capture = cap.q(cap.t0 + self.s * cap.duration).T  # (nq, N)
        #: the capture's first and last poses (s = 0, 1), for the ends goal: the
        #: sampled frames themselves where known (the spline smooths its ends too)
        self.capture_end_poses = cap.end_samples or tuple(
            np.asarray(cap.q(np.array([t]))).ravel() for t in (cap.t0, cap.t0 + cap.duration))

    def _contact_phases(self, problem) -> None:
        """Contact points that ever touch, and where and when."""
        self.contact_points = tuple(dict.fromkeys(ph.point for ph in problem.contacts))
        nc = len(self.contact_points)
        self.active = np.zeros((self.N, nc), bool)
        self.footprint = np.zeros((self.N, nc, 3))
        self.phase_of = -np.ones((self.N, nc), int)
        #: in contact and sliding: height held, not where on the ground
        self.sliding = np.zeros((self.N, nc), bool)
        for p, ph in enumerate(problem.contacts):
            k = self.contact_points.index(ph.point)
            on = (self.s >= ph.start) & (self.s <= ph.end)
            self.active[on, k] = True
            self.footprint[on, k] = ph.footprint
            self.phase_of[on, k] = p
            self.sliding[on, k] = problem.options.contact.slides(ph)

    def end_footprint_drift(self, pose, s: float, fp=None):
        """At the motion's end ``s`` (0 or 1), ``pose`` its pose there: the
        held coordinates of each contact point in a phase at that end less
        its footprint (``fp`` the free footprints, when they are variables)
        — x, y, z, or y alone of a sliding phase; None where no phase holds
        that end.  Only with ``footprints: free``, where nothing else holds
        a foot at the ends: there the limp's first frame had a foot 45 mm off
        its footprint, 25 mm with this.  Fixed footprints drifted a few mm at
        the ends (the walk 2.8 mm, 0.8 mm with it) for 2–5 more iterations
        (the front kick 22 → 24); with the penalty the footprints are
        estimates (a capture's, each point's mid-phase position) held weakly
        on purpose, and the ends keep the capture's poses (the ends goal)."""
        if self.problem.options.contact.footprints != "free":
            return None
        rows = []
        position = None
        for p, ph in enumerate(self.problem.contacts):
            if not ph.start - 1e-9 <= s <= ph.end + 1e-9:      # a phase to the clip's end, as rounded
                continue
            if position is None:
                position = self.physics.contact(pose)
            k = self.contact_points.index(ph.point)
            slides = self.problem.options.contact.slides(ph)
            for ax in range(3):
                if slides and ax != 1:
                    continue
                target = fp[ax, p] if fp is not None and self.free_footprints and ax != 1 else ph.footprint[ax]
                rows.append(position[3 * k + ax] - target)
        return ca.vertcat(*rows) if rows else None

    def _refit_capture(self) -> np.ndarray:
        cap = self.problem.capture
        s_fine = np.linspace(0.0, 1.0, max(200, 8 * self.basis.n_spans))
        B = self.basis.matrix(s_fine)
        return np.linalg.lstsq(B, cap.q(cap.t0 + s_fine * cap.duration), rcond=None)[0]

    # ------------------------------------------------------------------ layouts
    @cached_property
    def check_points(self) -> CheckPoints:
        """The spans' ends and middles, where the feet are checked too."""
        return CheckPoints(self)

    @property
    def free_footprints(self) -> bool:
        return self.problem.options.contact.footprints == "free"

    @property
    def muscle_state(self):
        """The state that drives the muscles (activation dynamics), or None."""
        return next((s for s in self.states if s.drives_muscles), None)

    @cached_property
    def layout(self) -> Layout:
        """The NLP's decision vector x."""
        c = self.layout_counts
        blocks = [Block("C", (self.basis.n_coefficients, c.nq), "B-spline coefficients of the coordinates"),
                  Block("T", (1, 1), "duration / captured duration")]
        if self.muscle_state is None:
            blocks.append(Block("a", (c.nm, self.N), "muscle activations at the points"))
        blocks += [Block("u", (c.na, self.N), "coordinate-actuator controls at the points"),
                   Block("e", (c.nq, self.N), "τ_ext at the points (scaled)"),
                   Block("lam", (3 * c.nc, self.N), "ground reactions at the points (body weights)"),
                   Block("fp", (3, len(self.problem.contacts) if self.free_footprints else 0),
                         "free footprints, one per contact phase")]
        n_start = Quadrature.of(self).n_boundaries
        for s in self.states:
            n = s.size(self)
            blocks += [Block(s.name, (n, self.N), f"the state {s.name} at the points"),
                       Block(f"{s.name}_rate", (n, self.N), "its time derivative at the points"),
                       Block(f"{s.name}_start", (n, n_start), f"the state {s.name} at the span boundaries"),
                       Block(f"{s.name}_control", (s.control_size(self), self.N),
                             f"control of the state {s.name} at the points")]
        return Layout(blocks)

    @cached_property
    def differentiated(self) -> np.ndarray:
        """The indices of y that the point functions differentiate by: all of
        y, or without the motion's blocks when the motion is held."""
        if not self.held_motion:
            return np.arange(self.ny)
        held = np.zeros(self.ny, bool)
        for name in MOTION_BLOCKS:
            held[self.y_layout.slice(name)] = True
        return np.flatnonzero(~held)

    @cached_property
    def y_layout(self) -> Layout:
        """One point's local vector y."""
        c = self.layout_counts
        blocks = [Block("q", (c.nq, 1)), Block("qd", (c.nq, 1)), Block("qdd", (c.nq, 1))]
        if self.muscle_state is None:
            blocks.append(Block("a", (c.nm, 1)))
        blocks += [Block("u", (c.na, 1)), Block("e", (c.nq, 1)), Block("lam", (3 * c.nc, 1)), Block("T", (1, 1))]
        if self.free_footprints:
            blocks.append(Block("fp", (3 * c.nc, 1), "the free footprint of each contact point in contact"))
        for s in self.states:
            n = s.size(self)
            blocks += [Block(s.name, (n, 1)), Block(f"{s.name}_rate", (n, 1)),
                       Block(f"{s.name}_control", (s.control_size(self), 1))]
        return Layout(blocks)

    @cached_property
    def pp_layout(self) -> Layout:
        """One point's parameters."""
        c = self.layout_counts
        return Layout([Block("scale", (c.nm, 1), "muscle maximum-force scales"),
                       Block("ext", (9 * c.ne, 1), "measured loads: force, point, torque"),
                       Block("q_capture", (c.nq, 1), "the captured pose"),
                       Block("w", (1, 1), "quadrature weight on normalised time"),
                       Block("fp", (3 * c.nc, 1), "footprints"),
                       Block("in_contact", (c.nc, 1), "1 where a contact point is on the ground"),
                       Block("slides", (c.nc, 1), "1 where a contact point on the ground slides"),
                       Block("body_load", (6 * c.nl, 1), "forces and torques on body points")])

    @cached_property
    def p_layout(self) -> Layout:
        """The NLP's parameters p."""
        c = self.layout_counts
        return Layout([Block("scale", (c.nm, 1), "muscle maximum-force scales"),
                       Block("q_capture", (c.nq, self.N), "the captured pose at the points"),
                       Block("ext", (9 * c.ne, self.N), "measured loads at the points")])

    @cached_property
    def space(self) -> PointSpace:
        return PointSpace(self.y_layout, self.pp_layout,
                          Scales(self.tau_scale, self.q_scale, self.weight, self.height),
                          self.layout_counts, self.physics.function, self.states)

    @cached_property
    def ny(self) -> int:
        return self.y_layout.n

    # ------------------------------------------------------------------ y(x), pp(p)
    def motion_expressions(self, C, Tf) -> dict:
        """q, q̇, q̈ at the points (nq × N each) of coefficients ``C`` and
        duration factor ``Tf`` (expressions or numbers)."""
        T = self.T_capture * Tf
        B = [ca.sparsify(ca.DM(self.basis.matrix(self.s, d)), 1e-14) for d in (0, 1, 2)]
        return {"q": ca.mtimes(C.T, B[0].T), "qd": ca.mtimes(C.T, B[1].T) / T,
                "qdd": ca.mtimes(C.T, B[2].T) / T ** 2}

    def motion_samples(self, C, Tf: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Numeric (Q, Q̇, Q̈), each (nq × N)."""
        T = self.T_capture * Tf
        B = [self.basis.matrix(self.s, d) for d in (0, 1, 2)]
        return (B[0] @ C).T, (B[1] @ C).T / T, (B[2] @ C).T / T ** 2

    def point_parameters(self, p):
        """PP (npp × N) as an expression of the NLP's parameters p."""
        pv = self.p_layout.split_sym(p)
        fixed = {"scale": ca.repmat(pv["scale"], 1, self.N), "ext": pv["ext"], "q_capture": pv["q_capture"],
                 "w": ca.DM(self.w).T, "fp": ca.DM(self.footprint.reshape(self.N, 3 * self.layout_counts.nc).T),
                 "in_contact": ca.DM(self.active.T.astype(float)), "slides": ca.DM(self.sliding.T.astype(float)),
                 "body_load": ca.DM(self.body_loads)}
        return ca.vertcat(*[fixed[b.name] for b in self.pp_layout.blocks])

    @cached_property
    def _pp_function(self) -> ca.Function:
        p = ca.MX.sym("p", self.p_layout.n)
        return ca.Function("point_parameters", [p], [self.point_parameters(p)])

    def point_parameter_values(self, p) -> np.ndarray:
        return np.asarray(self._pp_function(p))

    def local_vectors(self, C, Tf, per_point: dict, p) -> tuple:
        """Y (ny × N) and PP (npp × N) as expressions: the motion from its
        coefficients ``C`` and duration factor ``Tf`` (or from q, qd, qdd in
        ``per_point``), the per-point blocks (a, u, e, lam; each state's
        coefficients under its name and its control) from ``per_point``,
        the parameters from ``p``."""
        blocks = {k: per_point[k] for k in ("q", "qd", "qdd") if k in per_point} or self.motion_expressions(C, Tf)
        blocks["T"] = ca.repmat(Tf, 1, self.N)
        for name in ("a", "u", "e", "lam"):
            if name in self.y_layout:
                blocks[name] = per_point[name]
        if self.free_footprints:
            blocks["fp"] = self._footprint_targets(per_point["fp"])
        for s in self.states:
            for name in (s.name, f"{s.name}_rate", f"{s.name}_control"):
                blocks[name] = per_point[name]
        Y = ca.vertcat(*[blocks[b.name] for b in self.y_layout.blocks])
        return Y, self.point_parameters(p)

    @cached_property
    def body_loads(self) -> np.ndarray:
        """(6·nl, N) forces and torques on body points at the collocation
        points, at the capture's times (a changed duration stretches them)."""
        t = self.problem.capture.t0 + self.s * self.T_capture
        rows = [np.vstack([force_at(ld, t).T, np.tile(np.asarray(ld.torque, float)[:, None], (1, self.N))])
                for ld in self.problem.loads]
        return np.vstack(rows) if rows else np.zeros((0, self.N))

    def _footprint_targets(self, fp):
        """The free footprints at each point (3·nc × N): the phase's footprint
        for x and z, the given height for y (the ground)."""
        nc = self.layout_counts.nc
        cols = []
        for j in range(self.N):
            rows = []
            for k in range(nc):
                ph = self.phase_of[j, k]
                for ax in range(3):
                    rows.append(fp[ax, ph] if ph >= 0 and ax != 1 else ca.MX(self.footprint[j, k, ax]))
            cols.append(ca.vertcat(*rows) if rows else ca.MX(0, 1))
        return ca.horzcat(*cols)

    def x_local_vectors(self, x, p):
        """Y, PP and x's blocks as expressions of the NLP's x and p."""
        parts = self.layout.split_sym(x)
        Y, PP = self.local_vectors(parts["C"], parts["T"], parts, p)
        return Y, PP, parts

    # ------------------------------------------------------------------ the NLP
    @cached_property
    def evaluation(self) -> dict:
        """x, p, f and the report function, without derivatives (:func:`.assembly.evaluation`)."""
        return evaluation(self)

    @cached_property
    def nlp(self) -> dict:
        """x, p, f, g, lbg, ubg and the exact-derivative functions (:mod:`.assembly`)."""
        return assemble(self)

    @cached_property
    def ground_wrench_function(self) -> ca.Function:
        """(Q, Q̇, Q̈) → the ground's force, moment and ZMP at every point, for
        the motion with no contact modelled (what the ground must supply)."""
        return ground_wrench_function(self.sk, self.problem.springs, self.problem.gravity_vector).map(self.N)

    @cached_property
    def objective_function(self) -> ca.Function:
        """The NLP's objective f(x, p): what every method minimises."""
        ev = self.evaluation
        return ca.Function("objective", [ev["x"], ev["p"]], [ev["f"]])

    @cached_property
    def rows(self) -> list[tuple[str, int, int]]:
        """(constraint, point, row) of every NLP constraint row, in order:
        the point constraints', then the global ones' (point −1)."""
        out = []
        for c in self.constraints:
            act = c.active(self)
            out += [(c.name, j, i) for j in range(self.N) for i in np.flatnonzero(act[:, j])]
        for c in self.global_constraints:
            out += [(c.name, -1, i) for i in range(c.size(self))]
        return out

    def row_range(self, constraint: str) -> slice:
        """The NLP rows of one constraint (they are contiguous)."""
        idx = [k for k, r in enumerate(self.rows) if r[0] == constraint]
        return slice(idx[0], idx[-1] + 1) if idx else slice(0, 0)

    def g_lookup(self, i: int) -> str:
        """What NLP row ``i`` is, e.g. ``dynamics[knee_angle_r] at point 7 (t = 0.413 s)``."""
        name, j, r = self.rows[i]
        c = next(c for c in self.constraints + self.global_constraints if c.name == name)
        if j < 0:
            return f"{name}[{c.row_label(self, r)}]"
        t = self.problem.capture.t0 + self.s[j] * self.T_capture
        return f"{name}[{c.row_label(self, r)}] at point {j} (t = {t:.3f} s)"

    def x_lookup(self, i: int) -> str:
        name, r, col = self.layout.lookup(i)
        if name == "C":
            return f"C[{r}, {self.sk.coordinates[col]}]"
        return f"{name}[{r}, {col}]"

    # ------------------------------------------------------------------ bounds and guesses
    def bounds(self, *, fix_motion: bool = False) -> tuple[np.ndarray, np.ndarray]:
        L = self.layout
        lo, hi = L.full(-np.inf), L.full(np.inf)
        d0, d1 = self.problem.options.transcription.duration_bounds
        lo["T"][:], hi["T"][:] = d0, d1
        if "a" in lo:
            lo["a"][:], hi["a"][:] = 0.0, 1.0
        for k, act in enumerate(self.model.actuators):
            lo["u"][k, :], hi["u"][k, :] = act.min_control, act.max_control
        if self.free_footprints:
            # a footprint's height is its own (the ground's), not a variable:
            # unbounded and in no expression, it left IPOPT's KKT matrix
            # singular (a free-footprint walk ended with Invalid_Number_Detected)
            lo["fp"][1] = hi["fp"][1] = self.captured_footprints[1]
        for c in self.constraints:
            c.variable_bounds(self, lo, hi)
        for s in self.states:
            s.variable_bounds(self, lo, hi)
        if fix_motion:
            lo["C"] = hi["C"] = self.capture_coefficients
            lo["T"][:] = hi["T"][:] = 1.0
        return L.join(lo), L.join(hi)

    def row_bounds(self, *, fix_motion: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg); with the motion held, the kinematic rows are free (the
        motion is data there)."""
        lb, ub = [], []
        for c in self.constraints:
            act = c.active(self)
            clo, chi = c.bounds(self)
            sel = act.T                                   # point-major order
            if fix_motion and not c.binds_held_motion:
                lb.append(np.full(int(sel.sum()), -np.inf))
                ub.append(np.full(int(sel.sum()), np.inf))
            else:
                lb.append(clo.T[sel])
                ub.append(chi.T[sel])
        for c in self.global_constraints:
            clo, chi = c.bounds(self)
            free = fix_motion and not c.binds_held_motion
            lb.append(np.full(clo.size, -np.inf) if free else clo)
            ub.append(np.full(chi.size, np.inf) if free else chi)
        return np.concatenate(lb) if lb else np.zeros(0), np.concatenate(ub) if ub else np.zeros(0)

    def initial_guess(self) -> np.ndarray:
        lam = np.zeros((3 * self.layout_counts.nc, self.N))
        n_on = self.active.sum(axis=1)
        for j in range(self.N):
            for k in np.flatnonzero(self.active[j]):
                lam[3 * k + 1, j] = 1.0 / n_on[j]
        parts = {"C": self.capture_coefficients, "T": 1.0, "lam": lam, "fp": self.captured_footprints}
        if "a" in self.layout:
            parts["a"] = 0.05
        for s in self.states:
            parts.update({k: v for k, v in s.initial_guess(self).items() if self.layout.block(k).size})
        return self.layout.join(parts)

    @property
    def captured_footprints(self) -> np.ndarray:
        """(3, n_fp): the free footprints' values as captured (footprints: free)."""
        n = self.layout.shape("fp")[1]
        fp = np.zeros((3, n))
        for p, ph in enumerate(self.problem.contacts[:n]):
            fp[:, p] = ph.footprint
        return fp

    def muscle_scales(self, scale=None) -> np.ndarray:
        """Each muscle's maximum-force scale: ``scale``, or the model's own."""
        if scale is None:
            return np.array([m.max_force_scale for m in self.model.muscles])
        return np.asarray(scale, float)

    def external_loads(self, ext=None) -> np.ndarray:
        """(9·ne, N) measured loads at the points: ``ext``, or none."""
        return np.zeros((9 * self.physics.ne, self.N)) if ext is None else np.asarray(ext, float)

    def parameters(self, scale=None, ext=None) -> np.ndarray:
        return self.p_layout.join({"scale": self.muscle_scales(scale), "q_capture": self.q_capture,
                                   "ext": self.external_loads(ext)})
