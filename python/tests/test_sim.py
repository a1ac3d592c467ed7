"""shct.simulate against `shct simulate`: the same files, byte for byte, for the same
options; the CLI's messages for bad options."""

import filecmp
import os

import pytest

import shct
from conftest import cli_error, run_cli


def test_same_files_as_the_cli(tmp_path):
    py, cli = tmp_path / "py", tmp_path / "cli"
    summary = shct.simulate(py, seed=3, duration_scale=0.1, multipos=True,
                            sensitivity_change="acc_5:1", fault="acc_7:gain=1.05")
    run_cli("simulate", "--out=%s" % cli, "--seed=3", "--duration_scale=0.1",
            "--multipos", "--sensitivity_change=acc_5:1", "--fault=acc_7:gain=1.05")
    names = sorted(os.path.relpath(f, py) for f in summary["files"])
    assert names == sorted(os.listdir(cli))
    for n in names:
        assert filecmp.cmp(py / n, cli / n, shallow=False), n
    assert any(t["kind"] == "multipos" for t in summary["trials"])


def test_errors_carry_the_cli_message(tmp_path):
    for kwargs, flag in [({"duration_scale": 0}, "--duration_scale=0"),
                         ({"sensitivity_change": "acc_5"}, "--sensitivity_change=acc_5"),
                         ({"accelerometer_only_sessions": "x"},
                          "--accelerometer_only_sessions=x"),
                         ({"fault": "acc_7:melt"}, "--fault=acc_7:melt")]:
        expected = cli_error("simulate", "--out=%s" % (tmp_path / "x"), flag)
        with pytest.raises(ValueError) as e:
            shct.simulate(tmp_path / "y", **kwargs)
        assert str(e.value) == expected, flag
    (tmp_path / "file").write_text("")
    with pytest.raises(OSError):
        shct.simulate(tmp_path / "file")
