#!/usr/bin/python3
"""Peak memory of `shct.read_trial` on a 160 MB CSV (issue 21: at most 1.1× the data's
size). "The data's size" = what the trial holds once read: frames × columns × 8 bytes
(float64). Measured in a fresh interpreter: the peak resident set after the read
(VmHWM) minus the resident set just before it (VmRSS; Python, numpy and the module
imported), so the figure is the most that reading added at any moment. Run with the module's interpreter:

  PYTHONPATH=build/python nice /usr/bin/python3 benchmarks/python_read_trial.py [--mb 160]
"""

import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np

CHILD = r"""
import sys, time
import numpy, shct
def status(key):  # kB in /proc/self/status
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
before = status("VmRSS")
t0 = time.perf_counter()
trial = shct.read_trial(sys.argv[1])
seconds = time.perf_counter() - t0
after = status("VmHWM")
data = trial.frames * len(trial.names) * 8
print(trial.frames, len(trial.names), data, after - before, seconds)
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mb", type=float, default=160)
    ap.add_argument("--channels", type=int, default=23)
    args = ap.parse_args()
    work = tempfile.mkdtemp(prefix="shct_pymem_")
    path = os.path.join(work, "big.csv")
    rng = np.random.default_rng(1)
    names = ["t"] + ["acc_%d" % (i + 1) for i in range(args.channels - 3)] + [
        "gyro_%d" % (j + 1) for j in range(3)]
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        k = 0
        while f.tell() < args.mb * 1e6:
            n = 50_000
            t = (k + np.arange(n)) / 1000.0
            v = 2.5 + 0.1 * rng.standard_normal((n, len(names) - 1))
            np.savetxt(f, np.column_stack([t, v]), fmt="%.6f", delimiter=",")
            k += n
    size = os.path.getsize(path)
    out = subprocess.run([sys.executable, "-c", CHILD, path], capture_output=True, text=True,
                         check=True).stdout.split()
    frames, columns, data, peak, seconds = int(out[0]), int(out[1]), int(out[2]), int(
        out[3]), float(out[4])
    print("read_trial of a %.1f MB CSV: %d frames x %d columns in %.2f s" % (
        size / 1e6, frames, columns, seconds))
    print("  the data's size (frames x columns x 8 B): %.1f MB" % (data / 1e6))
    print("  peak memory added by the read (VmHWM - VmRSS before): %.1f MB = %.3f x the data (target"
          " <= 1.1)" % (peak / 1e6, peak / data))
    os.remove(path)


if __name__ == "__main__":
    main()
