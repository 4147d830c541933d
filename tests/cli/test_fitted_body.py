"""The body an import fits travels with the motion: written beside it,
recorded in its header, used by ``ocp convert`` from the same model;
implausible sizes reported."""
import json

from ocp.cli.main import main
from ocp.model.native import load_native
from ocp.motion.fitted_body import BODY_KEY, FROM_KEY, implausible_sizes, recorded_body
from ocp.motion.sto import read_sto
from tests.conftest import shared_file


def test_bandai_import_records_its_body_and_convert_reads_the_record(tmp_path, capsys):
    bvh = shared_file("data", "bandai-namco-NC", "dataset-1_kick_normal_001.bvh")
    out = tmp_path / "k.mot"
    assert main(["motion", "import", str(bvh), "--model", "default", "--t0", "1.5", "--t1", "1.7",
                 "-o", str(out), "--json"]) == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out.strip().splitlines()[-1])
    body = tmp_path / "k.body.json"
    assert summary["model_output"] == str(body)
    assert load_native(body).total_mass == summary["total_mass_kg"]
    meta = read_sto(out).metadata
    assert meta[BODY_KEY] == "k.body.json" and meta[FROM_KEY] == "default"
    assert recorded_body(meta, out, "default") == body
    assert recorded_body(meta, out, "other.osim") is None        # another model: taken as given
    # the Bandai rig's torso does not match the model's (× 0.60): reported, one line each
    assert any("torso" in w for w in summary["size_warnings"])
    assert len(cap.err.strip().splitlines()) == len(summary["size_warnings"])
    # inverse and analyze take it too (a new user's check on the 75 kg default
    # body needed 725 N of ground force where the fitted 45 kg body needs 433 N)
    fitted_kg = summary["total_mass_kg"]
    assert main(["inverse", "default", str(out), "--out", str(tmp_path / "inv")]) == 0
    assert "checking on the body fitted at import" in capsys.readouterr().err
    assert json.loads((tmp_path / "inv" / "problem.json").read_text())["model_source"] == str(body)
    assert load_native(tmp_path / "inv" / "model.json").total_mass == fitted_kg
    assert main(["analyze", "default", str(out), "-o", str(tmp_path / "an")]) == 0
    assert "analysing on the body fitted at import" in capsys.readouterr().err
    assert main(["inverse", "default", str(out), "--as-given", "--out", str(tmp_path / "inv2")]) == 0
    assert "fitted at import" not in capsys.readouterr().err
    assert load_native(tmp_path / "inv2" / "model.json").total_mass != fitted_kg
    body.unlink()
    res = tmp_path / "run"
    assert main(["convert", "default", str(out), "--out", str(res)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "k.body.json" in err[0] and "--as-given" in err[0]
    assert not res.exists()


def test_implausible_sizes():
    assert implausible_sizes(75.0, {"femur_r": [1.0, 1.1, 1.0]}) == []
    w = implausible_sizes(20.0, {"torso": [0.6, 0.6, 0.6], "femur_r": [1.0, 1.0, 1.0]})
    assert len(w) == 2 and "20.0 kg" in w[0] and "torso × 0.60" in w[1] and "femur" not in w[1]
