"""shct.read_trial against the CLI (`shct inspect`, `shct convert`) on the same files;
zero-copy views; errors."""

import gc
import os

import numpy as np
import pytest

import shct
from conftest import SOURCE, cli_error, read_csv_columns, run_cli, write_mat_v5


def test_module_names_its_interpreter():
    import sys
    assert shct.__python__ == "/usr/bin/python3" or os.path.samefile(
        shct.__python__, sys.executable)
    assert shct.__version__


def test_csv_values_timing_as_the_file_and_inspect(campaign):
    path = str(campaign / "rest.csv")
    trial = shct.read_trial(path)
    text = read_csv_columns(path)
    assert trial.names == list(text)
    for name in trial.names:  # every value exactly the file's decimal number
        np.testing.assert_array_equal(trial[name], np.array(text[name], dtype=float))
    assert trial.frames == len(text["t"])
    # The timing phrase `shct inspect --trial` prints.
    _, out, _ = run_cli("inspect", "--trial=" + path)
    assert trial.timing["summary"] in out
    assert trial.sample_rate_hz == pytest.approx(1.0 / trial.timing["nominal_interval_s"])


def test_columns_are_views_without_copy(campaign):
    trial = shct.read_trial(str(campaign / "dp_verify.csv"))
    a = trial["acc_1"]
    b = trial["acc_1"]
    assert a.base is trial and b.base is trial
    # The same memory every time: no copy is made.
    assert a.__array_interface__["data"][0] == b.__array_interface__["data"][0]
    assert np.shares_memory(a, b)
    assert not a.flags.writeable and a.flags.c_contiguous and a.dtype == np.float64
    assert trial.t.base is trial
    # The view keeps the trial alive.
    expected = a.copy()
    del trial, b
    gc.collect()
    np.testing.assert_array_equal(a, expected)


def test_helmet_labels_and_required_columns_as_inspect(campaign):
    helmet = str(campaign / "helmet.yaml")
    trial = shct.read_trial(campaign / "rest.csv", helmet=helmet)
    assert "acc_1" in trial and "gyro_1" in trial
    # A trial without an accelerometer the helmet has: the CLI's message.
    cols = read_csv_columns(str(campaign / "rest.csv"))
    bad = campaign / "no_acc_3.csv"
    with open(bad, "w") as f:
        names = [n for n in cols if n != "acc_3"]
        f.write(",".join(names) + "\n")
        for k in range(len(cols["t"])):
            f.write(",".join(cols[n][k] for n in names) + "\n")
    expected = cli_error("inspect", "--trial=%s" % bad, "--helmet=" + helmet)
    with pytest.raises(ValueError) as e:
        shct.read_trial(bad, helmet=helmet)
    assert str(e.value) in expected


def test_mat_and_c3d_as_convert(campaign, tmp_path):
    # .mat: the rest trial's columns in a MAT v5 file; C3D: a vendor file of tests/data.
    rest = shct.read_trial(campaign / "rest.csv")
    mat = tmp_path / "rest.mat"
    write_mat_v5(mat, {n: rest[n] for n in rest.names})
    for source in [str(mat), os.path.join(SOURCE, "tests/data/c3d/Optotrak.c3d")]:
        trial = shct.read_trial(source)
        converted = tmp_path / (os.path.basename(source) + ".csv")
        run_cli("convert", "--trial=" + source, "--out=%s" % converted)
        text = read_csv_columns(str(converted))
        assert trial.names == list(text)
        for name in trial.names:
            np.testing.assert_array_equal(trial[name], np.array(
                [v if v else "nan" for v in text[name]], dtype=float))
    np.testing.assert_array_equal(shct.read_trial(mat)["acc_2"], rest["acc_2"])


def test_errors_carry_the_cli_message(campaign, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,acc_1\n0,1\n0.001,x\n0.002,1\n")
    expected = cli_error("inspect", "--trial=%s" % bad)
    with pytest.raises(ValueError) as e:
        shct.read_trial(bad)
    assert str(e.value) in expected and str(e.value).startswith(str(bad) + ":3:")
    missing = tmp_path / "missing.csv"
    expected = cli_error("inspect", "--trial=%s" % missing)
    with pytest.raises(FileNotFoundError) as e:  # OSError(ENOENT, message, path)
        shct.read_trial(missing)
    assert e.value.strerror in expected and e.value.filename == str(missing)
    with pytest.raises(ValueError):
        shct.read_trial(campaign / "rest.csv", max_time_jitter=-1)
    with pytest.raises(KeyError):
        shct.read_trial(campaign / "rest.csv")["nope"]
