"""The table of bad inputs and situations: each named case runs the real
command line and must end with its exit code, exactly one stderr line
(containing the expected words), nothing on stdout, no traceback, and
nothing written or changed anywhere in its folders.

``{in}`` is the folder of hostile inputs (tests/reliability/bad_inputs.py),
``{case}`` the case's own folder (also the working directory), ``{shared}``
../shared/data.  Cases run in-process through ``ocp.cli.main.main``; the
ones that need a file system of their own (read-only, full) run in a child
process in a private mount namespace (tests/reliability/sandbox.py).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from typing import NamedTuple

import pytest

from ocp.cli.main import main
from tests.conftest import PROJECT, SHARED
from tests.reliability.bad_inputs import make_inputs
from tests.reliability.sandbox import can_mount, run_python

LONG = "x" * 300
MOCO = "{shared}/opensim-core/moco_example3DWalking"


class Case(NamedTuple):
    name: str
    argv: str                     # split on spaces, placeholders filled
    expected: str                 # words in the one stderr line
    code: int = 2
    setup: dict | None = None     # files to create in {case} first: name -> text ("/": folder)


CASES = [
    # ------------------------------------------------------------------ models
    Case("negative max isometric force", "model info {in}/neg_force.osim",
         "muscle 'BIClong': max_isometric_force is -271 N; expected a value > 0"),
    Case("negative force reaches no solve", "inverse {in}/neg_force.osim {in}/arm.mot --out out",
         "muscle 'BIClong': max_isometric_force is -271 N"),
    Case("NaN force", "model info {in}/nan_force.osim", "max_isometric_force"),
    Case("zero optimal fibre length blames the muscle, not the motion",
         "inverse {in}/zero_lopt.osim {in}/arm.mot --out out",
         "zero_lopt.osim: muscle 'BIClong': optimal_fiber_length is 0 m"),
    Case("zero tendon slack length", "model import {in}/zero_tsl.osim -o m.json",
         "muscle 'TRIlong': tendon_slack_length is 0 m"),
    Case("pennation of 90 degrees", "model info {in}/penn90.osim", "expected 0 ≤ angle < π/2"),
    Case("zero maximum contraction velocity", "model info {in}/slow.osim",
         "muscle 'BRA': max_contraction_velocity is 0"),
    Case("negative mass", "model info {in}/neg_mass.osim", "negative mass -1.86"),
    Case("inertia no mass can have", "model info {in}/bad_inertia.osim", "triangle inequality"),
    Case("coordinate range min above max", "model info {in}/range_reversed.osim",
         "range minimum 2.2 exceeds maximum"),
    Case("truncated .osim", "model info {in}/truncated.osim", "malformed XML"),
    Case("empty .osim", "model info {in}/empty.osim", "empty.osim"),
    Case("a folder as the model", "model info {in}/folder.osim", "folder.osim"),
    Case("unknown model type", "model info {in}/arm.mot", "unknown model"),
    Case("native model: actuator min above max", "model info {in}/actuator_minmax.json",
         "actuator 'lumbar_act': min_control 1 exceeds max_control -1"),
    Case("native model: negative mass", "model info {in}/neg_mass.json", "mass is -5 kg"),
    Case("native model: NaN", "model info {in}/nan.json", "NaN is not allowed"),
    Case("native model: truncated JSON", "model info {in}/truncated.json", "malformed JSON"),
    Case("model import onto an existing file", "model import {in}/arm26.osim -o m.json",
         "exists; pass --overwrite", setup={"m.json": "mine"}),
    # ------------------------------------------------------------------ motion files
    Case("BVH frame time 0", "motion info {in}/frame_time_zero.bvh", "'Frame Time: 0' is not a positive"),
    Case("BVH negative frame time", "motion import {in}/frame_time_negative.bvh --model default -o m.mot",
         "'Frame Time: -0.0333333' is not a positive"),
    Case("BVH truncated frames", "motion info {in}/truncated.bvh", "the file is truncated"),
    Case("BVH without motion", "motion info {in}/no_motion.bvh", "no MOTION section"),
    Case("times going back", "motion info {in}/decreasing.mot",
         "decreasing.mot: line 29: time does not increase strictly: row 22 has t = 0.4 s, which goes back from t = 0.42 s"),
    Case("a duplicated time stamp, no NumPy warnings", "motion info {in}/duplicate.mot",
         "duplicate.mot: line 38: time does not increase strictly: row 31 has t = 0.58 s, which repeats"),
    Case("time not a number", "motion info {in}/nan_time.mot", "time of data row 11 is not a finite number"),
    Case("no endheader", "motion info {in}/no_endheader.mot", "no 'endheader' line"),
    Case("row wider than the labels", "motion info {in}/wide_row.mot", "row has 4 fields, expected 3"),
    Case("inDegrees neither yes nor no", "motion info {in}/bad_indegrees.mot", "inDegrees='maybe'"),
    Case("empty motion file", "motion info {in}/empty.mot", "no 'endheader' line"),
    Case("degrees in a file that says radians",
         "convert {in}/arm26.osim {in}/degrees_as_radians.mot --out out",
         "column r_shoulder_elev: rotational coordinate reaches 29.98, more than a full turn"),
    Case("degrees labelled radians, inverse", "inverse {in}/arm26.osim {in}/degrees_as_radians.mot --out out",
         "set inDegrees=yes in its header"),
    Case("NaN values in a motion", "inverse {in}/arm26.osim {in}/nan_values.mot --out out",
         "column r_elbow_flex: value is NaN or infinite at t = 0.24 s"),
    Case("a folder as the motion", "motion info {in}/folder.mot", "is a directory"),
    Case("unknown motion type", "motion info {in}/arm26.osim", "unknown motion file type '.osim'"),
    Case("motion file missing", "motion info {in}/nothing.trc", "file not found"),
    Case("TRC times going back", "motion info {in}/decreasing.trc", "decreasing.trc: line 12: time does not increase"),
    Case("TRC unknown units", "motion info {in}/bad_units.trc", "Units 'furlongs' not understood"),
    Case("TRC zero data rate", "motion info {in}/zero_rate.trc", "DataRate is 0"),
    Case("truncated C3D", "motion info {in}/truncated.c3d", "the file is truncated: its header announces 1249 frames"),
    Case("random bytes as C3D", "motion info {in}/random.c3d", "not a readable C3D file: the key byte is"),
    Case("random bytes as BVH (its bytes were echoed)", "motion info {in}/random.bvh",
         "random.bvh: line 1: holds binary data, not the text of a .bvh file"),
    Case("AMC without its skeleton", "motion info {shared}/cmu-soccer-kick/10_01.amc", "needs its skeleton"),
    Case("subject01 markers on a model without markers",
         "motion import {shared}/opensim-models/gait2392_walk/subject01_walk1.trc --model default -o m.mot",
         "the model has no markers at all"),
    Case("motion import onto an existing file",
         "motion import {shared}/bandai-namco-NC/dataset-1_walk_normal_001.bvh --model default -o m.mot",
         "already exists; pass --overwrite", setup={"m.mot": "mine"}),
    Case("an import window reaching past the clip",
         "motion import {shared}/bandai-namco-NC/dataset-1_walk_normal_001.bvh --model default --t0 5.5 --t1 8 -o m.mot",
         "time window 5.5–8 s reaches past the clip (0–6.46666 s); give a window (t0, t1) within it"),
    Case("negative mass for the sized model",
         "motion import {shared}/bandai-namco-NC/dataset-1_walk_normal_001.bvh --model default --mass -70 -o m.mot",
         "argument --mass: -70 kg is outside 0 < mass ≤ 1000 kg"),
    Case("a folder as the mapping",
         "motion import {shared}/bandai-namco-NC/dataset-1_walk_normal_001.bvh --model default --mapping {in}/folder.yaml -o m.mot",
         "is a folder; expected a mapping .yaml file"),
    Case("unknown mapping", "motion import {shared}/bandai-namco-NC/dataset-1_walk_normal_001.bvh --model default --mapping nope -o m.mot",
         "unknown mapping 'nope'"),
    Case("a static trial for a skeleton motion (it was ignored)",
         "motion import {shared}/bandai-namco-NC/dataset-1_walk_normal_001.bvh --model default "
         "--static {shared}/opensim-models/gait2392_walk/subject01_static.trc -o m.mot",
         "a static trial sizes the model for marker data (.trc, .c3d); a skeleton motion is sized by its own"),
    Case("motion import into /proc", "motion import {shared}/bandai-namco-NC/dataset-1_walk_normal_001.bvh "
         "--model default -o /proc/m.mot", "cannot write in '/proc'"),
    Case("export onto an existing file", "motion export {in}/arm.mot --model {in}/arm26.osim -o e.csv",
         "already exists; pass --overwrite", setup={"e.csv": "mine"}),
    Case("export to an unknown type", "motion export {in}/arm.mot --model {in}/arm26.osim -o e.txt",
         "unknown output type '.txt'"),
    Case("export with the wrong model", "motion export {in}/arm.mot --model default -o e.csv",
         "columns the model '3DGaitModel2392' lacks: r_shoulder_elev, r_elbow_flex"),
    Case("Moco coordinates on a model with more joints",
         f"inverse {MOCO}/subject_walk_scaled.osim {MOCO}/coordinates.sto --out out",
         "missing columns for model coordinates: mtp_angle_r, mtp_angle_l ('ocp convert' and 'ocp inverse' --fill-missing"),
    # ------------------------------------------------------------------ windows and numbers
    Case("reversed window", "convert default front-kick --t0 1 --t1 0.5 --out out",
         "time window 1–0.5 s is reversed or empty"),
    Case("window outside the motion", "convert default front-kick --t0 5 --t1 6 --out out",
         "time window 5–6 s is outside the motion (0–1.8 s)"),
    Case("window reaching past the motion", "convert default front-kick --t0 1 --t1 3 --out out",
         "time window 1–3 s reaches past the motion (0–1.8 s); give a window (t0, t1) within it"),
    Case("NaN as a time", "convert default front-kick --t0 nan --out out", "argument --t0: 'nan' is not a finite number"),
    Case("a time of a billion seconds", "inverse default walk --t1 1e9 --out out", "is not a time in a motion"),
    Case("zero points", "inverse default walk --points 0 --out out", "argument --points: 0 is outside 2…20000"),
    Case("a cut-off of 0 Hz", "inverse default walk --lowpass 0 --out out",
         "argument --lowpass: 0 Hz is not a cut-off frequency (> 0 Hz)"),
    Case("a typo of 98100 points", "inverse default walk --points 98100 --out out", "98100 is outside 2…20000"),
    Case("points not a number", "inverse default walk --points many --out out", "'many' is not a whole number"),
    Case("reversed window in analyze", "analyze {in}/arm26.osim {in}/arm.mot --t0 0.8 --t1 0.2 --out out",
         "reversed or empty"),
    Case("speeds without accelerations", "analyze {in}/arm26.osim {in}/arm.mot --speeds {in}/arm.mot --out out",
         "--speeds and --accelerations go together"),
    # ------------------------------------------------------------------ options
    Case("empty options file", "convert default front-kick --options {in}/empty.yaml --out out",
         "empty.yaml: is empty: give at least one option"),
    Case("unknown option", "convert default front-kick --options {in}/unknown_key.yaml --out out",
         "solver.hesian (line 2): unknown key"),
    Case("n_spans of 200000", "convert default front-kick --options {in}/n_spans.yaml --out out",
         "transcription.n_spans (line 2): is 200000; expected 1 … 2000"),
    Case("knot spacing of 80 µs", "convert default front-kick --options {in}/knots.yaml --out out",
         "transcription.knot_spacing_s (line 2): is 8e-05 s; expected 0.005 … 10 s"),
    Case("yes is not a boolean in YAML 1.2", "convert default front-kick --options {in}/jit_yes.yaml --out out",
         "solver.jit (line 2): expected true or false, got 'yes'"),
    Case("zero tolerance", "convert default front-kick --options {in}/tolerance0.yaml --out out",
         "solver.tolerance (line 2): is 0; expected 1e-14 … 1"),
    Case("a time cap of 30 years", "convert default front-kick --options {in}/cap.yaml --out out",
         "solver.time_cap_s (line 2): is 1e+09 s"),
    Case("malformed YAML", "convert default front-kick --options {in}/malformed.yaml --out out", "malformed YAML"),
    Case("options that are a list", "convert default front-kick --options {in}/a_list.yaml --out out",
         "expected a mapping of conversion options"),
    Case("options not UTF-8", "convert default front-kick --options {in}/binary.yaml --out out", "is not UTF-8 text"),
    Case("a folder as the options", "convert default front-kick --options {in}/folder.yaml --out out",
         "is a folder; expected a YAML file"),
    Case("missing options file", "convert default front-kick --options {in}/nope.yaml --out out", "file not found"),
    Case("BFGS for an inverse solve", "inverse default walk --options {in}/bfgs.yaml --out out",
         "inverse mode solves with IPOPT"),
    # ------------------------------------------------------------------ contact phases
    Case("overlapping contact phases", "convert default walk --contacts {in}/overlap.yaml --out out",
         "phases 0 (0.1–0.5 s) and 1 (0.4–0.8 s) of point 'heel_medial_r' overlap"),
    Case("a footprint 3 m above the ground", "convert default walk --contacts {in}/high.yaml --out out",
         "the footprint of 'heel_medial_r' is +3 m from the ground plane"),
    Case("a footprint 3 m up, inverse", "inverse default walk --contacts {in}/high.yaml --points 10 --out out",
         "+3 m from the ground plane"),
    Case("unknown contact point", "convert default walk --contacts {in}/unknown_point.yaml --out out",
         "unknown contact point 'heel_of_the_hand'"),
    Case("reversed contact phase", "convert default walk --contacts {in}/reversed.yaml --out out",
         "the phase is reversed or empty"),
    Case("contact phase outside the motion", "convert default walk --contacts {in}/outside.yaml --out out",
         "lies outside the motion"),
    Case("empty contacts file", "convert default walk --contacts {in}/empty_contacts.yaml --out out",
         "missing required key(s): contact_phases"),
    Case("misspelt contacts key", "convert default walk --contacts {in}/typo_key.yaml --out out",
         "contact_phase (line 1): unknown key"),
    # ------------------------------------------------------------------ result folders
    Case("--out empty", "convert default front-kick --out=", "--out is empty; give the name of a folder"),
    Case("--out is a file", "convert default front-kick --out out", "exists and is not a folder",
         setup={"out": "mine"}),
    Case("the user's own motion.mot in --out", "convert default front-kick --out out",
         "holds files no ocp run wrote (motion.mot); they are never replaced", setup={"out/": None, "out/motion.mot": "mine"}),
    Case("the user's own options.yaml in --out", "inverse default walk --out out",
         "holds files no ocp run wrote (options.yaml)", setup={"out/": None, "out/options.yaml": "mine"}),
    Case("the user's files in analyze --out", "analyze {in}/arm26.osim {in}/arm.mot --out out",
         "holds files no ocp run wrote (notes.txt)", setup={"out/": None, "out/notes.txt": "mine"}),
    Case("--out holds a run", "convert default front-kick --out out", "already holds a finished run; pass --overwrite",
         setup={"out/": None, "out/metrics.json": "{}"}),
    Case("a 300-character path component", f"convert default front-kick --out {LONG}/run",
         "is 300 bytes long; the file system allows 255"),
    Case("--out below a file", "inverse default walk --out afile/run", "is a file, not a folder",
         setup={"afile": "mine"}),
    Case("a built-in name that is not one", "convert default wakl --out out",
         "no such motion file, and not a built-in motion"),
    Case("markers given to convert", "convert default {shared}/opensim-models/gait2392_walk/subject01_walk1.trc --out out",
         "conversion needs model coordinates (.mot/.sto)"),
    Case("contacts with measured loads", f"inverse default walk --contacts {{in}}/overlap.yaml "
         f"--external-loads {MOCO}/grf_walk.xml --out out", "cannot be used together"),
]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    return make_inputs(tmp_path_factory.mktemp("bad_inputs"))


def _snapshot(*folders):
    out = {}
    for folder in folders:
        for root, dirs, files in os.walk(folder):
            for name in dirs + files:
                p = os.path.join(root, name)
                st = os.lstat(p)
                out[p] = (st.st_size, st.st_mtime_ns, os.path.isdir(p))
    return out


def _fill(argv: str, inputs, case_dir) -> list[str]:
    text = argv.replace("{in}", str(inputs)).replace("{case}", str(case_dir))
    return text.replace("{shared}", str(SHARED / "data")).split(" ")


def test_the_table_has_at_least_60_named_cases():
    assert len(CASES) >= 60
    assert len({c.name for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_bad_input(case, inputs, tmp_path, monkeypatch, capsys):
    for name, text in (case.setup or {}).items():
        if name.endswith("/"):
            (tmp_path / name).mkdir()
        else:
            (tmp_path / name).write_text(text)
    monkeypatch.chdir(tmp_path)
    before = _snapshot(inputs, tmp_path)
    with _no_warnings():
        try:
            rc = main(_fill(case.argv, inputs, tmp_path))
        except SystemExit as exc:        # argparse's own errors
            rc = exc.code
    out, err = capsys.readouterr()
    assert rc == case.code, err
    lines = err.strip("\n").split("\n")
    assert len(lines) == 1, err
    assert lines[0].startswith("ocp"), err
    assert case.expected in lines[0], err
    assert "Traceback" not in err and out == ""
    assert _snapshot(inputs, tmp_path) == before      # nothing written, nothing changed


class _no_warnings:
    """No Python warning may escape either (NumPy's RuntimeWarnings on
    duplicate time stamps were 8 lines of them)."""

    def __enter__(self):
        import warnings
        self._cm = warnings.catch_warnings(record=True)
        self._log = self._cm.__enter__()
        warnings.simplefilter("always")

    def __exit__(self, *exc):
        self._cm.__exit__(*exc)
        assert [str(w.message) for w in self._log] == []


# ------------------------------------------------------------------ situations in a child process
def _cli(*argv, cwd=PROJECT, **kw):
    env = dict(os.environ, PYTHONPATH=str(PROJECT))
    return subprocess.run([sys.executable, "-m", "ocp", *map(str, argv)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300, **kw)


CONVERT_INTO = ("import sys\nfrom ocp.cli.main import main\n"
                "sys.exit(main(['convert', 'default', 'front-kick', '--out', sys.argv[1]]))\n")


def test_a_read_only_out_is_one_line_before_any_solve(tmp_path):
    if not can_mount():
        pytest.skip("needs a private mount namespace for a read-only file system")
    ro = tmp_path / "ro"
    ro.mkdir()
    proc = run_python(CONVERT_INTO, mount=ro, read_only=True, args=(str(ro / "kick"),))
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line == (f"ocp: error: {ro}/kick: cannot write in '{ro}' (read-only file system); "
                    "choose a writable --out")
    assert proc.stdout == ""


def test_a_full_disk_is_one_line_before_any_solve(tmp_path):
    if not can_mount():
        pytest.skip("needs a private mount namespace for a small file system")
    disk = tmp_path / "disk"
    disk.mkdir()
    code = CONVERT_INTO.replace("sys.exit(", "rc = (") + \
        "import os\nprint(sorted(os.listdir(os.path.dirname(sys.argv[1]))))\nsys.exit(rc)\n"
    proc = run_python(code, mount=disk, size="1m", args=(str(disk / "kick"),))
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert "only 1.0 MB free on the file system of" in line and "a run needs at least 67.1 MB" in line
    assert proc.stdout.strip() == "[]"             # nothing in the small file system


def test_piping_into_head_ends_without_a_traceback(tmp_path):
    """The reader goes away before we write (as `| head` does)."""
    r, w = os.pipe()
    os.close(r)
    walk = SHARED / "data" / "opensim-models" / "gait2392_walk" / "subject01_walk1.trc"
    for argv in (("motion", "info", walk), ("motion", "info", walk, "--json"),
                 ("model", "info", "default", "--json")):
        proc = subprocess.run([sys.executable, "-m", "ocp", *map(str, argv)], cwd=PROJECT,
                              stdout=w, stderr=subprocess.PIPE, text=True, timeout=120)
        assert proc.returncode == 128 + signal.SIGPIPE, proc.stderr
        assert proc.stderr == ""
    os.close(w)


def test_a_folder_named_like_a_built_in_motion_is_not_the_motion(tmp_path):
    (tmp_path / "walk").mkdir()
    (tmp_path / "walk" / "notes.txt").write_text("a folder of the user's")
    proc = _cli("inverse", "default", "walk", "--points", 5, "--out", tmp_path / "res", cwd=tmp_path)
    assert proc.returncode in (0, 3), proc.stderr          # the built-in walk was solved
    assert "motion file not found" not in proc.stderr
    assert (tmp_path / "res" / "metrics.json").exists()
    assert sorted(p.name for p in (tmp_path / "walk").iterdir()) == ["notes.txt"]


def test_motion_info_json_is_valid_with_a_single_frame(inputs):
    import json
    proc = _cli("motion", "info", inputs / "one_row.mot", "--json")
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)                          # no NaN in it
    assert info["rate_hz"] is None and info["duration_s"] == 0.0
    text = _cli("motion", "info", inputs / "one_row.mot")
    assert "rate        n/a" in text.stdout and "nan" not in text.stdout.lower()


def test_contacts_read_the_motion_info_json_as_it_is(tmp_path):
    """`ocp motion info --model --json` output given back to --contacts."""
    ik = SHARED / "data" / "opensim-models" / "gait10dof18musc_walk" / "subject01_walk_IK.mot"
    model = SHARED / "data" / "opensim-models" / "models" / "gait10dof18musc.osim"
    info = _cli("motion", "info", ik, "--model", model, "--json")
    assert info.returncode == 0, info.stderr
    contacts = tmp_path / "contacts.json"
    contacts.write_text(info.stdout)
    from ocp.model import load_model
    from ocp.motion.contact_file import contact_phases_from_file
    from ocp.motion.coordinates import model_coordinates
    from ocp.motion.sto import read_sto
    m = load_model(str(model))
    times, q, _ = model_coordinates(read_sto(ik), m)
    phases = contact_phases_from_file(contacts, m, times, q)
    import json
    assert len(phases) == len(json.loads(info.stdout)["contact_phases"]) > 0


def test_inverse_on_densely_sampled_data_uses_two_points_per_span(tmp_path):
    """A 1000 Hz capture is not solved at every frame by default: 301 frames
    over 0.3 s are 30 spans of 10 ms, so 61 points."""
    import json

    import numpy as np

    from ocp.model.native import save_model
    from ocp.motion.sto import write_sto
    from ocp.motion.tables.coordinates import CoordinateTable
    from tests.convert.test_known_cases import muscle_pendulum, swing
    model = tmp_path / "pendulum.json"
    save_model(muscle_pendulum(), model)
    t = np.linspace(0.0, 0.3, 301)
    motion = tmp_path / "swing.mot"
    write_sto(motion, CoordinateTable(time=t, labels=("theta",), data=swing(t)[:, None],
                                      in_degrees=False))
    proc = _cli("inverse", model, motion, "--out", tmp_path / "res")
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "res" / "metrics.json").read_text())["n_collocation"] == 61


def test_warnings_speak_the_command_line(tmp_path):
    """No warning names a Python argument or method the CLI does not offer."""
    trc = (SHARED / "data" / "opensim-models" / "arm26" / "arm26_elbow_flex.trc").read_text().splitlines()
    fields = trc[8].split("\t")
    fields[2:5] = ["", "", ""]                  # a gap in the first marker
    trc[8] = "\t".join(fields)
    gappy = tmp_path / "gappy.trc"
    gappy.write_text("\n".join(trc) + "\n")
    sto = tmp_path / "nan.mot"
    sto.write_text("m\nversion=1\ninDegrees=yes\nendheader\ntime\ta\n0\t1\n0.1\tnan\n")
    bvh = SHARED / "data" / "bandai-namco-NC" / "dataset-1_walk_normal_001.bvh"
    texts = []
    for f in (gappy, sto, bvh):
        proc = _cli("motion", "info", f)
        assert proc.returncode == 0, proc.stderr
        texts.append(proc.stdout)
    text = "\n".join(texts)
    assert "warning:" in text and "gap is r_acromion at" in text
    for python in ("length_unit=", ".gaps()", "check_finite()", "MarkerTable", "CoordinateTable"):
        assert python not in text, python
