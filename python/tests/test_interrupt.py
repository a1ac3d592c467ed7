"""Ctrl-C inside every long call: the procedures, refine and impact_metrics stop at
their next check (python/shct/_common.h: the calling thread looks for the signal every
0.05 s while the work runs on its own thread) and raise KeyboardInterrupt, having
called the progress callback; nothing is returned and the next call works.

The interrupt is _thread.interrupt_main() (what Ctrl-C does: SIGINT to the main thread)
from the callback's first call (the first trial being read), so that it lands inside the
work however loaded the machine. Where the work goes on long after that first line
(the rig procedures' uncertainty-budget re-fits, refine's solver and covariance, the
impact batch's Monte Carlo draws), the phase that comes last never finishes: its final
line is never drawn."""

import _thread
import time

import pytest

import shct
from conftest import IMPACTS, run_cli


@pytest.fixture(scope="module")
def multipos(tmp_path_factory):
    d = tmp_path_factory.mktemp("multipos")
    run_cli("simulate", "--out=%s" % d, "--seed=5", "--duration_scale=0.1", "--multipos")
    return d


def impacts(c, cb):
    trials = [str(c / ("impact_%d.csv" % k)) for k in range(1, IMPACTS + 1)]
    return shct.impact_metrics(trials, calibration=c / "helmet.json", rest=c / "rest.csv",
                               sigma_draws=100, progress=cb)


# name: (call, the label of its last phase: never finished when interrupted; None for
# the calls too short on this campaign to tell)
CALLS = {
    "calibrate_so": (lambda c, cb: shct.calibrate_so(c / "session.yaml", progress=cb),
                     None),
    "calibrate_mp": (lambda c, cb: shct.calibrate_mp(c / "session.yaml",
                                                     positions=c / "A.json", progress=cb),
                     "uncertainty budget"),
    "calibrate_dp": (lambda c, cb: shct.calibrate_dp(c / "session.yaml", progress=cb),
                     "uncertainty budget"),
    "calibrate_gyro": (lambda c, cb: shct.calibrate_gyro(c / "session.yaml", progress=cb),
                       None),
    "refine": (lambda c, cb: shct.refine(c / "session.yaml", progress=cb),
               "refine: covariance"),
    "impact_metrics": (impacts, "impact"),
}


def interrupted(call):
    """Runs call(callback) interrupted from the callback's first line; returns the
    lines seen and the seconds from the interrupt to the exception."""
    lines, when = [], {}

    def callback(line, final):
        if not lines:
            when["interrupt"] = time.monotonic()
            _thread.interrupt_main()
        lines.append((line, final))

    with pytest.raises(KeyboardInterrupt):
        call(callback)
    return lines, time.monotonic() - when["interrupt"]


@pytest.mark.parametrize("name", CALLS)
def test_ctrl_c_stops_the_call(name, campaign):
    call, last_phase = CALLS[name]
    lines, seconds = interrupted(lambda cb: call(campaign, cb))
    assert lines, "the progress callback is called"
    # Bounded: the next check comes within one trial read or one re-fit (the
    # uninterrupted calls take 0.05 to 3 s here); generous for a loaded machine.
    assert seconds < 2.0
    if last_phase is not None:
        assert not any(final and line.startswith(last_phase) for line, final in lines), \
            "the work went on to its end"


def test_ctrl_c_stops_calibrate_static_and_the_next_call_works(multipos):
    s = multipos / "session.yaml"
    lines, seconds = interrupted(lambda cb: shct.calibrate_static(s, progress=cb))
    assert lines and seconds < 2.0
    c = shct.calibrate_static(s)  # nothing left over from the interrupted call
    assert c.accelerometers


def test_uninterrupted_calls_finish_their_last_phase(campaign):
    # The check above means something: without Ctrl-C the last phases are drawn.
    for name in ("calibrate_dp", "impact_metrics"):
        call, last_phase = CALLS[name]
        lines = []
        call(campaign, lambda line, final: lines.append((line, final)))
        assert any(final and line.startswith(last_phase) for line, final in lines), name
