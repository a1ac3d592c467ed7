"""The calibration procedures against their CLI commands on the same session: the same
calibration JSON (read back with the json module) and the same printed table."""

import json

import pytest

import shct
from conftest import cli_error, run_cli


def same_json(calibration, tmp_path, cli_path):
    calibration.save(tmp_path / "py.json")
    py = json.loads((tmp_path / "py.json").read_text())
    cli = json.loads(cli_path.read_text())
    for j in (py, cli):  # how long it ran (refine's provenance says)
        j.get("provenance", {}).pop("timing_s", None)
        j.get("provenance", {}).get("solver", {}).pop("seconds", None)
    assert py == cli


def test_dp_gyro_as_the_cli(campaign, tmp_path):
    s = campaign / "session.yaml"
    a = shct.calibrate_dp(s)
    same_json(a, tmp_path, campaign / "A.json")
    g = shct.calibrate_gyro(str(s))
    same_json(g, tmp_path, campaign / "G.json")
    _, out, _ = run_cli("calibrate-dp", "--session=%s" % s, "--out=%s" % (tmp_path / "a.json"))
    assert a.summary in out


def test_so_mp_refine_as_the_cli(campaign, tmp_path):
    s = campaign / "session.yaml"
    run_cli("calibrate-so", "--session=%s" % s, "--out=%s" % (tmp_path / "so.json"))
    so = shct.calibrate_so(s)
    same_json(so, tmp_path, tmp_path / "so.json")
    run_cli("calibrate-mp", "--session=%s" % s, "--positions=%s" % (tmp_path / "so.json"),
            "--out=%s" % (tmp_path / "mp.json"))
    same_json(shct.calibrate_mp(s, positions=so), tmp_path, tmp_path / "mp.json")
    run_cli("refine", "--session=%s" % s, "--out=%s" % (tmp_path / "r.json"))
    same_json(shct.refine([s]), tmp_path, tmp_path / "r.json")


def test_errors_carry_the_cli_message(campaign, tmp_path):
    s = str(campaign / "session.yaml")
    for call, args in [(lambda: shct.calibrate_dp(s, encoder_cutoff_hz=-1),
                        ["calibrate-dp", "--encoder_cutoff_hz=-1"]),
                       (lambda: shct.refine(s, loss="l2"), ["refine", "--loss=l2"]),
                       (lambda: shct.calibrate_so(s, exclude_channels=["acc_99"]),
                        ["calibrate-so", "--exclude_channels=acc_99"])]:
        expected = cli_error(args[0], "--session=" + s, "--out=%s" % (tmp_path / "o.json"),
                             *args[1:])
        with pytest.raises(ValueError) as e:
            call()
        assert str(e.value) == expected
    with pytest.raises(OSError):
        shct.calibrate_dp(tmp_path / "missing.yaml")


def test_static_as_the_cli(tmp_path):
    d = tmp_path / "mp"
    run_cli("simulate", "--out=%s" % d, "--seed=5", "--duration_scale=0.1", "--multipos")
    s, ref = d / "session.yaml", d / "truth.json"
    _, out, _ = run_cli("calibrate-static", "--session=%s" % s, "--reference=%s" % ref,
                        "--out=%s" % (tmp_path / "c.json"))
    c = shct.calibrate_static(s, reference=str(ref))
    same_json(c, tmp_path, tmp_path / "c.json")
    assert c.summary.splitlines()[-1] in out  # the drift table's verdict
    expected = cli_error("calibrate-static", "--session=%s" % s,
                         "--out=%s" % (tmp_path / "o.json"), "--drift_sigmas=0")
    with pytest.raises(ValueError) as e:
        shct.calibrate_static(s, drift_sigmas=0)
    assert str(e.value) == expected
