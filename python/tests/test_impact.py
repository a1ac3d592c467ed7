"""shct.impact_metrics against `shct impact` on the same files: the CSV the CLI writes,
byte for byte, and every dict value to the CSV's last printed digit (7 significant)."""

import csv
import io

import numpy as np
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


def test_trials_in_memory_as_the_cli(campaign, tmp_path):
    trials = [str(campaign / ("impact_%d.csv" % k)) for k in range(1, IMPACTS + 1)]
    run_cli("impact", "--calibration=%s" % (campaign / "helmet.json"),
            "--rest=%s" % (campaign / "rest.csv"), "--trial=" + ",".join(trials),
            "--sigma_draws=20", "--method=ml", "--out=%s" % (tmp_path / "i.csv"))
    text = (tmp_path / "i.csv").read_text()
    cal = shct.Calibration.load(campaign / "helmet.json")
    rest = shct.read_trial(campaign / "rest.csv")
    # shct.Trials (named by their paths): the CLI's CSV byte for byte.
    r = shct.impact_metrics([shct.read_trial(t) for t in trials], calibration=cal,
                            rest=rest, sigma_draws=20, method="ml")
    assert r.csv == text
    check_rows(r, text)
    # Arrays (the stated layouts: a dict of columns; a 2-D array of t then
    # calibration.channels), the rest too: the same numbers, the rows named by position.
    names = ["t"] + cal.channels
    first, second = (shct.read_trial(t) for t in trials)
    as_dict = {n: np.array(first[n]) for n in names}
    as_matrix = np.column_stack([second[n] for n in names])
    rest_matrix = np.column_stack([rest[n] for n in names])
    arrays = shct.impact_metrics([as_dict, as_matrix], calibration=cal, rest=rest_matrix,
                                 sigma_draws=20, method="ml")
    assert [a["trial"] for a in arrays] == ["trial[0] (arrays)", "trial[1] (arrays)"]
    for a, b in zip(arrays, r):
        assert {k: v for k, v in a.items() if k != "trial"} == \
            {k: v for k, v in b.items() if k != "trial"}
    with pytest.raises(ValueError) as e:  # a channel missing from the arrays
        del as_dict[cal.channels[0]]
        shct.impact_metrics(as_dict, calibration=cal, rest=rest, sigma_draws=0)
    assert cal.channels[0] in str(e.value)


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
    calibrated = ["--calibration=%s" % (campaign / "helmet.json"),
                  "--rest=%s" % (campaign / "rest.csv"),
                  "--trial=%s" % (campaign / "impact_1.csv")]
    for kwargs, flag in [({"on_inconsistent": "ignore"}, "--on_inconsistent=ignore"),
                         ({"consistency_false_alarm": 0}, "--consistency_false_alarm=0"),
                         ({"consistency_window_frames": 1},
                          "--consistency_window_frames=1")]:
        expected = cli_error("impact", *calibrated, "--out=%s" % (tmp_path / "i.csv"), flag)
        with pytest.raises(ValueError) as e:
            shct.impact_metrics(campaign / "impact_1.csv", calibration=campaign / "helmet.json",
                                rest=campaign / "rest.csv", **kwargs)
        assert str(e.value) == expected, flag
    with pytest.raises(ValueError):
        shct.impact_metrics(kinematics=[k], calibration=campaign / "helmet.json")
    with pytest.raises(OSError):
        shct.impact_metrics(kinematics=[str(tmp_path / "missing.csv")])
