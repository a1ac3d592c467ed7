#!/usr/bin/python3
"""Python `shct.kinematics` against `shct kinematics` on one long trial (issue 21):
600 000 frames × 23 channels (20 accelerometers + 3 gyros of the default simulated
helmet, 1 kHz), the voltages of a simulated dp_verify trial repeated with t continued.
Wall time, best of --repeats runs each; the CLI writes its CSV (what it is for), Python
returns the arrays (what it is for). Run with the module's interpreter:

  PYTHONPATH=build/python nice /usr/bin/python3 benchmarks/python_kinematics.py [--frames N]
"""

import argparse
import os
import subprocess
import tempfile
import time

import numpy as np

import shct


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=600_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--shct", default=os.path.join(os.path.dirname(__file__), "..", "build",
                                                   "shct"))
    ap.add_argument("--method", default="pinv")
    args = ap.parse_args()
    work = tempfile.mkdtemp(prefix="shct_pybench_")
    shct.simulate(work, seed=11, duration_scale=1.0)
    s = os.path.join(work, "session.yaml")
    for cmd, out in [("calibrate-dp", "A.json"), ("calibrate-gyro", "G.json")]:
        subprocess.run([args.shct, cmd, "--session=" + s, "--out=" + os.path.join(work, out),
                        "--quiet"], check=True)
    helmet = os.path.join(work, "helmet.json")
    subprocess.run([args.shct, "save-cluster", "--accel=" + os.path.join(work, "A.json"),
                    "--gyro=" + os.path.join(work, "G.json"), "--out=" + helmet, "--quiet"],
                   check=True)
    c = shct.Calibration.load(helmet)
    src = shct.read_trial(os.path.join(work, "dp_verify.csv"))
    reps = -(-args.frames // src.frames)
    cols = {n: np.tile(np.asarray(src[n]), reps)[: args.frames] for n in c.channels}
    t = np.arange(args.frames) / src.sample_rate_hz
    trial = os.path.join(work, "long.csv")
    with open(trial, "w") as f:
        f.write(",".join(["t"] + c.channels) + "\n")
        data = np.column_stack([t] + [cols[n] for n in c.channels])
        np.savetxt(f, data, fmt=["%.6f"] + ["%.6f"] * len(c.channels), delimiter=",")
    size_mb = os.path.getsize(trial) / 1e6
    rest = os.path.join(work, "rest.csv")

    def cli():
        subprocess.run([args.shct, "kinematics", "--calibration=" + helmet, "--rest=" + rest,
                        "--trial=" + trial, "--out=" + os.path.join(work, "K.csv"),
                        "--method=" + args.method, "--quiet"], check=True)

    def py():
        k = shct.kinematics(c, rest, trial, method=args.method)
        assert k.frames == args.frames

    times = {}
    for name, fn in [("cli", cli), ("python", py)] * args.repeats:
        t0 = time.perf_counter()
        fn()
        times.setdefault(name, []).append(time.perf_counter() - t0)
    best = {k: min(v) for k, v in times.items()}
    print("kinematics --method=%s, %d frames x %d channels (%.0f MB CSV), best of %d:"
          % (args.method, args.frames, len(c.channels), size_mb, args.repeats))
    print("  shct kinematics (CLI, writes K.csv): %.3f s   all: %s"
          % (best["cli"], " ".join("%.3f" % x for x in times["cli"])))
    print("  shct.kinematics (Python, arrays):    %.3f s   all: %s"
          % (best["python"], " ".join("%.3f" % x for x in times["python"])))
    print("  ratio Python / CLI: %.3f (target <= 1.2)" % (best["python"] / best["cli"]))


if __name__ == "__main__":
    main()
