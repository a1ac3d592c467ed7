"""File errors are OSError(errno, message, path), as Python's own open() raises them:
the subclass of the errno (FileNotFoundError for a missing file), .errno, .filename,
and .strerror the CLI's one-line message for the same file."""

import errno

import pytest

import shct
from conftest import cli_error


def test_missing_files_are_file_not_found_with_the_cli_message(campaign, tmp_path):
    missing = str(tmp_path / "missing.csv")
    expected = cli_error("kinematics", "--calibration=%s" % (campaign / "helmet.json"),
                         "--rest=%s" % (campaign / "rest.csv"), "--trial=" + missing,
                         "--out=%s" % (tmp_path / "k.csv"))
    for call in [lambda: shct.read_trial(missing),
                 lambda: shct.kinematics(campaign / "helmet.json", campaign / "rest.csv",
                                         missing)]:
        with pytest.raises(FileNotFoundError) as e:
            call()
        assert e.value.errno == errno.ENOENT
        assert e.value.filename == missing
        assert e.value.strerror == expected
    json = str(tmp_path / "missing.json")
    with pytest.raises(FileNotFoundError) as e:
        shct.Calibration.load(json)
    assert (e.value.errno, e.value.filename) == (errno.ENOENT, json)
    # An output in a folder that is not there (the temporary file cannot be created).
    c = shct.Calibration.load(campaign / "helmet.json")
    with pytest.raises(FileNotFoundError) as e:
        c.save(tmp_path / "no_such_folder" / "c.json")
    assert e.value.errno == errno.ENOENT
    assert e.value.filename == str(tmp_path / "no_such_folder" / "c.json")


def test_other_file_errors_are_oserror(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(OSError) as e:  # a folder where a file is (no errno: the check's)
        shct.simulate(tmp_path / "file")
    assert not isinstance(e.value, ValueError)
