"""shct.kinematics against `shct kinematics` on the same files: every column equal to
the last digit the CLI prints (its fixed decimals, io/kinematics_csv.cc: t 1e-7 s, ω̇
1e-4 rad/s², a 1e-3 mm/s², ω 1e-7 rad/s, split correlations 1e-6, χ² 1e-3); arrays given
directly; errors; the verdicts."""

import numpy as np
import pytest

import shct
from conftest import cli_error, read_csv_columns, run_cli

DECIMALS = {"t": 7, "wdot": 4, "a": 3, "w": 7}


def decimals_of(name):
    if name.startswith("corr_cal_"):
        return 6
    if name == "consistency_chi2":  # the frame's consistency χ² (issue 19), 1e-3
        return 3
    for prefix in ("sigma_cal_", "sigma_noise_", "sigma_"):
        if name.startswith(prefix):
            name = name[len(prefix):]
    return DECIMALS[name.rsplit("_", 1)[0]] if name != "t" else 7


def fixed_integers(values, d):
    """The integers the CLI writes (io/kinematics_csv.cc WriteFixed: v·10^d rounded
    half away from zero) computed from the Python values."""
    scaled = np.asarray(values) * float(10 ** d)
    n = np.trunc(scaled)
    rest = scaled - n
    return (n + (rest >= 0.5) - (rest <= -0.5)).astype(np.int64)


def text_integers(fields, d):
    """The CLI's decimal strings as integers of 10^-d (exact, no float parse)."""
    out = []
    for s in fields:
        neg = s.startswith("-")
        whole, _, frac = s.lstrip("-").partition(".")
        v = int(whole) * 10 ** d + int(frac.ljust(d, "0") or 0)
        out.append(-v if neg else v)
    return np.array(out, dtype=np.int64)


def assert_as_cli(result, path):
    text = read_csv_columns(path)
    assert result.columns.names == list(text)
    for name in text:
        if name == "saturated":
            np.testing.assert_array_equal(result.saturated, np.array(text[name], dtype=int))
            continue
        d = decimals_of(name)
        np.testing.assert_array_equal(fixed_integers(result[name], d),
                                      text_integers(text[name], d), err_msg=name)


def cli_kinematics(campaign, out, *flags):
    return run_cli("kinematics", "--calibration=%s" % (campaign / "helmet.json"),
                   "--rest=%s" % (campaign / "rest.csv"),
                   "--trial=%s" % (campaign / "dp_verify.csv"), "--out=%s" % out, *flags)


def test_pinv_as_the_cli(campaign, tmp_path):
    _, out, _ = cli_kinematics(campaign, tmp_path / "k.csv")
    k = shct.kinematics(str(campaign / "helmet.json"), campaign / "rest.csv",
                        campaign / "dp_verify.csv")
    assert_as_cli(k, tmp_path / "k.csv")
    assert k.wdot.shape == (k.frames, 3) and k.sigma_a is None
    np.testing.assert_array_equal(k.a[:, 1], k["a_y"])
    assert k.rest_attitude in out  # the verdict the CLI prints


def test_ml_sigma_point_as_the_cli(campaign, tmp_path):
    cli_kinematics(campaign, tmp_path / "k.csv", "--method=ml", "--sigma",
                   "--point_mm=10,-20,30")
    c = shct.Calibration.load(campaign / "helmet.json")
    k = shct.kinematics(c, shct.read_trial(campaign / "rest.csv"),
                        campaign / "dp_verify.csv", method="ml", sigma=True,
                        point_mm=(10, -20, 30), threads=1)
    assert_as_cli(k, tmp_path / "k.csv")
    assert k.sigma_w.shape == (k.frames, 3) and (k.sigma_w > 0).all()


def test_arrays_and_exclusion_as_the_cli(campaign, tmp_path):
    _, out, err = cli_kinematics(campaign, tmp_path / "k.csv", "--exclude_channels=acc_7")
    c = shct.Calibration.load(campaign / "helmet.json")
    rest = shct.read_trial(campaign / "rest.csv")
    trial = shct.read_trial(campaign / "dp_verify.csv")
    # The stated layouts: a dict of columns, and an (N, 1 + channels) array.
    as_dict = {n: np.array(rest[n]) for n in ["t"] + c.channels}
    as_matrix = np.column_stack([trial[n] for n in ["t"] + c.channels])
    k = shct.kinematics(c, as_dict, as_matrix, exclude_channels=["acc_7"])
    assert_as_cli(k, tmp_path / "k.csv")
    assert k.exclusion and k.exclusion.splitlines()[0] in err


def test_errors_carry_the_cli_message(campaign, tmp_path):
    # A moving "rest" trial.
    expected = cli_error("kinematics", "--calibration=%s" % (campaign / "helmet.json"),
                         "--rest=%s" % (campaign / "dp_verify.csv"),
                         "--trial=%s" % (campaign / "dp_verify.csv"),
                         "--out=%s" % (tmp_path / "k.csv"))
    with pytest.raises(ValueError) as e:
        shct.kinematics(campaign / "helmet.json", campaign / "dp_verify.csv",
                        campaign / "dp_verify.csv")
    assert str(e.value) == expected
    for kwargs, flag in [({"method": "fast"}, "--method=fast"),
                         ({"point_mm": "1,2"}, "--point_mm=1,2"),
                         ({"threads": -1}, "--threads=-1"),
                         ({"rest_max_noise_ratio": -1}, "--rest_max_noise_ratio=-1"),
                         ({"on_inconsistent": "ignore"}, "--on_inconsistent=ignore"),
                         ({"consistency_false_alarm": 0.6}, "--consistency_false_alarm=0.6"),
                         ({"consistency_window_frames": 5},
                          "--consistency_window_frames=5")]:
        expected = cli_error("kinematics", "--calibration=%s" % (campaign / "helmet.json"),
                             "--rest=%s" % (campaign / "rest.csv"),
                             "--trial=%s" % (campaign / "dp_verify.csv"),
                             "--out=%s" % (tmp_path / "k.csv"), flag)
        with pytest.raises(ValueError) as e:
            shct.kinematics(campaign / "helmet.json", campaign / "rest.csv",
                            campaign / "dp_verify.csv", **kwargs)
        assert str(e.value) == expected, flag
    with pytest.raises(OSError):
        shct.kinematics(campaign / "helmet.json", campaign / "rest.csv", tmp_path / "no.csv")
    with pytest.raises(ValueError):  # arrays of the wrong shape
        shct.kinematics(campaign / "helmet.json", campaign / "rest.csv", np.zeros((5, 3)))
    with pytest.raises(ValueError) as e:  # arrays whose t goes back
        rest = shct.read_trial(campaign / "rest.csv")
        cols = {n: np.array(rest[n]) for n in rest.names}
        cols["t"][10] = cols["t"][9]
        shct.kinematics(campaign / "helmet.json", cols, campaign / "dp_verify.csv")
    assert str(e.value).startswith("rest (arrays): column 't' element 11 (frame 10)")


def test_help_reads_like_the_cli():
    doc = shct.kinematics.__doc__
    for word in ["rad/s²", "mm/s²", "{H}", "pinv", "ml", "default", "point_mm", "sigma"]:
        assert word in doc
