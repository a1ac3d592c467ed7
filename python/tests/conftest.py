"""Fixtures of the Python module's tests (run by ctest `python`, with the interpreter the
module was built for and PYTHONPATH=build/python; SHCT_BINARY = the CLI of the same
build). One tiny simulated campaign per test session, made with the CLI (the
independent reference) and calibrated with the CLI; every test compares shct's result
with what the CLI prints or writes from the same files."""

import csv
import os
import struct
import subprocess
import sys

import numpy as np
import pytest

SOURCE = os.environ.get("SHCT_SOURCE_DIR",
                        os.path.join(os.path.dirname(__file__), "..", ".."))
SHCT = os.environ.get("SHCT_BINARY", os.path.join(SOURCE, "build", "shct"))
# Trials at a quarter of their length (dp_verify 3 s at 1 kHz), 2 impacts: the campaign
# and its CLI calibration take a few seconds.
SEED = 7
DURATION_SCALE = 0.25
IMPACTS = 2


def run_cli(*args, check=True):
    """Runs the CLI; returns (returncode, stdout, stderr)."""
    p = subprocess.run([SHCT, *args, "--quiet=false"], capture_output=True, text=True,
                       env={**os.environ, "SHCT_PROGRESS_DELAY": "1000"})
    if check and p.returncode != 0:
        raise AssertionError("shct %s failed: %s" % (" ".join(args), p.stderr))
    return p.returncode, p.stdout, p.stderr


def cli_error(*args):
    """The one-line message of a failing CLI command, without "shct <cmd>: "."""
    rc, _, err = run_cli(*args, check=False)
    assert rc != 0, "expected shct %s to fail" % " ".join(args)
    line = err.strip().splitlines()[-1]
    prefix = "shct %s: " % args[0]
    assert line.startswith(prefix), line
    return line[len(prefix):]


def read_csv_columns(path):
    """{name: [field strings]} of a CSV (comment lines '#' skipped)."""
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    header, body = rows[0], rows[1:]
    return {name: [r[k] for r in body] for k, name in enumerate(header)}


@pytest.fixture(scope="session")
def campaign(tmp_path_factory):
    """A campaign written by `shct simulate`, and its helmet calibration by the CLI's
    calibrate-dp, calibrate-gyro and save-cluster (with covariance: σ is defined)."""
    d = tmp_path_factory.mktemp("campaign")
    run_cli("simulate", "--out=%s" % d, "--seed=%d" % SEED,
            "--duration_scale=%g" % DURATION_SCALE, "--impact_trials=%d" % IMPACTS)
    s = str(d / "session.yaml")
    run_cli("calibrate-dp", "--session=" + s, "--out=%s" % (d / "A.json"))
    run_cli("calibrate-gyro", "--session=" + s, "--out=%s" % (d / "G.json"))
    run_cli("save-cluster", "--accel=%s" % (d / "A.json"), "--gyro=%s" % (d / "G.json"),
            "--out=%s" % (d / "helmet.json"))
    return d


def write_mat_v5(path, columns):
    """A MATLAB v5 .mat file of double column vectors {name: 1-D array}: the format
    the CLI reads (io/trial_mat.h), written byte by byte from its specification."""
    def element(kind, payload):
        pad = (-len(payload)) % 8
        return struct.pack("<II", kind, len(payload)) + payload + b"\0" * pad
    out = bytearray(b"MATLAB 5.0 MAT-file, written by SHCT's Python tests".ljust(116))
    out += b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM"
    for name, values in columns.items():
        values = np.asarray(values, dtype="<f8")
        body = element(6, struct.pack("<II", 6, 0))            # miUINT32 flags: double
        body += element(5, struct.pack("<ii", len(values), 1))  # miINT32 dims N×1
        body += element(1, name.encode())                       # miINT8 name
        body += element(9, values.tobytes())                    # miDOUBLE data
        out += element(14, body)                                # miMATRIX
    with open(path, "wb") as f:
        f.write(out)
