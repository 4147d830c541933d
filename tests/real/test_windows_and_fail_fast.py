"""A window of a real capture imported as well as the whole clip, and a
conversion that cannot finish saying why in one line (issue 13, item 4)."""
import json

import numpy as np

from ocp.cli.main import main
from ocp.model.store import load_model
from ocp.motion.sto import read_sto
from tests.conftest import shared_file


def test_a_window_cut_mid_motion_starts_from_the_clip_not_from_a_guess(tmp_path, capsys):
    """The Bandai kick from 1.0 s: IK started at the window's first frame
    put the left leg in a mirrored branch (knee +15° past its +10° limit,
    hip rotated 120°, marker RMS 1.07 cm, the floor 6.8 cm off and one
    contact phase in 2 s); followed from the clip's first frame it is the
    whole-clip import's pose."""
    bvh = shared_file("data", "bandai-namco-NC", "dataset-1_kick_normal_001.bvh")
    mot = tmp_path / "k.mot"
    assert main(["motion", "import", str(bvh), "--t0", "1.0", "--t1", "3.0", "--model", "default",
                 "--json", "-o", str(mot)]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["marker_rms_m"] < 0.006 and report["marker_max_m"] < 0.025
    model = load_model(str(tmp_path / "k.body.json"))
    rotational = [c.name for c in model.coordinates if c.motion_type == "rotational"]
    table = read_sto(str(mot)).to_radians(rotational)
    for c in ("knee_angle_l", "knee_angle_r", "hip_rotation_l"):
        lo, hi = model.coordinate(c).range
        q = table.column(c)
        assert np.all((q > lo - 0.02) & (q < hi + 0.02)), c


def test_a_conversion_that_cannot_finish_says_why_in_one_line(tmp_path, capsys):
    c3d = shared_file("data", "opensim-core", "c3d", "walking2.c3d")
    mot = tmp_path / "w.mot"
    assert main(["motion", "import", str(c3d), "--mapping", "plug_in_gait_c3d", "--static", str(c3d),
                 "--t0", "2", "--t1", "2.6", "--model", "default", "-o", str(mot)]) == 0
    opts = tmp_path / "few.yaml"
    opts.write_text("solver:\n  max_iterations: 3\n")
    out = tmp_path / "run"
    capsys.readouterr()
    assert main(["convert", "default", str(mot), "--options", str(opts), "--out", str(out)]) == 3
    err = capsys.readouterr().err.strip().splitlines()[-1]
    # which limit, and what is left: the constraint row or the largest τ_ext, where and when
    assert "Maximum_Iterations_Exceeded after 3 iterations" in err
    assert ("largest violation" in err or "largest τ_ext" in err or "largest balance residual" in err)
    assert "t = " in err and str(out) in err
    assert json.loads((out / "metrics.json").read_text())["converged"] is False
