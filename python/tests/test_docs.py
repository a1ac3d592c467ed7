"""docs/python.md's code blocks run, in order, in one namespace (the demo's kinematics
and impacts from Python); their numbers are checked against the simulator's truth."""

import os
import re

import numpy as np

from conftest import SOURCE


def test_python_md_blocks_run():
    text = open(os.path.join(SOURCE, "docs", "python.md"), encoding="utf-8").read()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 6
    namespace = {}
    for block in blocks:
        exec(compile(block, "docs/python.md", "exec"), namespace)
    # The refined helmet's ω against the truth: within a few times the gyros' noise
    # (0.3 mV at ~1e-2 V/(rad/s) ≈ 0.03 rad/s per frame, and the calibration's error).
    assert (np.sqrt((namespace["err"] ** 2).mean(axis=0)) < 0.2).all()
    assert len(namespace["results"]) == 3
    for r in namespace["results"]:
        assert r["hic15"] > 0 and r["hic15_sigma"] > 0
