"""SHCT from Python: calibrated helmet inertial-sensor arrays (docs/python.md).

The C++ library of the `shct` command, bound with pybind11 (the extension shct._shct)
for one interpreter: ``shct.__python__`` names it (Debian's /usr/bin/python3 unless the
build chose another). The API mirrors the command line: the same option names, defaults,
checks and one-line error messages.

    read_trial(path, ...)                 -> Trial      (CSV, .mat, C3D; numpy views)
    Calibration.load(path) / .save / .to_mat
    calibrate_so / calibrate_mp / calibrate_dp / calibrate_gyro / calibrate_static(session, ...)
    refine(sessions, ...)                 -> Calibration
    kinematics(calibration, rest, trial, method="pinv", sigma=False, point_mm=None, ...)
                                          -> Kinematics (N×3 arrays wdot, a, w; σ)
    impact_metrics(trial=[...], calibration=..., rest=...) or (kinematics=[...])
                                          -> ImpactResults (a list of dicts, one per trial)
    simulate(out_dir, seed=1, ...)        -> dict

Errors: ValueError for bad input (the CLI's "file:line:col: what was expected"),
OSError for files the system refuses; Ctrl-C interrupts long calls (KeyboardInterrupt);
long calls release the GIL and take an optional progress(line, final) callback.
"""

import numpy as _np

from . import _shct
from ._shct import (AccelerometerChannel, Calibration, GyroscopeChannel, Trial,
                    calibrate_dp, calibrate_gyro, calibrate_mp, calibrate_so,
                    calibrate_static, impact_metric_names, kinematics_column_names,
                    read_trial, refine, simulate)

__python__ = _shct.__python__
__version__ = _shct.__version__

__all__ = [
    "AccelerometerChannel", "Calibration", "GyroscopeChannel", "ImpactResults",
    "Kinematics", "Trial", "calibrate_dp", "calibrate_gyro", "calibrate_mp",
    "calibrate_so", "calibrate_static", "impact_metric_names", "impact_metrics",
    "kinematics", "kinematics_column_names", "read_trial", "refine", "simulate",
]


class Kinematics:
    """The kinematics of a trial in {H}: what `shct kinematics` writes, in memory.

    Arrays (float64, one row per frame):
      t            (N,)   s
      wdot         (N, 3) ω̇, rad/s²      columns wdot_x, wdot_y, wdot_z
      a            (N, 3) a₀ − g (or a_p − g with point_mm), mm/s²   a_x, a_y, a_z
      w            (N, 3) ω, rad/s        w_x, w_y, w_z
      saturated    (N,)   channels at an ADC rail in the frame (int)
      with sigma=True: sigma_wdot, sigma_a, sigma_w (N, 3), the per-frame 1-σ
      (√(noise² + calibration²)); and columns["sigma_cal_a_x"], ... the split parts.
    columns: a shct.Trial of every column of the CSV by its name (zero-copy views).
    Verdicts the CLI prints: rest_attitude (the rest's attitude check), exclusion (the
    noise table of exclude_channels), consistency (the trial's consistency verdict, the
    line the CLI writes first in its output: "consistency: consistent ..." or the
    channel(s), kind and span), warnings (list of str); columns["consistency_chi2"] is
    the per-frame χ² (dof N − 12 for pinv, N − 6 for ml).
    """

    def __init__(self, columns, info):
        self.columns = columns
        self.warnings = list(info["warnings"])
        self.exclusion = info["exclusion"]
        self.rest_attitude = info["rest_attitude"]
        self.consistency = info["consistency"]
        self.method = info["method"]
        self.point_mm = info["point_mm"]
        self.has_sigma = info["sigma"]

    def _xyz(self, prefix):
        c = self.columns
        return _np.column_stack([c[prefix + "_x"], c[prefix + "_y"], c[prefix + "_z"]])

    @property
    def t(self):
        return self.columns["t"]

    @property
    def frames(self):
        return self.columns.frames

    @property
    def wdot(self):
        return self._xyz("wdot")

    @property
    def a(self):
        return self._xyz("a")

    @property
    def w(self):
        return self._xyz("w")

    @property
    def saturated(self):
        return self.columns["saturated"].astype(_np.int64)

    def _sigma(self, prefix):
        return self._xyz("sigma_" + prefix) if self.has_sigma else None

    @property
    def sigma_wdot(self):
        return self._sigma("wdot")

    @property
    def sigma_a(self):
        return self._sigma("a")

    @property
    def sigma_w(self):
        return self._sigma("w")

    def __getitem__(self, name):
        return self.columns[name]

    def __repr__(self):
        return "<shct.Kinematics %s: %d frames, method %s%s>" % (
            self.columns.path, self.frames, self.method, ", σ" if self.has_sigma else "")


def _arrays_trial(x, calibration, what):
    """A 2-D array (N, 1 + channels): t, then the calibration's channels in order."""
    if isinstance(x, _np.ndarray) and x.ndim == 2:
        cal = calibration if isinstance(calibration, Calibration) else Calibration.load(calibration)
        names = ["t"] + cal.channels
        if x.shape[1] != len(names):
            raise ValueError("%s (arrays): expected %d columns (t, %s), found %d"
                             % (what, len(names), ", ".join(cal.channels), x.shape[1]))
        return {n: _np.ascontiguousarray(x[:, k], dtype=_np.float64)
                for k, n in enumerate(names)}
    return x


def kinematics(calibration, rest, trial, *, method="pinv", sigma=False, point_mm=None,
               rest_gravity_in_helmet=(0.0, 0.0, -1.0), exclude_channels=(),
               max_time_jitter=0.25, rest_max_noise_ratio=1.5,
               rest_offset_tolerance_mm_s2=500.0, rest_attitude_false_alarm=1e-4,
               threads=0, on_inconsistent="warn", consistency_false_alarm=0.01,
               consistency_window_frames=100, progress=None):
    """kinematics(calibration, rest, trial, *, method="pinv", sigma=False, point_mm=None, ...) -> Kinematics

    `shct kinematics`: voltages -> ω̇ (rad/s²), a₀ − g (mm/s²), ω (rad/s) in the helmet
    frame {H}, every frame of `trial`; the offsets of the day from the `rest` trial.

      calibration   Calibration, or its JSON path (SPEC §5.4)
      rest          rest trial: helmet still in a known attitude (offsets of the day)
      trial         the test trial
                    Each trial is a path (.csv, .mat, .c3d), a shct.Trial, or arrays:
                    a dict {"t": (N,), "acc_1": (N,), ...} (s, V), or a 2-D array
                    (N, 1 + channels) whose columns are t then calibration.channels in
                    order (accelerometers, then gyros). Arrays are checked as a file is.
      method        "pinv" (the seed's 12-unknown pseudo-inverse, eq. 25-28; default) or
                    "ml" (gyro-aided maximum likelihood, each channel weighted by its
                    rest-trial noise σ; kinematics/kinematics_ml.h)
      sigma         also the per-frame 1-σ of every output, its units: the marginal
                    √(noise² + calibration²); the calibration part is the same error in
                    every frame (it does not average out); parts apart in columns
                    sigma_cal_*, corr_cal_*, sigma_noise_* (default False)
      point_mm      report a at this point of {H}, (x, y, z) mm or "x,y,z" (e.g. the
                    head's centre of gravity): a_p − g = (a₀ − g) + W p; None = origin
      rest_gravity_in_helmet  unit direction of gravity in {H} during the rest
                    (default (0, 0, -1): upright)
      exclude_channels  channels to leave out, e.g. ["acc_7"]: needs rank 12 from the
                    remaining accelerometers and 3 non-coplanar gyros; the noise it costs
                    is in .exclusion
      max_time_jitter  largest timestamp deviation from the uniform grid, fraction of
                    the interval (default 0.25; inf = any sampling)
      rest_max_noise_ratio  rest: largest std / frame-to-frame noise ratio (default 1.5)
      rest_offset_tolerance_mm_s2  rest attitude check: day-to-day offset spread as an
                    acceleration, mm/s² (default 500 ≈ 0.05 g)
      rest_attitude_false_alarm  rest attitude check: probability of refusing a rest in
                    its stated attitude (default 1e-4)
      threads       0 = one per core up to 4 (default), 1 = all on one thread; the
                    output does not depend on it
      on_inconsistent  what an inconsistent trial does (the accelerometers' per-frame
                    consistency χ² against their noise and the calibration's
                    uncertainty; kinematics/consistency.h): "warn" (default: the result
                    as usual, the verdict in .consistency and .warnings), "refuse"
                    (ValueError with the verdict), "exclude" (the result without the
                    isolated channel(s), as exclude_channels; the verdict says so)
      consistency_false_alarm  the check's false-alarm rate per trial (the probability
                    that a clean trial is called inconsistent), in (0, 0.5); default 0.01
      consistency_window_frames  the check's window, frames (at least 20; default 100
                    = 0.1 s at 1 kHz): the resolution of the fault's span
      progress      None, or a callable progress(line: str, final: bool), called at most
                    every 0.2 s with the line the CLI draws on a terminal (from the
                    work's thread)

    Returns a Kinematics (the same numbers as the CSV `shct kinematics` writes, before
    its fixed decimals). ValueError for bad input (the CLI's message, e.g. a moving rest
    trial or a railed channel), OSError for unreadable files; Ctrl-C interrupts.
    """
    columns, info = _shct._kinematics(
        calibration, _arrays_trial(rest, calibration, "rest"),
        _arrays_trial(trial, calibration, "trial"), method, bool(sigma), point_mm,
        rest_gravity_in_helmet, list(exclude_channels), float(max_time_jitter),
        float(rest_max_noise_ratio), float(rest_offset_tolerance_mm_s2),
        float(rest_attitude_false_alarm), int(threads), on_inconsistent,
        float(consistency_false_alarm), int(consistency_window_frames), progress)
    return Kinematics(columns, info)


class ImpactResults(list):
    """One dict per trial, the keys of `shct impact`'s CSV columns (trial, hic15,
    hic15_t1_ms, ..., bric, each metric's <name>_sigma when any trial has σ, sigma_draws,
    sigma_source); the numbers unrounded. Also: summaries (the CLI's one line per trial),
    rest_attitude, sigma (what the σ covers), warnings, csv (the CSV text the CLI
    writes)."""


def impact_metrics(trial=None, *, kinematics=None, calibration=None, rest=None,
                   cfc_standard="sae", a_cfc=1000.0, w_cfc=60.0, wdot_cfc=180.0,
                   bric_critical_rad_s=(66.25, 56.45, 42.87), sigma_draws=200,
                   threads=0, method="pinv", point_mm=None,
                   rest_gravity_in_helmet=(0.0, 0.0, -1.0), exclude_channels=(),
                   max_time_jitter=0.25, rest_max_noise_ratio=1.5,
                   rest_offset_tolerance_mm_s2=500.0, rest_attitude_false_alarm=1e-4,
                   on_inconsistent="warn", consistency_false_alarm=0.01,
                   consistency_window_frames=100, progress=None):
    """impact_metrics(trial=[T1, ...], *, calibration, rest, ...) or impact_metrics(*, kinematics=[K1, ...]) -> ImpactResults

    `shct impact`: HIC15/36, peaks, dwell, BrIC of each trial, with Monte Carlo 1-σ.

      trial         the trial(s) of voltages, through `calibration` and `rest`: one or a
                    list of paths (.csv, .mat, .c3d), shct.Trials or arrays (a dict
                    {"t": (N,), "acc_1": (N,), ...} in s and V, or a 2-D array (N, 1 +
                    channels): t then calibration.channels in order), as shct.kinematics
                    takes them; `rest` likewise. Each row's "trial" is the path (a
                    Trial's own path; arrays: "trial[k] (arrays)")
      kinematics    instead: kinematics CSV file(s) from `shct kinematics` (σ from their
                    split σ columns when present)
      calibration   Calibration or JSON path;  rest: the rest trial's path
      cfc_standard  "sae" (SAE J211-1, default) or "iso" (ISO 6487)
      a_cfc         CFC of a₀ − g, Hz (default 1000; 0 = no filter)
      w_cfc         CFC of ω, Hz (default 60)
      wdot_cfc      CFC of ω̇, Hz (default 180)
      bric_critical_rad_s  BrIC critical ω about x, y, z of {H}, rad/s
                    (default 66.25, 56.45, 42.87)
      sigma_draws   Monte Carlo draws per trial for the σ (default 200; 0 = no σ)
      threads       trials processed at once (0 = one per core)
      method, point_mm, rest_gravity_in_helmet, exclude_channels, max_time_jitter,
      rest_max_noise_ratio, rest_offset_tolerance_mm_s2, rest_attitude_false_alarm,
      consistency_false_alarm, consistency_window_frames
                    as shct.kinematics (with `trial`)
      on_inconsistent  with `trial`: "warn" (default: the row's "consistency" gives the
                    verdict, and a warning), "refuse" (ValueError: nothing returned),
                    "exclude" (that trial without the isolated channel(s))
      progress      None, or a callable progress(line: str, final: bool)

    Returns an ImpactResults: one dict per trial with the CSV's column names as keys.
    """
    if trial is not None and calibration is not None:
        one = isinstance(trial, (str, dict, Trial, _np.ndarray)) or hasattr(trial, "__fspath__")
        items = [trial] if one else list(trial)
        trial = [_arrays_trial(t, calibration, "trial[%d]" % k) for k, t in enumerate(items)]
        rest = _arrays_trial(rest, calibration, "rest")
    rows, info = _shct._impact_metrics(
        trial, kinematics, calibration, rest, cfc_standard, float(a_cfc), float(w_cfc),
        float(wdot_cfc), list(bric_critical_rad_s), int(sigma_draws), int(threads), method,
        point_mm, rest_gravity_in_helmet, list(exclude_channels), float(max_time_jitter),
        float(rest_max_noise_ratio), float(rest_offset_tolerance_mm_s2),
        float(rest_attitude_false_alarm), on_inconsistent, float(consistency_false_alarm),
        int(consistency_window_frames), progress)
    out = ImpactResults(rows)
    out.warnings = list(info["warnings"])
    out.summaries = list(info["summaries"])
    out.rest_attitude = info["rest_attitude"]
    out.sigma = info["sigma"]
    out.csv = info["csv"]
    return out
