"""shct.impact_metrics against `shct impact` on the same files: the CSV the CLI writes,
byte for byte, and every dict value to the CSV's last printed digit (7 significant)."""

import csv
import io

import pytest

import shct
from conftest import IMPACTS, cli_error, run_cli


def check_rows(rows, text):
    table = list(csv.DictReader(io.StringIO(text)))
    assert len(rows) == len(table)
    for row, line in zip(rows, table):
        assert list(row) == list(line)  # the CSV's columns, in order
        for key, field in line.items():
            value = row[key]
            if value is None:
                assert field == ""
            elif isinstance(value, str):
                assert value == field
            elif isinstance(value, int):
                assert str(value) == field
            else:
                assert float(field) == float("%.7g" % value), key


def test_calibrated_trials_as_the_cli(campaign, tmp_path):
    trials = [str(campaign / ("impact_%d.csv" % k)) for k in range(1, IMPACTS + 1)]
    _, out, _ = run_cli("impact", "--calibration=%s" % (campaign / "helmet.json"),
                        "--rest=%s" % (campaign / "rest.csv"), "--trial=" + ",".join(trials),
                        "--sigma_draws=20", "--out=%s" % (tmp_path / "i.csv"))
    r = shct.impact_metrics(trials, calibration=campaign / "helmet.json",
                            rest=campaign / "rest.csv", sigma_draws=20)
    text = (tmp_path / "i.csv").read_text()
    assert r.csv == text
    check_rows(r, text)
    assert r[0]["hic15_sigma"] > 0
    for line in r.summaries + [r.rest_attitude, r.sigma]:
        assert line in out


def test_kinematics_files_as_the_cli(campaign, tmp_path):
    k = tmp_path / "k1.csv"
    run_cli("kinematics", "--calibration=%s" % (campaign / "helmet.json"),
            "--rest=%s" % (campaign / "rest.csv"), "--trial=%s" % (campaign / "impact_1.csv"),
            "--sigma", "--out=%s" % k)
    run_cli("impact", "--kinematics=%s" % k, "--sigma_draws=20", "--a_cfc=600",
            "--cfc_standard=iso", "--out=%s" % (tmp_path / "i.csv"))
    r = shct.impact_metrics(kinematics=[k], sigma_draws=20, a_cfc=600, cfc_standard="iso")
    assert r.csv == (tmp_path / "i.csv").read_text()
    check_rows(r, r.csv)


def test_errors_carry_the_cli_message(campaign, tmp_path):
    k = str(campaign / "dp_verify_truth.csv")
    for kwargs, flag in [({"sigma_draws": 1}, "--sigma_draws=1"),
                         ({"cfc_standard": "x"}, "--cfc_standard=x"),
                         ({"a_cfc": -1}, "--a_cfc=-1")]:
        expected = cli_error("impact", "--kinematics=" + k, "--out=%s" % (tmp_path / "i.csv"),
                             flag)
        with pytest.raises(ValueError) as e:
            shct.impact_metrics(kinematics=[k], **kwargs)
        assert str(e.value) == expected
    with pytest.raises(ValueError):
        shct.impact_metrics(kinematics=[k], calibration=campaign / "helmet.json")
    with pytest.raises(OSError):
        shct.impact_metrics(kinematics=[str(tmp_path / "missing.csv")])
