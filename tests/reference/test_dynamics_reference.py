"""Kinematics, centre of mass and inverse dynamics against OpenSim 4.6.

The engine is driven with exactly the q, q̇, q̈ OpenSim used
(kinematics_*.sto), so the comparison tests the dynamics alone.
"""
import casadi as ca
import numpy as np
import pytest

from ocp.model import load_model
from ocp.motion.external_loads import read_external_loads
from ocp.motion.sto import read_sto
from ocp.physics.dynamics import BodyTorque, PointForce, inverse_dynamics_expr
from ocp.physics.skeleton import Skeleton

from ..conftest import shared_file

CASES = {
    "gait2392_walk": ("gait2392_subject01_simbody.osim", "gait2392_walk/subject01_walk1_grf.xml"),
    "gait10dof18musc_walk": ("gait10dof18musc_subject01.osim", "gait10dof18musc_walk/subject01_walk_grf.xml"),
    "arm26_elbow_sweep": ("arm26.osim", None),
}


class Case:
    def __init__(self, name):
        model_file, loads_file = CASES[name]
        self.dir = shared_file("reference", name)
        self.model = load_model(shared_file("data", "opensim-models", "models", model_file))
        self.loads_file = shared_file("data", "opensim-models", loads_file) if loads_file else None
        self.sk = Skeleton(self.model)
        read = lambda f: read_sto(self.dir / f)  # noqa: E731
        self.q_table = read("kinematics_q.sto")
        self.time = self.q_table.time
        cols = self.sk.coordinates
        self.q = self.q_table.select(cols).data
        self.qd = read("kinematics_qdot.sto").select(cols).data
        self.qdd = read("kinematics_qddot.sto").select(cols).data
        self.n = len(self.time)

    def inverse_dynamics(self, with_loads: bool) -> np.ndarray:
        sk = self.sk
        if not with_loads:
            f = ca.Function("id", [sk.q, sk.qd, sk.qdd], [inverse_dynamics_expr(sk)]).map(self.n)
            return np.asarray(f(self.q.T, self.qd.T, self.qdd.T)).T
        applied = read_external_loads(self.loads_file).evaluate(self.time)
        syms, loads, data = [], [], []
        for name, load in applied.items():
            s = ca.SX.sym(name, 9)
            syms.append(s)
            loads += [PointForce(load.body, s[3:6], s[0:3], in_ground=True), BodyTorque(load.body, s[6:9])]
            data.append(np.vstack([load.force.T, load.point.T, load.torque.T]))
        f = ca.Function("id", [sk.q, sk.qd, sk.qdd, ca.vertcat(*syms)],
                        [inverse_dynamics_expr(sk, loads)]).map(self.n)
        return np.asarray(f(self.q.T, self.qd.T, self.qdd.T, np.vstack(data))).T


_cache = {}


def _case(name):
    if name not in _cache:
        _cache[name] = Case(name)
    return _cache[name]


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    return _case(request.param)


def test_body_frames_match_opensim(case):
    sk = case.sk
    poses = sk.body_poses(sk.q)
    f = ca.Function("frames", [sk.q], [ca.vertcat(*[poses[b][1] for b in sk.bodies]),
                                       ca.vertcat(*[ca.vec(poses[b][0].T) for b in sk.bodies])]).map(case.n)
    origins, rotations = (np.asarray(x).T for x in f(case.q.T))
    ref_o = read_sto(case.dir / "body_origins_in_ground.sto")
    ref_r = read_sto(case.dir / "body_rotations_in_ground.sto")
    checked = 0
    for i, b in enumerate(sk.bodies):
        if ref_o.has(f"{b}_x"):
            ref = np.column_stack([ref_o.column(f"{b}_{a}") for a in "xyz"])
            assert np.max(np.abs(origins[:, 3 * i:3 * i + 3] - ref)) < 1e-9, b
            refR = np.column_stack([ref_r.column(f"{b}_R{r}{c}") for r in "123" for c in "123"])
            assert np.max(np.abs(rotations[:, 9 * i:9 * i + 9] - refR)) < 1e-9, b
            checked += 1
    assert checked >= 3


def test_center_of_mass_within_0_1_mm(case):
    sk = case.sk
    states = sk.body_states(sk.q, sk.qd)
    f = ca.Function("com", [sk.q, sk.qd], [sk.center_of_mass(sk.body_poses(sk.q)),
                                           sk.center_of_mass_velocity(states)]).map(case.n)
    com, vel = (np.asarray(x).T for x in f(case.q.T, case.qd.T))
    ref = read_sto(case.dir / "center_of_mass.sto")
    assert np.max(np.abs(com - np.column_stack([ref.column(f"com_{a}") for a in "xyz"]))) < 1e-4
    assert np.max(np.abs(vel - np.column_stack([ref.column(f"com_v{a}") for a in "xyz"]))) < 1e-4


@pytest.mark.parametrize("name, with_loads",
                         [(n, False) for n in CASES] + [(n, True) for n, (_, l) in CASES.items() if l])
def test_inverse_dynamics_within_half_percent_of_peak(name, with_loads):
    case = _case(name)
    tau = case.inverse_dynamics(with_loads)
    ref = read_sto(case.dir / ("id_with_external_loads.sto" if with_loads else "id_without_external_loads.sto"))
    for i, c in enumerate(case.sk.coordinates):
        label = f"{c}_moment" if ref.has(f"{c}_moment") else f"{c}_force"
        r = ref.column(label)
        rms = np.sqrt(np.mean((tau[:, i] - r) ** 2))
        peak = np.max(np.abs(r))
        # 0.5 % is the requirement; the engine reaches the file's 8-decimal rounding.
        assert rms <= 0.005 * peak, (c, rms, peak)
        assert rms < 1e-5 + 1e-6 * peak, (c, rms, peak)
