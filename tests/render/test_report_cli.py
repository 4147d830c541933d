"""``ocp render`` end to end: the figures folder, the self-contained report,
one-line errors, and never replacing a user's file."""
from __future__ import annotations

import base64
import io
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from ocp.cli.main import main

from .conftest import variance

FAST = ["--fps", "8", "--size", "320", "240", "--poses", "3"]
CHROMIUM = Path("/usr/bin/chromium")


def _run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def rendered(kick_model_dir):
    """All outputs of one run, through the command line (subprocess: a fresh VTK)."""
    proc = subprocess.run([sys.executable, "-m", "ocp", "render", str(kick_model_dir), *FAST,
                           "--bench", "results/bench/latest.json"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return kick_model_dir / "figures", proc.stdout.split()


def test_all_outputs_are_written(rendered):
    folder, printed = rendered
    expected = {"strobe.png", "animation.mp4", "animation.gif", "residuals.png", "activations.png",
                "joint_angles.png", "ground_reactions.png", "zmp.png", "solver_timing.png", "report.html",
                "viewer.html"}
    assert {Path(p).name for p in printed} == expected
    assert expected <= {p.name for p in folder.iterdir()}
    img = iio.imread(folder / "strobe.png")
    assert img.shape[:2] == (520, 1280) and variance(img) > 20
    assert oct((folder / "animation.mp4").stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask():
    m = os.umask(0)
    os.umask(m)
    return m


def test_report_is_self_contained_with_metrics_and_images(rendered, kick_model_dir):
    folder, _ = rendered
    page = (folder / "report.html").read_text()
    metrics = json.loads((kick_model_dir / "metrics.json").read_text())
    assert f"{metrics['tracking_rms_deg']:.4g}" in page
    assert f"{metrics['tau_ext_rms']:.4g}" in page
    assert "Solve_Succeeded" in page
    srcs = re.findall(r'src="([^"]+)"', page)
    assert srcs and all(s.startswith("data:") for s in srcs)    # nothing outside the file
    assert "http://" not in page and "https://" not in page
    images = 0
    for s in srcs:
        mime, b64 = re.match(r"data:([^;]+);base64,(.*)", s).groups()
        data = base64.b64decode(b64)
        img = iio.imread(io.BytesIO(data), index=None if mime == "image/gif" else None)
        arr = np.asarray(img)
        assert arr.size > 10000 and variance(arr) > 10
        images += 1
    assert images >= 8   # strobe, animation, 5 plots, solver timing
    assert '<canvas id="ocp-view"' in page and "ocp-view-data" in page


@pytest.mark.skipif(not CHROMIUM.exists(), reason="needs Debian's chromium (.ci/run installs it)")
def test_report_opens_in_headless_chromium(rendered, tmp_path):
    folder, _ = rendered
    shot = tmp_path / "shot.png"
    profile = tempfile.mkdtemp()
    try:
        subprocess.run([str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        "--no-first-run", f"--user-data-dir={profile}", "--window-size=1280,1400",
                        "--hide-scrollbars", f"--screenshot={shot}", (folder / "report.html").as_uri()],
                       capture_output=True, timeout=300, check=False)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    img = iio.imread(shot)[..., :3]
    assert img.shape[:2] == (1400, 1280)
    # The strobe sits under the title: the band below the heading is a picture, not blank page.
    band = img[120:700]
    assert variance(band) > 25
    strobe = iio.imread(folder / "strobe.png")[..., :3]
    # Its colours are there: the ground's tone (the commonest colour of the
    # strobe's bottom rows) covers a real part of the band.
    values, counts = np.unique(strobe[-30:].reshape(-1, 3), axis=0, return_counts=True)
    tone = values[counts.argmax()].astype(int)
    sand = np.abs(band.astype(int) - tone).max(axis=-1) < 16
    assert sand.mean() > 0.02


def _chromium_shot(page: Path, shot: Path, size=(1280, 1400), extra=()):
    return _chromium_shot_url(page.as_uri(), shot, size, extra)


def _chromium_shot_url(url: str, shot: Path, size=(1280, 1400), extra=()):
    profile = tempfile.mkdtemp()
    try:
        subprocess.run([str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        "--no-first-run", f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
                        "--hide-scrollbars", *extra, f"--screenshot={shot}", url],
                       capture_output=True, timeout=300, check=False)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    return iio.imread(shot)[..., :3]


@pytest.mark.skipif(not CHROMIUM.exists(), reason="needs Debian's chromium (.ci/run installs it)")
def test_interactive_view_draws_the_body_and_plays(rendered, tmp_path):
    folder, _ = rendered
    page = folder / "viewer.html"
    def shot(name, hash_="", budget=500):
        url = page.as_uri() + hash_
        return _chromium_shot_url(url, tmp_path / name, (1000, 700), [f"--virtual-time-budget={budget}"])

    start = shot("a.png", "#t=0")
    canvas = start[10:600, 10:960]
    drawn = np.abs(canvas.astype(int) - 255).max(axis=-1) > 40
    assert 0.02 < drawn.mean() < 0.6                      # a body and the grid, on white
    moved = lambda img: np.abs(img[10:600, 10:960].astype(int) - canvas).max(axis=-1).__gt__(40).mean()
    # 0.7 s into the kick the body is elsewhere (the view opened paused there) ...
    assert moved(shot("b.png", "#t=0.7")) > 0.003
    # ... and opened without a time, it plays.  Headless Chromium's virtual
    # time drives the animation frames only as fast as the machine lets it:
    # under two busy test workers a 2.5 s budget once showed the first frame
    # still, so a longer budget is tried before the page is said not to play.
    played = []
    for budget in (2500, 8000):
        played.append(moved(shot(f"c{budget}.png", "", budget=budget)))
        if played[-1] > 0.003:
            break
    assert max(played) > 0.003, played


def test_viewer_data_is_the_motion(kick_run):
    from ocp.render.viewer import viewer_data
    from ocp.render.scene import Scene
    d = viewer_data(kick_run, fps=5)
    n, nb = len(d["t"]), len(d["bodies"])
    mats = np.frombuffer(base64.b64decode(d["matrices"]), "<f4").reshape(n, nb, 4, 4).transpose(0, 1, 3, 2)
    with Scene(kick_run, (16, 16)) as sc:
        ps = sc.poses_at(kick_run.t0 + np.asarray(d["t"]))
        ref = ps.poses.matrices("femur_r")
        segs = [sum(len(l) - 1 for l in frame.values()) for frame in ps.muscles]
    assert np.allclose(mats[:, d["bodies"].index("femur_r")], ref, atol=1e-6)
    assert np.diff(d["muscles"]["offsets"]).tolist() == [2 * k for k in segs]
    assert d["fps"] == 5 and d["t"][1] == pytest.approx(0.2)


def test_render_refuses_to_replace_a_users_file(kick_dir, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(kick_dir, run, ignore=shutil.ignore_patterns("figures"))
    (run / "figures").mkdir()
    mine = run / "figures" / "strobe.png"
    mine.write_bytes(b"my own picture")
    rc, out, err = _run(capsys, "render", run, "--model", "default", "--what", "strobe", *FAST)
    assert rc == 2 and err.count("\n") == 1 and "strobe.png" in err and "not written by" in err
    assert mine.read_bytes() == b"my own picture"
    mine.unlink()
    rc, out, err = _run(capsys, "render", run, "--model", "default", "--what", "strobe", *FAST)
    assert rc == 0, err
    first = mine.read_bytes()
    # Its own files it may replace; one the user changed, no more.
    rc, _, err = _run(capsys, "render", run, "--model", "default", "--what", "strobe", *FAST)
    assert rc == 0, err
    mine.write_bytes(first + b"edited")
    rc, _, err = _run(capsys, "render", run, "--model", "default", "--what", "strobe", *FAST)
    assert rc == 2 and mine.read_bytes() == first + b"edited"


@pytest.mark.parametrize("case, message", [
    ("missing", "no such run folder"),
    ("empty", "missing metrics.json"),
    ("no_model", "no model.json; name the body"),
    ("bad_metrics", "cannot read"),
])
def test_bad_run_folders_are_one_line(kick_dir, tmp_path, capsys, case, message):
    run = tmp_path / "run"
    args = []
    if case == "empty":
        run.mkdir()
        args = ["--model", "default"]
    elif case in ("no_model", "bad_metrics"):
        shutil.copytree(kick_dir, run, ignore=shutil.ignore_patterns("figures", "model.json"))
        if case == "bad_metrics":
            (run / "metrics.json").write_text("{not json")
            args = ["--model", "default"]
    rc, out, err = _run(capsys, "render", run, "--what", "plots", *args)
    assert rc == 2 and err.count("\n") == 1 and message in err, err
    assert not (run / "figures").exists()


def test_a_model_without_the_runs_coordinates_is_refused(kick_dir, tmp_path, capsys, shared_data):
    osim = shared_data / "opensim-models" / "models" / "arm26.osim"
    rc, _, err = _run(capsys, "render", kick_dir, "--model", osim, "--what", "plots", "--out", tmp_path / "f")
    assert rc == 2 and "lacks the run's coordinates" in err and err.count("\n") == 1


def test_series_folder_gets_fatigue_panels_and_report(kick_model_dir, tmp_path, capsys):
    series = tmp_path / "series"
    for i in (1, 2, 3):
        shutil.copytree(kick_model_dir, series / f"rep-{i:03d}", ignore=shutil.ignore_patterns("figures"))
    muscles = ["soleus_r", "vas_lat_r"]
    reps = [{"index": i, "run": f"rep-{i:03d}", "force_scale": [1 - 0.1 * i, 1 - 0.05 * i],
             "state": [0.1 * i, 0.05 * i]} for i in (1, 2, 3)]
    (series / "series.json").write_text(json.dumps({"muscles": muscles, "repetitions": reps}))
    rc, out, err = _run(capsys, "render", series, "--poses", "2")
    assert rc == 0, err
    names = {Path(p).name for p in out.split()}
    assert names == {"fatigue.png", "panels.png", "report.html"}
    panels = iio.imread(series / "figures" / "panels.png")
    assert panels.shape[0] == 3 * int(520 * 0.8) and variance(panels) > 20


def test_report_alone_writes_only_the_report(kick_run, tmp_path):
    from ocp.render.pipeline import Settings, render_run
    s = Settings(fps=5, size=(160, 128), strobe_size=(320, 160), poses=2)
    written = render_run(kick_run, tmp_path / "f", "report", s)
    assert [p.name for p in written] == ["report.html"]
    assert {p.name for p in (tmp_path / "f").iterdir()} == {"report.html", ".ocp-render.json", ".ocp-run.json"}
    assert "data:image/gif;base64," in (tmp_path / "f" / "report.html").read_text()
