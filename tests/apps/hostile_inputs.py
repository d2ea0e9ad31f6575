#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Hostile input, by class: about 2000 bad flags, parameters, parameter files, scenarios, profiles,
valve inputs, campaign specs, result files and output paths given to hehpa-emu and hehpa-ctrl.

Each case is one invocation with one thing wrong. It passes as a clean error when the process
  - exits with the documented code (2 for a bad input; 1 for a write error),
  - within the time limit (else: a hang),
  - without a signal, a sanitizer report or an uncaught exception (else: a crash),
  - printing a message that names what was wrong: the flag, key or field, and where the case says so
    the value and the line (else: an unclear message; exit 0 is a silent accept),
  - and leaves an earlier run's output directory byte for byte as it was (else: data lost).
Prints a table by class and exits 1 if any case is not a clean error.

Usage: hostile_inputs.py HEHPA_EMU HEHPA_CTRL SOURCE_DIR [--jobs N] [--every N] [--json FILE] [--list]
"""
import argparse
import concurrent.futures
import hashlib
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

TIMEOUT_S = 60
CRASH_MARKERS = ("AddressSanitizer", "UndefinedBehaviorSanitizer", "runtime error:", "LeakSanitizer",
                 "terminate called", "std::bad_alloc", "Segmentation fault", "core dumped")


class Case:
    def __init__(self, cls, argv, must=(), files=None, expect=2, protect=None, tool="emu", stdout=None):
        self.cls = cls            # the class of bad input, for the table
        self.argv = argv          # after the tool; {w} is the case's work directory, {prev} the protected one
        self.must = list(must)    # strings the message must contain (case-insensitive)
        self.files = files or {}  # name in {w} -> text (str) or bytes
        self.expect = expect
        self.protect = protect    # "sim" or "campaign": an earlier output directory that must not change
        self.tool = tool
        self.stdout = stdout      # a path for the process's standard output, e.g. /dev/full


def snapshot(directory):
    digest = {}
    for path in sorted(pathlib.Path(directory).rglob("*")):
        if path.is_file() and path.name != ".hehpa.lock":
            digest[str(path.relative_to(directory))] = hashlib.sha256(path.read_bytes()).hexdigest()
    return digest


# ---- parameters -------------------------------------------------------------------------------

def parse_range(text):
    m = re.fullmatch(r"([\[(])\s*([^,]+),\s*([^\])]+)([\])])", text)
    return m.group(1) == "[", float(m.group(2)), float(m.group(3)), m.group(4) == "]"


def outside(lo_closed, lo, hi, hi_closed):
    """Values just outside the range, written so that they parse exactly."""
    below = lo - max(1.0, abs(lo)) * 1e-3 if lo_closed else lo
    above = hi + max(1.0, abs(hi)) * 1e-3 if hi_closed else hi
    return [repr(below), repr(above)]


def rotate(values, count, start):
    """count of values, from start on: each key gets a few of the bad values, and every value is tried."""
    return [values[(start + i) % len(values)] for i in range(min(count, len(values)))]


def parameter_cases(reference):
    cases = []
    n = 0
    for section, keys in reference.items():
        if section.startswith("_"):
            continue
        for key, entry in keys.items():
            if key.startswith("_"):
                continue
            value = entry["value"]
            full = f"{section}.{key}"
            n += 1
            bad = []
            if isinstance(value, bool):
                bad = ["maybe", "2", "", "nan", "True"]
            elif "choices" in entry:
                bad = ["nope", "", entry["choices"][0].upper()]
            else:
                bad = outside(*parse_range(entry["range"])) + rotate(
                    ["nan", "inf", "-inf", "1e400", "abc", "", "5 furlong", "0x10", " 1", "1 ", "1e-400x"], 3, 3 * n)
                if isinstance(value, int):
                    bad.append(repr(value + 0.5))
            for text in bad:
                cases.append(Case("--set", ["sim", "--out", "{prev}", "--set", f"{full}={text}"],
                                  must=[full, f"={text}"], protect="sim"))
            # The same key in a parameter file: out of range, and of the wrong type.
            if isinstance(value, bool):
                file_values = ['"yes"', "1", "null"]
            elif "choices" in entry:
                file_values = ['"nope"', "3", "null"]
            else:
                file_values = outside(*parse_range(entry["range"])) + rotate(
                    ['"12"', "null", "[1]", '{"value": 1, "unit": "furlong"}', "true", '{"value": "1"}', "{}"], 1, n)
            for text in file_values:
                body = f'{{"{section}": {{"{key}": {text}}}}}'
                cases.append(Case("params file", ["sim", "--out", "{prev}", "--params", "{w}/p.json"],
                                  must=[key, "p.json"], files={"p.json": body}, protect="sim"))
    # --set itself
    for text in ["m_P", "=80", "m_P==80", "m_P= 80", " m_P=80", "m_P=80 ", "plant.=80", ".m_P=80", "plant..m_P=80",
                 "nosuch.m_P=80", "plant.nosuch=1", "controller.m_P=80", "m_P=80=90", "m_P=\t80", "m_P=8,0"]:
        cases.append(Case("--set", ["sim", "--out", "{prev}", "--set", text], must=["--set"], protect="sim"))
    # Cross-key constraints
    for sets, key in [(["plant.a_R=0.019"], "a_R"), (["plant.u_s_min=10", "plant.u_s_max=-10"], "u_s_m"),
                      (["controller.alpha_P=7", "controller.gamma_P=5"], "alpha_P"),
                      (["controller.gamma_P=11"], "gamma_P"), (["plant.u_PC_min=10", "plant.u_PC_max=0"], "u_PC_m"),
                      (["sensors.p_B_min=2", "sensors.p_B_max=1"], "p_B_m"),
                      (["scenario.pulse_t_on=0.09", "scenario.pulse_t_off=0.01"], "pulse_t_o")]:
        argv = ["sim", "--out", "{prev}"]
        for s in sets:
            argv += ["--set", s]
        cases.append(Case("cross-key", argv, must=[key], protect="sim"))
    # Whole parameter files
    files = {
        "empty": "", "not JSON": "m_P = 80", "truncated": '{"plant": {"m_P": 8', "array": "[1, 2]",
        "number": "42", "null": "null", "string": '"plant"', "unknown section": '{"plnt": {"m_P": 80}}',
        "unknown key": '{"plant": {"m_p": 80}}', "section not a map": '{"plant": 80}',
        "duplicate section": '{"plant": {"m_P": 80}, "plant": {"m_L": 10}}',
        "duplicate key": '{"plant": {"m_P": 80, "m_P": 90}}', "NaN literal": '{"plant": {"m_P": NaN}}',
        "Infinity literal": '{"plant": {"m_P": Infinity}}', "1e400": '{"plant": {"m_P": 1e400}}',
        "trailing text": '{"plant": {"m_P": 80}} {"plant": {}}', "trailing comma": '{"plant": {"m_P": 80,}}',
        "comment": '{"plant": {"m_P": 80 /* kg */}}', "value map without value": '{"plant": {"m_P": {"unit": "kg"}}}',
        "unknown field in value map": '{"plant": {"m_P": {"value": 80, "unti": "kg"}}}',
        "unit of another quantity": '{"plant": {"m_P": {"value": 80, "unit": "Pa"}}}',
        "deep nesting": "[" * 100000 + "]" * 100000, "NUL byte": '{"plant": {"m_P": 80}}\x00',
        "invalid UTF-8": b'{"plant": {"m_\xff": 80}}', "BOM then garbage": "\ufeff{plant}",
    }
    for name, body in files.items():
        cases.append(Case("params file", ["sim", "--out", "{prev}", "--params", "{w}/p.json"], must=["p.json"],
                          files={"p.json": body}, protect="sim"))
    for path in ["/dev/zero", "/dev/null", "/", "{w}/nonexistent.json", "{w}/fifo", "{w}/big.json"]:
        files = {"big.json": '{"plant": {}}' + " " * (1 << 20)} if path.endswith("big.json") else {}
        cases.append(Case("params file", ["sim", "--out", "{prev}", "--params", path],
                          must=[path.replace("{w}/", "")], files=files, protect="sim"))
        cases.append(Case("params file", ["params", "--params", path], must=[path.replace("{w}/", "")], files=files))
    return cases


# ---- flags ------------------------------------------------------------------------------------

def flag_cases():
    cases = []
    generic = ["", "abc", "nan", "inf", "-inf", "1e400", "-1", "0x10", "1,5", "5 s", " 1", "99999999999999999999999"]
    real_positive = generic + ["0", "-0", "1e-400"]
    integer = generic + ["1.5", "-0.5", "1e3"]
    sim = ["sim", "--out", "{prev}"]
    run = ["run", "--out", "{prev}", "--mode", "lockstep", "--can", "hostile0"]
    table = [
        (sim, "--duration", real_positive + ["3601", "1 h"]), (sim, "--step-us", integer + ["0", "1000001"]),
        (sim, "--io-us", integer + ["0", "33"]), (sim, "--spin-us", integer), (sim, "--cpu", integer + ["100000"]),
        (sim, "--profile", ["", "sinus", "{w}/none.csv", "/dev/zero"]), (sim, "--disturbance", ["", "maybe"]),
        (sim, "--trace", ["", "some"]), (sim, "--trace-format", ["", "mdf", "HDF5"]),
        (sim, "--trace-every", integer + ["0", "1000000001"]), (sim, "--controller", ["", "pid"]), (sim, "--mode", ["", "lockstep"]),
        (sim, "--on-overrun", ["", "ignore"]), (sim, "--valve-electronics", ["", "yes"]),
        (sim, "--scenario", ["", "{w}/none.yaml", "/dev/zero", "/"]),
        (run, "--watchdog-ms", real_positive), (run, "--start-timeout", real_positive),
        (run, "--lockstep-timeout", real_positive), (run, "--bitrate", real_positive),
        (run, "--data-bitrate", real_positive), (run, "--dds-domain", integer + ["231"]),
        (run, "--duration", real_positive), (run, "--controller-on", ["", "tcp"]),
        (["bus-load"], "--bitrate", real_positive), (["bus-load", "--bitrate", "1e6"], "--data-bitrate", real_positive),
        (["bus-load", "--bitrate", "1e6"], "--io-us", integer + ["0"]),
        (["bench"], "--repeats", integer + ["0", "100001"]),
        (["params"], "--duration", real_positive), (["params"], "--step-us", integer + ["0"]),
        (["dbc"], "--io-us", integer + ["0"]),
    ]
    spec = "{w}/spec.yaml"
    spec_files = {"spec.yaml": "name: hostile\nduration: 30 ms\n"}
    campaign = ["campaign", spec, "--out", "{w}/out"]
    table += [(campaign, "--jobs", integer + ["0", "4097"]), (campaign, "--replay", integer + ["1"]),
              (campaign, "--run-timeout", real_positive), (campaign, "--stop-grace", real_positive),
              (campaign, "--worst", integer + ["101"]), (campaign, "--shard", ["", "1", "2/2", "-1/2", "0/0", "a/b",
                                                                              "1/2/3", "0.5/2", "0/99999999999999999999"]),
              (campaign, "--controller-timeout", real_positive), (campaign, "--dds-domain", integer),
              (campaign, "--mode", ["", "free"]), (campaign, "--trace-format", ["", "mdf", "hdf5"]),
              (campaign, "--trace-every", integer + ["0", "2"]),
              (campaign, "--progress-every", [v for v in generic if v != "5 s"] + ["0s", "0runs", "1.5runs", "2 h", "1e9s", "s", "runs", "10 s "])]
    for base, flag, values in table:
        for value in values:
            argv = base + [flag, value]
            files = spec_files if base is campaign else {}
            path = value.startswith(("/", "{w}"))  # a file's reader names the file
            cases.append(Case("flags", argv, must=[value.replace("{w}/", "")] if path else [flag], files=files,
                              protect="sim" if "{prev}" in base else None))
    ctrl = ["--can", "hostile0"]
    for flag, values in [("--step-us", integer + ["0"]), ("--timeout", real_positive), ("--dds-domain", integer),
                         ("--controller", ["", "pid"]), ("--reference", ["", "wire"]),
                         ("--profile", ["", "sinus", "{w}/none.csv"]), ("--valve-electronics", ["", "yes"]),
                         ("--fault-command", ["", "1", "a:0", "1:a", "1:0:go", "-1:0", "1:99", "1.5:0",
                                              "99999999999999999999:0"])]:
        for value in values:
            must = [value.replace("{w}/", "")] if value.startswith(("/", "{w}")) else [flag]
            cases.append(Case("flags", ctrl + [flag, value], must=must, tool="ctrl"))
    for argv, must in [(["sim"], "--out"), (["sim", "--out"], "--out"), (["sim", "--out", "{prev}", "--bogus"], "--bogus"),
                       (["nosuch"], "nosuch"), (["run", "--out", "{prev}"], "--mode"),
                       (["run", "--out", "{prev}", "--mode", "lockstep"], "--can"),
                       (["sim", "--out", "{prev}", "--valve-input", "{w}/v.csv"], "--valve-input"),
                       (["campaign", "--out", "{w}/o"], "spec"), (["merge", "--out", "{w}/o"], "shards"),
                       (["sim", "--out", "{prev}", "--compare", "--controller", "none"], "--compare"),
                       ([], "subcommand")]:
        cases.append(Case("flags", argv, must=[must], protect="sim" if "{prev}" in argv else None,
                          files={"v.csv": "t,u_s,u_PC\n0,0,0\n"}))
    for argv, must in [([], "--can"), (["--can", "hostile0", "--dds"], "--dds"),
                       (["--can", "hostile0", "--profile", "sine", "--reference", "bus"], "--reference")]:
        cases.append(Case("flags", argv, must=[must], tool="ctrl"))
    return cases


# ---- scenarios --------------------------------------------------------------------------------

BASE_FAULTS = [
    {"kind": "disturbance", "shape": "trapezoid", "start": "10 ms", "duration": "10 ms", "rise": "2 ms",
     "amplitude": "100 N"},
    {"kind": "disturbance", "shape": "train", "start": "10 ms", "duration": "40 ms", "period": "10 ms",
     "width": "3 ms", "rise": "1 ms", "amplitude": "50 N"},
    {"kind": "disturbance", "shape": "random", "start": "10 ms", "duration": "40 ms", "count": "3",
     "width": "3 ms", "amplitude_min": "10 N", "amplitude": "50 N"},
    {"kind": "viscosity", "shape": "ramp", "start": "10 ms", "ramp": "20 ms", "mu_visc": "0.05"},
    {"kind": "viscosity", "shape": "step", "start": "10 ms", "temperature_to": "0 degC",
     "temperature_from": "40 degC", "andrade_B": "3466 K"},
    {"kind": "pad_wear", "shape": "ramp", "start": "20 ms", "ramp": "40 ms", "mu_d": "0.35", "volume_factor": "1.05"},
    {"kind": "parameter", "key": "beta_E", "factor": "0.5", "start": "10 ms"},
    {"kind": "parameter", "key": "plant.p_ST", "value": "90 bar", "start": "10 ms", "shape": "ramp", "ramp": "5 ms"},
    {"kind": "sensor", "signal": "p_B", "mode": "bias", "start": "30 ms", "duration": "10 ms", "value": "2 bar"},
    {"kind": "sensor", "signal": "a_P", "mode": "noise", "start": "30 ms", "sigma": "0.5 m/s^2"},
    {"kind": "sensor", "signal": "p_S", "mode": "spikes", "start": "30 ms", "amplitude": "5 bar",
     "probability": "0.05"},
    {"kind": "sensor", "signal": "x_SV", "mode": "drift", "start": "30 ms", "rate": "0.001 m/s"},
    {"kind": "sensor", "signal": "v_P", "mode": "scale", "start": "30 ms", "factor": "2"},
]
# Keys a fault may leave out (README: defaults).
OPTIONAL_KEYS = {"shape", "duration", "rise", "count", "amplitude_min", "andrade_B", "temperature_from",
                 "volume_factor", "mu_d"}
SCALAR_BAD = ["5 furlong", "5 bar", "5 kg", ".nan", ".inf", "-.inf", "-5", "abc", "[1]", "{a: 1}", "''", "1e400",
              "0x10", "5ms", "~"]
WORD_BAD = ["nope", "[a]", "''", "5", "~"]


def scenario_text(faults, seed="7", extra=""):
    lines = [f"seed: {seed}", "faults:"]
    where = {}
    for i, fault in enumerate(faults):
        first = True
        for key, value in fault.items():
            lines.append(("  - " if first else "    ") + f"{key}: {value}")
            where[(i, key)] = len(lines)
            first = False
    return "\n".join(lines) + "\n" + extra, where


def scenario_cases():
    cases = []
    sim = ["sim", "--out", "{prev}", "--scenario", "{w}/s.yaml"]

    def add(text, must, argv=sim):
        cases.append(Case("scenario", argv, must=must, files={"s.yaml": text}, protect="sim"))

    n = 0
    for base in BASE_FAULTS:
        text, where = scenario_text([base])
        for key, value in base.items():
            line = where[(0, key)]
            words = key in ("kind", "shape", "signal", "mode", "key")
            n += 1
            for bad in (WORD_BAD if words else rotate(SCALAR_BAD, 5, 5 * n)):
                if key == "key" and bad == "5":
                    continue
                if not words and bad == "-5" and key in ("value", "amplitude", "amplitude_min", "temperature_to",
                                                         "temperature_from", "rate"):
                    continue  # a negative bias, drift or force is a fault like any other
                if not words and bad == "-5" and base["kind"] == "sensor" and key == "factor":
                    continue  # a scale of -5: a sensor wired the wrong way round
                fault = dict(base, **{key: bad})
                add(scenario_text([fault])[0], [key, f"line {line}"])
            if key not in ("kind", "start"):
                fault = {k: v for k, v in base.items() if k != key}
                if key in OPTIONAL_KEYS:
                    continue  # has a default
                if base["kind"] == "parameter" and key in ("factor", "value"):
                    continue  # replaced below: value and factor together
                add(scenario_text([fault])[0], [key])
        # an unknown key, a repeated key
        add(text + "    colour: red\n", ["colour"])
        first_key = list(base)[1]
        add(text + f"    {first_key}: {base[first_key]}\n", [first_key])
    fixed = [
        (scenario_text([dict(BASE_FAULTS[6], value="1e9")])[0], ["value"]),  # value and factor both
        (scenario_text([dict(BASE_FAULTS[6], key="nosuch")])[0], ["nosuch"]),
        (scenario_text([{k: v for k, v in dict(BASE_FAULTS[6], key="a_R", value="0.5").items() if k != "factor"}])[0],
         ["a_R"]),
        (scenario_text([dict(BASE_FAULTS[6], key="eta_mode")])[0], ["eta_mode"]),
        (scenario_text([dict(BASE_FAULTS[6], key="controller.T_s")])[0], ["T_s"]),
        (scenario_text([dict(BASE_FAULTS[6], factor="1e9")])[0], ["factor"]),
        (scenario_text([dict(BASE_FAULTS[5], mu_d="5")])[0], ["mu_d"]),
        (scenario_text([dict(BASE_FAULTS[10], probability="1.5")])[0], ["probability"]),
        (scenario_text([dict(BASE_FAULTS[8], start="200 ms")])[0], ["start"]),
        (scenario_text([dict(BASE_FAULTS[8], end="5 ms")])[0], ["end"]),
        (scenario_text([dict(BASE_FAULTS[2], count="2.5")])[0], ["count"]),
        (scenario_text([dict(BASE_FAULTS[2], count="100000000")])[0], ["count"]),
        (scenario_text([dict(BASE_FAULTS[8], trigger="bus")])[0], ["trigger"]),
        (scenario_text([dict(BASE_FAULTS[8], trigger="wire")])[0], ["trigger"]),
        (scenario_text([{"kind": "bus", "message": "sensors", "mode": "drop", "start": "5 ms"}])[0], ["bus"]),
        (scenario_text([dict(BASE_FAULTS[8], name="x"), dict(BASE_FAULTS[9], name="x")])[0], ["x"]),
        (scenario_text([BASE_FAULTS[8]] * 53)[0], ["52"]),
        (scenario_text([BASE_FAULTS[8]], seed="18446744073709551615")[0], ["seed"]),
        (scenario_text([BASE_FAULTS[8]], seed="-1")[0], ["seed"]),
        (scenario_text([BASE_FAULTS[8]], seed="1.5")[0], ["seed"]),
        (scenario_text([BASE_FAULTS[8]], seed="abc")[0], ["seed"]),
        (scenario_text([BASE_FAULTS[8]], extra="seed: 8\n")[0], ["seed"]),
        (scenario_text([BASE_FAULTS[8]], extra="faults: []\n")[0], ["faults"]),
        (scenario_text([BASE_FAULTS[8]], extra="---\nseed: 1\n")[0], ["document"]),
        (scenario_text([BASE_FAULTS[8]], extra="colour: red\n")[0], ["colour"]),
        (scenario_text([BASE_FAULTS[8]], extra="acceptance:\n  settle_after: 10 s\n")[0], ["settle_after"]),
        (scenario_text([BASE_FAULTS[8]], extra="acceptance:\n  p_S_min: 100 bar\n  p_S_max: 90 bar\n")[0], ["p_S_m"]),
        (scenario_text([BASE_FAULTS[8]], extra="acceptance:\n  a_error_max: -1\n")[0], ["a_error_max"]),
        (scenario_text([BASE_FAULTS[8]], extra="acceptance:\n  a_error_max: 1 bar\n")[0], ["a_error_max"]),
        (scenario_text([BASE_FAULTS[8]], extra="acceptance:\n  no_solver_failure: maybe\n")[0], ["no_solver_failure"]),
        (scenario_text([BASE_FAULTS[8]], extra="acceptance:\n  a_eror_max: 1\n")[0], ["a_eror_max"]),
        ("", ["faults"]), ("[]", ["map"]), ("faults: 3\n", ["faults"]),
        ("faults:\n  - 3\n", ["faults[0]"]), ("faults:\n  - {}\n", ["kind"]), ("\tfaults: []\n", ["line"]),
        ("faults: [\n", ["line"]), ("faults: &a [*a]\n", ["faults"]), ("{{{{", ["line"]),
        (b"faults:\n  - kind: sensor\xff\n", ["line"]), ("faults:\n" + "  - " * 1 + "[" * 50000 + "\n", ["line"]),
    ]
    for text, must in fixed:
        add(text, must)
    for path in ["/dev/zero", "/", "{w}/none.yaml", "{w}/fifo", "{w}/big.yaml"]:
        files = {"big.yaml": "faults: []\n" + "#" * (1 << 20) + "\n"} if path.endswith("big.yaml") else {}
        cases.append(Case("scenario", ["sim", "--out", "{prev}", "--scenario", path],
                          must=[path.replace("{w}/", "")], files=files, protect="sim"))
    return cases


# ---- CSV inputs -------------------------------------------------------------------------------

def csv_cases():
    cases = []
    profiles = {
        "empty": "", "header only": "t,a_T\n", "one column": "t\n0\n0.1\n", "three columns": "t,a_T,x\n0,1,2\n1,1,2\n",
        "text value": "t,a_T\n0,1\n0.05,abc\n0.1,2\n", "nan": "t,a_T\n0,1\n0.05,nan\n0.1,2\n",
        "inf": "t,a_T\n0,1\n0.05,inf\n0.1,2\n", "huge a_T": "t,a_T\n0,1\n0.05,1e300\n0.1,2\n",
        "t backwards": "t,a_T\n0,1\n0.05,2\n0.04,2\n", "t repeated": "t,a_T\n0,1\n0.05,2\n0.05,3\n",
        "negative t": "t,a_T\n-1,1\n0.1,2\n", "t huge": "t,a_T\n0,1\n1e300,2\n", "missing value": "t,a_T\n0,1\n0.05,\n",
        "extra value": "t,a_T\n0,1\n0.05,1,2\n", "semicolons": "t;a_T\n0;1\n0.1;2\n", "NUL": "t,a_T\n0,1\x00\n0.1,2\n",
        "hex": "t,a_T\n0,0x10\n0.1,2\n", "1e400": "t,a_T\n0,1e400\n0.1,2\n", "binary": b"\xff\xfe\x00\x01" * 100,
    }
    for name, body in profiles.items():
        cases.append(Case("profile CSV", ["sim", "--out", "{prev}", "--profile", "{w}/p.csv"], must=["p.csv"],
                          files={"p.csv": body}, protect="sim"))
    for path in ["/dev/zero", "{w}/fifo", "{w}/dir.csv", "{w}/none.csv"]:
        cases.append(Case("profile CSV", ["sim", "--out", "{prev}", "--profile", path], must=[path.replace("{w}/", "")],
                          protect="sim"))
    valves = {
        "empty": "", "header only": "t,u_s,u_PC\n", "two columns": "t,u_s\n0,1\n", "text": "t,u_s,u_PC\n0,1,abc\n",
        "nan": "t,u_s,u_PC\n0,nan,1\n", "inf": "t,u_s,u_PC\n0,1,inf\n", "out of range": "t,u_s,u_PC\n0,1e9,1\n",
        "t backwards": "t,u_s,u_PC\n0,1,1\n0.05,1,1\n0.01,1,1\n", "negative t": "t,u_s,u_PC\n-1,1,1\n",
        "missing": "t,u_s,u_PC\n0,1\n", "extra": "t,u_s,u_PC\n0,1,1,1\n", "1e400": "t,u_s,u_PC\n0,1e400,1\n",
    }
    for name, body in valves.items():
        cases.append(Case("valve-input CSV", ["sim", "--out", "{prev}", "--controller", "none", "--valve-input", "{w}/v.csv"],
                          must=["v.csv"], files={"v.csv": body}, protect="sim"))
    for path in ["/dev/zero", "{w}/fifo", "{w}/none.csv"]:
        cases.append(Case("valve-input CSV", ["sim", "--out", "{prev}", "--controller", "none", "--valve-input", path],
                          must=[path.replace("{w}/", "")], protect="sim"))
    return cases


# ---- campaign specs ---------------------------------------------------------------------------

def campaign_cases():
    cases = []
    head = "name: hostile\nduration: 30 ms\n"
    fault = "faults:\n  - {kind: sensor, signal: p_B, mode: bias, start: 1 ms, duration: 2 ms, value: 0}\n"

    def add(text, must, argv=None, extra_files=None):
        files = {"spec.yaml": text}
        files.update(extra_files or {})
        cases.append(Case("campaign spec", argv or ["campaign", "{w}/spec.yaml", "--out", "{w}/out", "--no-plots"],
                          must=must, files=files))

    axes = [
        ('{path: "faults[0].value", range: [1 bar, 0 bar], steps: 3}', ["range"]),
        ('{path: "faults[0].value", range: [0 bar, 1 bar], steps: 0}', ["steps"]),
        ('{path: "faults[0].value", range: [0 bar, 1 bar], steps: 1.5}', ["steps"]),
        ('{path: "faults[0].value", range: [0 bar, 1 bar], steps: 100000000}', ["steps"]),
        ('{path: "faults[0].value", range: [0 bar, 0 bar], steps: 3}', ["steps"]),
        ('{path: "faults[0].value", range: [0 bar], steps: 3}', ["range"]),
        ('{path: "faults[0].value", range: [0 bar, 1 kg], steps: 3}', ["kg"]),
        ('{path: "faults[0].value", range: [.nan, 1], steps: 3}', ["range"]),
        ('{path: "faults[0].value", values: []}', ["values"]),
        ('{path: "faults[0].value", values: [1, 1]}', ["values"]),
        ('{path: "faults[0].value", values: [abc]}', ["abc"]),
        ('{path: "faults[0].value"}', ["values"]),
        ('{path: "faults[0].value", values: [1], range: [0, 1], steps: 2}', ["range"]),
        ('{path: "faults[1].value", values: [1, 2]}', ["faults[1]"]),
        ('{path: "faults[0].nosuch", values: [1, 2]}', ["nosuch"]),
        ('{path: "faults[0].signal", values: [p_B, nosuch]}', ["nosuch"]),
        ('{path: "set.plant.m_P", values: [80, -1]}', ["m_P", "run"]),
        ('{path: "set.plant.a_R", values: [0.005, 0.5]}', ["a_R", "run"]),
        ('{path: "set.plant.nosuch", values: [1]}', ["nosuch"]),
        ('{path: "set.solver.substeps", range: [1, 4.5], steps: 3}', ["substeps"]),
        ('{path: "set.solver.substeps", range: [1, 3], steps: 5}', ["substeps"]),
        ('{path: seed, values: [1, -1]}', ["seed"]),
        ('{path: seed, values: [1.5]}', ["seed"]),
        ('{path: controller, values: [ftsmc, pid]}', ["pid"]),
        ('{path: profile, values: [sine, "{w}/none.csv"]}', ["none.csv"]),
        ('{path: profile, values: [sine, /dev/zero]}', ["/dev/zero"]),
        ('{path: disturbance, values: [on, maybe]}', ["maybe"]),
        ('{path: nosuch, values: [1]}', ["nosuch"]),
        ('{path: "faults[0].start", values: [1 ms, 40 ms]}', ["start", "run"]),
        ('{path: "faults[0].value", values: [1 bar]}\n    - {path: "faults[0].value", values: [2 bar]}', ["faults[0].value"]),
    ]
    for axis, must in axes:
        add(head + fault + "vary:\n  axes:\n    - " + axis + "\n", must)
    for axis, must in [('{path: "faults[0].value", range: [0, 1 kg]}', ["kg"]),
                       ('{path: "set.plant.a_R", range: [0.005, 0.5]}', ["a_R"]),
                       ('{path: "faults[0].value", values: [1, 2], range: [0, 1]}', ["range"])]:
        add(head + fault + "vary:\n  mode: random\n  samples: 10\n  seed: 1\n  axes:\n    - " + axis + "\n", must)
    for vary, must in [("mode: random\n  samples: 0\n  seed: 1", ["samples"]), ("mode: random\n  seed: 1", ["samples"]),
                       ("mode: random\n  samples: 1.5\n  seed: 1", ["samples"]), ("mode: sweep", ["sweep"]),
                       ("mode: random\n  samples: 10\n  seed: -1", ["seed"]), ("axes: 3", ["axes"]),
                       ("axes: [{path: seed, values: [1]}]\n  colour: red", ["colour"])]:
        add(head + fault + "vary:\n  " + vary + "\n", must)
    for text, must in [
        ("", ["empty"]), ("name: [x]\n", ["name"]),
        (head + "params: {w}/none.json\n", ["none.json"]), (head + "params: /dev/zero\n", ["/dev/zero"]),
        (head + "step_us: 33\nio_us: 100\n", ["io_us"]), (head + "step_us: 0\n", ["step_us"]),
        (head + "step_us: 1.5\n", ["step_us"]), (head + "io_us: 150\n", ["io_us"]), (head + "duration: 0\n", ["duration"]),
        ("name: x\nduration: 2 h\n", ["duration"]), ("name: x\nduration: 5 bar\n", ["duration"]),
        (head + "controller: pid\n", ["pid"]), (head + "controller: {command: 'true', transport: tcp}\n", ["tcp"]),
        (head + "controller: {transport: can}\n", ["command"]), (head + "controller: {command: '', transport: can}\n", ["command"]),
        (head + "profile: sinus\n", ["sinus"]), (head + "disturbance: maybe\n", ["maybe"]),
        (head + "set: {m_P: -1}\n", ["m_P"]), (head + "set: {a_R: 0.5}\n", ["a_R"]), (head + "set: {nosuch: 1}\n", ["nosuch"]),
        (head + "set: [m_P]\n", ["set"]), (head + "scenario: {w}/none.yaml\n", ["none.yaml"]),
        (head + "scenario: {w}/none.yaml\n" + fault, ["scenario"]), (head + "valve_electronics: maybe\n", ["maybe"]),
        (head + "acceptance:\n  settle_after: 1 s\n", ["settle_after"]),
        (head + "acceptance:\n  p_S_min: 100 bar\n  p_S_max: 90 bar\n", ["p_S_m"]),
        (head + "acceptance:\n  a_error_max: nan\n", ["a_error_max"]), (head + "acceptance:\n  colour: 1\n", ["colour"]),
        (head + "colour: red\n", ["colour"]), (head + "name: again\n", ["name"]), (head + "---\nname: y\n", ["document"]),
        (head + fault + "faults: []\n", ["faults"]), ("name: x\nduration: 30 ms\nfaults:\n  - {kind: sensor}\n", ["signal"]),
        (head + "faults:\n  - {kind: sensor, signal: p_B, mode: bias, start: 50 ms, value: 1}\n", ["start"]),
        (head + "faults:\n  - {kind: bus, message: command, mode: drop, start: 1 ms}\n", ["bus"]),
        (head + "faults:\n  - {kind: sensor, signal: p_B, mode: bias, trigger: bus, value: 1}\n", ["trigger"]),
        ("{{{", ["line"]), ("name: x\n\tduration: 5 ms\n", ["line"]), (b"name: \xff\xfe\n", ["line"]),
    ]:
        add(text, must)
    # A results file in the way, and resuming a directory with another spec's results
    for results, must in [("not json\n", ["results.jsonl"]), ('{"run": 5000, "verdict": "pass"}\n', ["5000"]),
                          ('{"run": -1, "verdict": "pass"}\n', ["-1"]), ('{"run": 0, "verdict": "maybe"}\n', ["maybe"]),
                          ('{"run": "0", "verdict": "pass"}\n', ["run"])]:
        cases.append(Case("results file", ["campaign", "{prevspec}", "--out", "{w}/out", "--resume", "--no-plots"],
                          must=must, files={"out/campaign.json": None, "out/results.jsonl": results}))
    for results, must, code in [("not json\n", ["results.jsonl"], 2), ('{"run": 5000, "verdict": "pass"}\n', ["5000"], 2),
                                ("", ["no result"], 6)]:
        cases.append(Case("results file", ["merge", "--out", "{w}/m", "--no-plots", "{w}/a"], must=must, expect=code,
                          files={"a/results.jsonl": results, "a/campaign.json": None}))
    for argv, must in [(["merge", "--out", "{w}/m", "{w}/none"], ["none"]),
                       (["merge", "--out", "{w}/m", "/dev/zero"], ["/dev/zero"]),
                       (["merge", "--out", "{w}/m", "{prevc}", "{prevc}"], ["twice"]),
                       (["campaign", "{w}/spec.yaml", "--out", "{prevc}", "--no-plots"], ["--resume"]),
                       (["campaign", "{w}/spec.yaml", "--out", "{prevc}", "--resume", "--no-plots"], ["spec"]),
                       (["campaign", "{w}/spec.yaml", "--out", "{prevc}", "--replay", "99", "--no-plots"], ["99"])]:
        cases.append(Case("results file", argv, must=must, files={"spec.yaml": "name: other\nduration: 40 ms\n"},
                          protect="campaign"))
    return cases


# ---- output paths -----------------------------------------------------------------------------

def output_cases():
    cases = []
    for out, must in [("/dev/full", "/dev/full"), ("/dev/null/x", "/dev/null/x"), ("{w}/file", "file"),
                      ("/proc/self/x", "/proc/self/x"), ("", "--out")]:
        cases.append(Case("output path", ["sim", "--out", out, "--duration", "0.002"], must=[must],
                          files={"file": "x"}))
        cases.append(Case("output path", ["campaign", "{w}/spec.yaml", "--out", out, "--no-plots"], must=[must],
                          files={"file": "x", "spec.yaml": "name: x\nduration: 30 ms\n"}))
    cases.append(Case("output path", ["sim", "--out", "{w}/o", "--duration", "0.002", "--junit", "/dev/full"],
                      must=["/dev/full"], expect=1))
    cases.append(Case("output path", ["sim", "--out", "{w}/o", "--duration", "0.002", "--junit", "/dev/null/x"],
                      must=["/dev/null/x"], expect=1))
    cases.append(Case("output path", ["sim", "--out", "{w}/o", "--duration", "0.002"], must=["standard output"],
                      expect=1, stdout="/dev/full"))
    cases.append(Case("output path", ["params"], must=["standard output"], expect=1, stdout="/dev/full"))
    cases.append(Case("output path", ["dbc"], must=["standard output"], expect=1, stdout="/dev/full"))
    cases.append(Case("output path", ["idl"], must=["standard output"], expect=1, stdout="/dev/full"))
    cases.append(Case("output path", ["bus-load", "--bitrate", "1e6"], must=["standard output"], expect=1, stdout="/dev/full"))
    cases.append(Case("output path", ["campaign", "{w}/spec.yaml", "--out", "{w}/o", "--no-plots", "--junit",
                                      "/dev/full"], must=["/dev/full"], expect=1,
                      files={"spec.yaml": "name: x\nduration: 30 ms\n"}))
    return cases


# ---- running ----------------------------------------------------------------------------------

def materialize(case, work, prev, prevc):
    def sub(text):
        return (text.replace("{w}", str(work)).replace("{prevc}", str(prevc)).replace("{prevspec}", str(prevc) + ".yaml")
                .replace("{prev}", str(prev)))

    for name, body in case.files.items():
        path = work / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if body is None:  # a copy of the protected campaign's state file
            shutil.copy(prevc / name.split("/")[-1], path)
        elif isinstance(body, bytes):
            path.write_bytes(body)
        else:
            path.write_text(sub(body), encoding="utf-8", errors="surrogateescape")
    (work / "dir.csv").mkdir(exist_ok=True)
    if not (work / "fifo").exists():
        os.mkfifo(work / "fifo")
    return [sub(a) for a in case.argv]


def run_case(index, case, tools, root, prev, prevc, before, pristine):
    work = root / f"case-{index}"
    work.mkdir()
    argv = [tools[case.tool]] + materialize(case, work, prev, prevc)
    stdout = open(case.stdout, "w") if case.stdout else subprocess.PIPE
    try:
        proc = subprocess.run(argv, stdout=stdout, stderr=subprocess.PIPE, timeout=TIMEOUT_S, cwd=work)
        rc, err = proc.returncode, proc.stderr.decode("utf-8", "replace")
        if not case.stdout:  # a report's verdict is on standard output
            err += proc.stdout.decode("utf-8", "replace")
    except subprocess.TimeoutExpired as e:
        rc, err = None, (e.stderr or b"").decode("utf-8", "replace")
    finally:
        if case.stdout:
            stdout.close()
    shown = err.replace(str(work) + "/", "").replace(str(work), "")
    if rc is None:
        outcome = "hang"
    elif rc < 0 or rc >= 128 or any(m in err for m in CRASH_MARKERS):
        outcome = "crash"
    elif rc == 0:
        outcome = "silent accept"
    elif rc != case.expect:
        outcome = "wrong exit code"
    elif not all(m.replace("{w}/", "").lower() in shown.lower() for m in case.must) or not err.strip():
        outcome = "unclear message"
    else:
        outcome = "clean error"
    if case.protect:
        protected = prev if case.protect == "sim" else prevc
        if snapshot(protected) != before[case.protect]:
            if rc != 0:
                outcome = "data lost"
            # a silent accept may rewrite it as a run should: the next case starts from the original again
            shutil.rmtree(protected)
            shutil.copytree(pristine[case.protect], protected)
    if outcome == "clean error":
        shutil.rmtree(work, ignore_errors=True)
    return index, outcome, rc, shown.strip()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("emu")
    parser.add_argument("ctrl")
    parser.add_argument("source")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    parser.add_argument("--json", help="write every case's outcome here")
    parser.add_argument("--list", action="store_true", help="print the cases, run none")
    parser.add_argument("--every", type=int, default=1,
                        help="run every N-th case of each class of more than 100 (sanitizer builds: a process "
                             "start there costs about 0.2 s)")
    args = parser.parse_args()
    reference = json.loads((pathlib.Path(args.source) / "params" / "hehpa_reference.json").read_text())
    cases = (flag_cases() + parameter_cases(reference) + scenario_cases() + csv_cases() + campaign_cases()
             + output_cases())
    if args.every > 1:
        sizes, seen, kept = {}, {}, []
        for c in cases:
            sizes[c.cls] = sizes.get(c.cls, 0) + 1
        for c in cases:
            seen[c.cls] = seen.get(c.cls, -1) + 1
            if sizes[c.cls] <= 100 or seen[c.cls] % args.every == 0:
                kept.append(c)
        cases = kept
    if args.list:
        for i, c in enumerate(cases):
            print(i, c.cls, c.tool, " ".join(c.argv), c.must)
        return 0
    root = pathlib.Path(tempfile.mkdtemp(prefix="hehpa-hostile."))
    tools = {"emu": os.path.abspath(args.emu), "ctrl": os.path.abspath(args.ctrl)}
    if True:
        # The outputs that must survive: an earlier run, an earlier campaign.
        prev, prevc = root / "prev-sim", root / "prev-campaign"
        subprocess.run([tools["emu"], "sim", "--duration", "0.005", "--out", str(prev)], check=True,
                       stdout=subprocess.DEVNULL)
        spec = root / "prev-campaign.yaml"
        spec.write_text("name: prev\nduration: 30 ms\nvary:\n  axes:\n    - {path: controller, values: [ftsmc, smc]}\n")
        subprocess.run([tools["emu"], "campaign", str(spec), "--out", str(prevc), "--no-plots", "-j", "1"],
                       check=True, stdout=subprocess.DEVNULL)
        before = {"sim": snapshot(prev), "campaign": snapshot(prevc)}
        pristine = {"sim": root / "pristine-sim", "campaign": root / "pristine-campaign"}
        shutil.copytree(prev, pristine["sim"])
        shutil.copytree(prevc, pristine["campaign"])
        assert before["sim"] and before["campaign"]
        results = [None] * len(cases)
        # The protected directories are shared: cases that use them run one at a time, the rest in parallel.
        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            futures = [pool.submit(run_case, i, c, tools, root, prev, prevc, before, pristine)
                       for i, c in enumerate(cases) if not c.protect]
            for i, c in enumerate(cases):
                if c.protect:
                    results[i] = run_case(i, c, tools, root, prev, prevc, before, pristine)
            for f in futures:
                i, *rest = f.result()
                results[i] = (i, *rest)
    outcomes = ["clean error", "unclear message", "wrong exit code", "silent accept", "crash", "hang", "data lost"]
    table = {}
    for (i, outcome, rc, err), case in zip(results, cases):
        row = table.setdefault(case.cls, {o: 0 for o in ["tried"] + outcomes})
        row["tried"] += 1
        row[outcome] += 1
    total = {o: sum(r[o] for r in table.values()) for o in ["tried"] + outcomes}
    width = max(len(c) for c in table) + 2
    print("class".ljust(width) + "".join(f"{o:>17}" for o in ["tried"] + outcomes))
    for cls, row in list(table.items()) + [("all", total)]:
        print(cls.ljust(width) + "".join(f"{row[o]:>17}" for o in ["tried"] + outcomes))
    bad = [(r, c) for r, c in zip(results, cases) if r[1] != "clean error"]
    for (i, outcome, rc, err), case in bad[:200]:
        print(f"\n[{outcome}] case {i} ({case.cls}): {case.tool} {' '.join(case.argv)[:300]}\n  exit {rc}, must name "
              f"{case.must}; said: {err[:400]}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"table": table, "total": total,
                       "cases": [{"class": c.cls, "argv": c.argv, "outcome": r[1], "exit": r[2], "message": r[3]}
                                 for r, c in zip(results, cases)]}, f, indent=1)
    if not bad:
        shutil.rmtree(root, ignore_errors=True)
    else:
        print(f"\nwork directories of the failing cases: {root}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
