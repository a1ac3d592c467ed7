"""shct.Calibration against the JSON file the CLI wrote (read with the json module, the
independent reader) and the CLI's .mat; errors."""

import json

import numpy as np
import pytest

import shct
from conftest import cli_error, run_cli


def test_attributes_and_sigma_as_the_json(campaign):
    path = campaign / "helmet.json"
    c = shct.Calibration.load(path)
    j = json.loads(path.read_text())
    assert c.path == str(path)
    assert c.channels == [a["channel"] for a in j["accelerometers"]] + [
        g["channel"] for g in j["gyroscopes"]]
    for a, ja in zip(c.accelerometers, j["accelerometers"]):
        assert a.channel == ja["channel"]
        assert a.sensitivity == ja["sensitivity"] and a.offset == ja["offset"]
        np.testing.assert_array_equal(a.axis, ja["axis"])
        np.testing.assert_array_equal(a.position_mm, ja["position_mm"])
        assert a.std is not None and a.health is None
    for g in c.gyroscopes:
        assert g.std["sensitivity"] > 0
    assert c.provenance == j["provenance"]
    assert c.covariance == j.get("covariance")
    assert "uncertainty_budget" in json.dumps(c.provenance)
    assert c["acc_1"].channel == "acc_1"
    with pytest.raises(KeyError):
        c["acc_99"]


def test_save_and_mat_as_the_cli(campaign, tmp_path):
    c = shct.Calibration.load(campaign / "helmet.json")
    c.save(tmp_path / "copy.json")
    assert json.loads((tmp_path / "copy.json").read_text()) == json.loads(
        (campaign / "helmet.json").read_text())
    # .mat: the bytes of `shct save-cluster --mat` are not comparable (a timestamp in
    # the header); the contents read back are.
    c.to_mat(tmp_path / "py.mat")
    run_cli("save-cluster", "--accel=%s" % (campaign / "A.json"),
            "--gyro=%s" % (campaign / "G.json"), "--out=%s" % (tmp_path / "cli.json"),
            "--mat=%s" % (tmp_path / "cli.mat"))
    py, cli = shct.Calibration.load(tmp_path / "py.mat"), shct.Calibration.load(
        tmp_path / "cli.mat")
    for a, b in zip(py.accelerometers + py.gyroscopes, cli.accelerometers + cli.gyroscopes):
        assert (a.channel, a.sensitivity, a.offset) == (b.channel, b.sensitivity, b.offset)
        np.testing.assert_array_equal(a.axis, b.axis)


def test_errors(campaign, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "shct-calibration/1", "accelerometers": [}')
    # The CLI's message for the same file (kinematics reads the calibration first).
    expected = cli_error("kinematics", "--calibration=%s" % bad,
                         "--rest=%s" % (campaign / "rest.csv"),
                         "--trial=%s" % (campaign / "dp_verify.csv"),
                         "--out=%s" % (tmp_path / "k.csv"))
    with pytest.raises(ValueError) as e:
        shct.Calibration.load(bad)
    assert str(e.value) == expected
    with pytest.raises(OSError):
        shct.Calibration.load(tmp_path / "missing.json")
    c = shct.Calibration.load(campaign / "helmet.json")
    with pytest.raises(OSError):
        c.save(tmp_path / "no_such_folder" / "c.json")
