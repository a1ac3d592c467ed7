"""Every option of a command is a keyword argument of its Python function with the same
name and the same default: the flags and defaults parsed from `shct <cmd> --help` (the
independent reference) against the function's signature (inspect for the pure-Python
ones, the first docstring line pybind11 writes for the others)."""

import inspect
import math
import re

import pytest

import shct
from conftest import run_cli

# command: (function, flags of the CLI only (files it writes, terminal chatter) or given
# to Python as its positional arguments, Python's arguments the CLI has not)
COMMANDS = {
    "calibrate-so": (shct.calibrate_so, {"session", "out", "quiet"}, {"session"}),
    "calibrate-mp": (shct.calibrate_mp, {"session", "out", "quiet"}, {"session"}),
    "calibrate-dp": (shct.calibrate_dp, {"session", "out", "quiet"}, {"session"}),
    "calibrate-gyro": (shct.calibrate_gyro, {"session", "out", "quiet"}, {"session"}),
    "calibrate-static": (shct.calibrate_static, {"session", "out", "quiet"}, {"session"}),
    "refine": (shct.refine, {"session", "out", "quiet"}, {"sessions"}),
    "kinematics": (shct.kinematics, {"calibration", "rest", "trial", "out", "quiet"},
                   {"calibration", "rest", "trial"}),
    # Python returns the rows (no --out) and draws no plots.
    "impact": (shct.impact_metrics, {"out", "plots", "quiet"}, set()),
    "simulate": (shct.simulate, {"out", "quiet"}, {"out_dir"}),
}
# Defaults that differ in form only, said here: Python's None = the flag's default
# that depends on another flag (simulate: the impact helmet's noise), or a file not
# given ("" in the CLI).
UNSET = {("simulate", "acc_noise_mv"), ("simulate", "gyro_noise_mv")}


def help_flags(command):
    """{flag: (type, default text)} from `shct <command> --help`."""
    _, out, err = run_cli(command, "--help", check=False)
    text = out + err
    flags = {}
    for m in re.finditer(r"^  --(\w+) .*\n\s+type: (\w+)\s+default: (.*)$", text, re.M):
        flags[m.group(1)] = (m.group(2), m.group(3).strip())
    assert flags, text
    return flags


def python_defaults(function):
    """{keyword: default} of a Python or a pybind11 function."""
    try:
        sig = inspect.signature(function)
        return {n: p.default for n, p in sig.parameters.items()
                if p.default is not inspect.Parameter.empty}
    except ValueError:  # pybind11: "name(a: T, *, b: T = v, ...) -> R"
        first = function.__doc__.splitlines()[0]
        inside = first[first.index("(") + 1:first.rindex(")")]
        out = {}
        for part in re.split(r", (?=[\w*]+(?::|$|,))", inside):
            m = re.match(r"(\w+): [^=]+= (.*)$", part)
            if m:
                out[m.group(1)] = eval(m.group(2))  # numbers, strings, [], None
        return out


def same_default(kind, text, value):
    if kind == "string":
        cli = text.strip('"')
        if value is None or value == () or value == []:
            return cli == ""
        if isinstance(value, (tuple, list)):  # x,y,z
            return [float(x) for x in cli.split(",")] == [float(x) for x in value]
        return cli == value
    if kind == "bool":
        return text == ("true" if value else "false")
    if kind in ("double", "float"):
        return math.isclose(float(text), value, rel_tol=0, abs_tol=0) or \
            float(text) == float(value)
    return int(text) == value  # int32, uint64


@pytest.mark.parametrize("command", COMMANDS)
def test_same_names_and_defaults_as_the_cli(command):
    function, cli_only, python_positional = COMMANDS[command]
    flags = help_flags(command)
    defaults = python_defaults(function)
    names = set(defaults) | python_positional
    expected = set(flags) - cli_only
    assert names - {"progress"} - python_positional == expected - python_positional
    for name in sorted(expected - python_positional):
        if (command, name) in UNSET:
            assert defaults[name] is None
            continue
        kind, text = flags[name]
        assert same_default(kind, text, defaults[name]), (command, name, text,
                                                          defaults[name])
