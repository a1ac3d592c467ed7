"""Long calls release the GIL (a second thread runs Python meanwhile), take a progress
callback, and stop on Ctrl-C (KeyboardInterrupt) or on the callback's exception."""

import _thread
import threading
import time

import pytest

import shct


def test_second_thread_runs_during_a_long_call(tmp_path):
    span = {}

    def work():
        span["start"] = time.monotonic()
        # Long enough on a quiet machine too (~1 s at duration_scale 2).
        shct.simulate(tmp_path / "c", duration_scale=2.0)
        span["end"] = time.monotonic()

    worker = threading.Thread(target=work)
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.monotonic())
        time.sleep(0.001)
    worker.join()
    assert span["end"] - span["start"] > 0.3, "the call is too short to tell"
    inside = [t for t in ticks if span["start"] + 0.1 < t < span["end"] - 0.1]
    # Holding the GIL would leave no tick inside the call; ~1 per ms when released.
    assert len(inside) > 0.2 * 1000 * (span["end"] - span["start"] - 0.2)


def test_progress_callback_and_its_exception(campaign):
    lines = []
    k = shct.kinematics(campaign / "helmet.json", campaign / "rest.csv",
                        campaign / "dp_verify.csv",
                        progress=lambda line, final: lines.append((line, final)))
    assert k.frames > 0
    assert any(final and line.startswith("kinematics") for line, final in lines)

    class Stop(Exception):
        pass

    def stop(line, final):
        raise Stop(line)

    with pytest.raises(Stop):
        shct.kinematics(campaign / "helmet.json", campaign / "rest.csv",
                        campaign / "dp_verify.csv", progress=stop)


def test_ctrl_c_interrupts(tmp_path):
    timer = threading.Timer(0.3, _thread.interrupt_main)
    start = time.monotonic()
    timer.start()
    returned = False
    with pytest.raises(KeyboardInterrupt):
        shct.simulate(tmp_path / "c", duration_scale=3.0)
        returned = True
        time.sleep(5)
    assert not returned, "the interrupt must stop the call itself"
    assert time.monotonic() - start < 4.0
