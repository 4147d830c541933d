"""Muscle–tendon lengths, moment arms and lengthening speeds against OpenSim 4.6
(../shared/reference), driven by the q OpenSim used; and FunctionBasedPath
polynomials against the geometric paths of the same model."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ocp.model import load_model
from ocp.physics.paths import MusclePaths
from ocp.physics.skeleton import Skeleton

from tests.conftest import shared_file

CASES = {
    "gait10dof18musc": ("gait10dof18musc_subject01.osim", "gait10dof18musc_walk", 24),
    "gait2392": ("gait2392_subject01_simbody.osim", "gait2392_walk", 262),
    "arm26": ("arm26.osim", "arm26_elbow_sweep", 9),
}
LENGTH_RMS = 0.5e-3        # m
MOMENT_ARM_RMS = 1e-3      # m
SPEED_RMS = 1e-3           # m/s


def read_table(path) -> dict[str, np.ndarray]:
    lines = path.read_text().splitlines()
    start = next(k for k, line in enumerate(lines) if line.strip() == "endheader") + 1
    labels = lines[start].split("\t")
    rows = np.array([[float(x) for x in line.split("\t")] for line in lines[start + 1:]
                     if line.strip()])
    return {label: rows[:, k] for k, label in enumerate(labels)}


class Case:
    def __init__(self, model_file: str, folder: str):
        self.model = load_model(shared_file("data", "opensim-models", "models", model_file))
        self.skeleton = Skeleton(self.model)
        self.paths = MusclePaths(self.model, self.skeleton)
        ref = shared_file("reference", folder)
        q = read_table(ref / "kinematics_q.sto")
        qd = read_table(ref / "kinematics_qdot.sto")
        self.q = np.array([q[c] for c in self.skeleton.coordinates])
        self.qdot = np.array([qd[c] for c in self.skeleton.coordinates])
        n = self.q.shape[1]
        nm, nq = len(self.paths.muscles), len(self.skeleton.coordinates)
        self.lengths = np.asarray(self.paths.lengths.map(n)(self.q), float)
        self.moment_arms = np.asarray(self.paths.moment_arms.map(n)(self.q), float) \
            .reshape(nm, n, nq)
        self.speeds = np.asarray(self.paths.speeds.map(n)(self.q, self.qdot), float)
        self.ref_lengths = read_table(ref / "muscle_tendon_length.sto")
        self.ref_moment_arms = read_table(ref / "moment_arms_fd.sto")
        self.ref_speeds = read_table(ref / "muscle_tendon_lengthening_speed_fd.sto")


_BUILT: dict[str, Case] = {}


def built(name: str) -> Case:
    if name not in _BUILT:
        _BUILT[name] = Case(*CASES[name][:2])
    return _BUILT[name]


@pytest.fixture(scope="module", params=list(CASES))
def case(request) -> tuple[str, Case]:
    return request.param, built(request.param)


def rms(x, axis=-1):
    return np.sqrt(np.mean(np.square(x), axis=axis))


def test_lengths(case):
    name, c = case
    assert set(c.paths.muscles) == set(c.ref_lengths) - {"time"}
    ref = np.array([c.ref_lengths[m] for m in c.paths.muscles])
    err = rms(c.lengths - ref)
    worst = int(np.argmax(err))
    assert err.max() < LENGTH_RMS, f"{name} {c.paths.muscles[worst]}: {err.max() * 1e3:.3f} mm"


def test_moment_arms(case):
    name, c = case
    pairs = [label for label in c.ref_moment_arms if label != "time"]
    assert len(pairs) == CASES[name][2]                      # as declared in the README
    errors = {}
    for label in pairs:
        muscle, coordinate = label.split(":")
        i, j = c.paths.index(muscle), c.skeleton.coordinates.index(coordinate)
        errors[label] = rms(c.moment_arms[i, :, j] - c.ref_moment_arms[label])
    worst = max(errors, key=errors.get)
    assert errors[worst] < MOMENT_ARM_RMS, f"{name} {worst}: {errors[worst] * 1e3:.3f} mm"
    # pairs OpenSim found independent of the coordinate are independent here too
    listed = {(c.paths.index(p.split(":")[0]), c.skeleton.coordinates.index(p.split(":")[1]))
              for p in pairs}
    unlisted = [abs(c.moment_arms[i, :, j]).max() for i in range(len(c.paths.muscles))
                for j in range(len(c.skeleton.coordinates)) if (i, j) not in listed]
    assert max(unlisted) < 1e-8


def test_lengthening_speeds(case):
    name, c = case
    ref = np.array([c.ref_speeds[m] for m in c.paths.muscles])
    err = rms(c.speeds - ref)
    assert err.max() < SPEED_RMS, f"{name} {c.paths.muscles[int(np.argmax(err))]}"


def test_arm26_ellipsoid_and_cylinder_wraps_closely():
    """BIClong wraps BIClonghh (ellipsoid, quadrant −y), BRA and the triceps
    the TRI cylinder: OpenSim's heuristic plane and iterative tangency agree
    with the smooth surfaces to tens of micrometres."""
    c = built("arm26")
    for muscle, coordinate, tol_l, tol_r in (("BIClong", "r_shoulder_elev", 5e-6, 5e-6),
                                              ("BRA", "r_elbow_flex", 3e-5, 1e-4),
                                              ("TRIlat", "r_elbow_flex", 5e-6, 1e-5)):
        i, j = c.paths.index(muscle), c.skeleton.coordinates.index(coordinate)
        assert rms(c.lengths[i] - c.ref_lengths[muscle]) < tol_l
        assert rms(c.moment_arms[i, :, j] - c.ref_moment_arms[f"{muscle}:{coordinate}"]) < tol_r
    # second derivatives of the wrapped paths stay finite and moderate along the sweep
    q = ca.SX.sym("q", len(c.skeleton.coordinates))
    hess = ca.Function("h", [q], [ca.jacobian(ca.vec(c.paths.moment_arms(q)), q)])
    h = np.asarray(hess.map(c.q.shape[1])(c.q), float)
    assert np.all(np.isfinite(h)) and np.abs(h).max() < 0.5


# ---------------------------------------------------------------- FunctionBasedPath

TOE_MUSCLES = {f"{m}_{s}" for m in ("ehl", "fhl", "edl") for s in "rl"}


@pytest.fixture(scope="module")
def walking():
    folder = ("opensim-core", "moco_example3DWalking")
    osim = shared_file("data", *folder, "subject_walk_scaled.osim")
    fbp = shared_file("data", *folder, "subject_walk_scaled_FunctionBasedPathSet.xml")
    geometric = load_model(osim)
    polynomial = load_model(osim, function_based_paths=fbp)
    sk = Skeleton(geometric)
    table = read_table(shared_file("data", *folder, "coordinates.sto"))
    values = {label.split("/")[-2]: column for label, column in table.items()
              if label.endswith("/value")}
    frames = len(table["time"])
    # independent coordinates only (the patella betas follow from their couplers;
    # the file's beta columns are in degrees); mtp is not in the file: default
    q = np.array([values[c] if c in values else np.full(frames, geometric.coordinate(c).default_value)
                  for c in sk.coordinates])[:, ::10]
    n = q.shape[1]
    geo = MusclePaths(geometric, sk)
    poly = MusclePaths(polynomial, Skeleton(polynomial))
    assert geo.coordinates == poly.coordinates and geo.muscles == poly.muscles
    return (geo.muscles, np.asarray(geo.lengths.map(n)(q), float),
            np.asarray(poly.lengths.map(n)(q), float),
            np.asarray(geo.moment_arms.map(n)(q), float))


def test_function_based_paths_approximate_geometric_paths(walking):
    muscles, geo, poly, moment_arms = walking
    assert len(muscles) == 80
    diff = poly - geo
    err = dict(zip(muscles, rms(diff)))
    others = [m for m in muscles if m not in TOE_MUSCLES]
    assert np.median([err[m] for m in muscles]) < 0.3e-3
    assert sum(err[m] < 0.5e-3 for m in muscles) >= 60
    assert max(err[m] for m in others) < 4e-3                # gaslat 3.2 mm, fdl 1.9 mm
    # the toe extensors/flexors differ by a constant: same shape, other constant
    for m in TOE_MUSCLES:
        d = diff[muscles.index(m)]
        assert 10e-3 < abs(d.mean()) < 25e-3 and d.std() < 0.3e-3
    # the smoothed wrap switches leave no spikes along the trial
    assert np.all(np.isfinite(moment_arms)) and np.abs(moment_arms).max() < 0.1
