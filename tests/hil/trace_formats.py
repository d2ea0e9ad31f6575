#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""trace.h5 and trace.mat as h5py, SciPy and pandas read them, against trace.csv of the same run.

Usage: trace_formats.py HEHPA_EMU SOURCE_DIR

- the same run with --trace-format csv, hdf5 and mat: every column, its unit and every value bit for
  bit; each column's description (HDF5 attribute, MAT struct), the same in both; the summary (attribute, variable) is summary.json; pandas holds all three in equal frames;
- --trace-every 10: every 10th step and each step where a fault starts or ends, values as the CSV's;
- a campaign's --replay with --trace-format hdf5 and mat: the replay's trace.csv, bit for bit, the
  results line as the summary; without --replay the option is refused (exit 2);
- kill -9 during a real-time run: trace.h5.partial opens and holds at least every row a reader saw
  in it before the kill, each equal to the undisturbed run's.
Exit 0 when every check holds; otherwise each failed check is printed and the exit is 1.
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

import h5py  # Debian's python3-h5py
import numpy
import pandas  # Debian's python3-pandas
import scipy.io  # Debian's python3-scipy


def csv_frame(path):
    frame = pandas.read_csv(path, float_precision="round_trip").astype("float64")  # HDF5 keeps doubles
    units = {c.split("[")[0]: c.split("[")[1].rstrip("]") for c in frame.columns}
    frame.columns = [c.split("[")[0] for c in frame.columns]
    return frame, units


def h5_frame(path, swmr=False):
    # A file whose writer was killed in single-writer/multiple-reader mode opens as a SWMR reader.
    with h5py.File(path, "r", swmr=swmr) as f:
        columns = json.loads(f.attrs["columns"])
        # A kill in the middle of a flush leaves the last columns a flush shorter: the rows are those
        # every column holds.
        rows = min(len(f[c]) for c in columns)
        frame = pandas.DataFrame({c: f[c][:rows] for c in columns})
        units = {c: f[c].attrs["unit"] for c in columns}
        summary = json.loads(f.attrs["summary"]) if "summary" in f.attrs else None
        metadata = json.loads(f.attrs["metadata"])
    return frame, units, summary, metadata


def mat_frame(path):
    m = scipy.io.loadmat(path)
    columns = json.loads(str(m["columns"][0]))
    frame = pandas.DataFrame({c: m[c][:, 0] for c in columns})
    units = {c: str(m["units"][c][0, 0][0]) for c in columns}
    return frame, units, json.loads(str(m["summary"][0])), json.loads(str(m["metadata"][0]))


def h5_descriptions(path):
    with h5py.File(path, "r") as f:
        return {c: f[c].attrs["description"] for c in json.loads(f.attrs["columns"])}


def mat_descriptions(path):
    m = scipy.io.loadmat(path)
    return {c: str(m["descriptions"][c][0, 0][0]) for c in json.loads(str(m["columns"][0]))}


def run(emu, *args):
    r = subprocess.run([emu, *args], capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(args)}: exit {r.returncode}: {r.stderr}")


def main():
    emu, source = sys.argv[1], sys.argv[2]
    scenario = os.path.join(source, "profiles/scenarios/pad-wear.yaml")
    problems = []
    with tempfile.TemporaryDirectory(prefix="hehpa-trace-formats-") as work:
        csv_dir, h5_dir, every_dir = (os.path.join(work, d) for d in ("csv", "h5", "every"))
        run(emu, "sim", "--scenario", scenario, "--out", csv_dir)
        run(emu, "sim", "--scenario", scenario, "--out", h5_dir, "--trace-format", "hdf5")
        csv, csv_units = csv_frame(os.path.join(csv_dir, "trace.csv"))
        h5, h5_units, summary, metadata = h5_frame(os.path.join(h5_dir, "trace.h5"))
        if list(h5.columns) != list(csv.columns):
            problems.append(f"columns differ: {list(h5.columns)} vs {list(csv.columns)}")
        if h5_units != csv_units:
            problems.append(f"units differ: {h5_units} vs {csv_units}")
        if len(h5) != len(csv) or len(csv) != 1001:
            problems.append(f"{len(h5)} rows in trace.h5, {len(csv)} in trace.csv (1001 expected)")
        for c in csv.columns:
            if c in h5 and not numpy.array_equal(csv[c].to_numpy(), h5[c].to_numpy()):
                problems.append(f"column {c} differs")
        with open(os.path.join(h5_dir, "summary.json")) as f:
            if summary != json.load(f):
                problems.append("trace.h5's summary attribute is not summary.json")
        if metadata.get("parameters", {}).get("plant", {}).get("m_P") != 75.0 or "tool" not in metadata:
            problems.append(f"metadata lacks the parameters or the tool: {list(metadata)}")
        if not h5.equals(csv):
            problems.append("pandas: the frames of trace.h5 and trace.csv are not equal")

        mat_dir = os.path.join(work, "mat")
        run(emu, "sim", "--scenario", scenario, "--out", mat_dir, "--trace-format", "mat")
        mat, mat_units, mat_summary, mat_metadata = mat_frame(os.path.join(mat_dir, "trace.mat"))
        if list(mat.columns) != list(csv.columns) or mat_units != csv_units:
            problems.append(f"trace.mat's columns or units differ: {mat_units}")
        if not mat.equals(csv):
            problems.append("trace.mat's values differ from trace.csv's")
        with open(os.path.join(mat_dir, "summary.json")) as f:
            if mat_summary != json.load(f):
                problems.append("trace.mat's summary is not summary.json")
        if mat_metadata.get("parameters") != metadata.get("parameters"):
            problems.append("trace.mat's metadata lacks the parameters")
        descriptions = h5_descriptions(os.path.join(h5_dir, "trace.h5"))
        if mat_descriptions(os.path.join(mat_dir, "trace.mat")) != descriptions:
            problems.append("trace.mat's descriptions differ from trace.h5's")
        if sorted(descriptions) != sorted(csv.columns) or not all(len(d) > 10 for d in descriptions.values()):
            problems.append(f"a column without its description: {descriptions}")
        if not descriptions.get("p_B_meas", "").startswith("brake chamber pressure"):
            problems.append(f"p_B_meas is described as {descriptions.get('p_B_meas')!r}")
        if os.path.exists(os.path.join(mat_dir, "trace.mat.columns")):
            problems.append("trace.mat.columns/ was left behind")

        run(emu, "sim", "--scenario", scenario, "--out", every_dir, "--trace-format", "hdf5", "--trace-every", "10")
        every, _, _, _ = h5_frame(os.path.join(every_dir, "trace.h5"))
        edges = [i for i in range(1, len(csv)) if csv["faults"][i] != csv["faults"][i - 1]]
        expected = sorted(set(range(0, len(csv), 10)) | set(edges))
        if not edges:
            problems.append("the scenario's fault never starts: no edge to check")
        if len(every) != len(expected) or not every.reset_index(drop=True).equals(
                csv.iloc[expected].reset_index(drop=True)):
            problems.append(f"--trace-every 10: {len(every)} rows, expected {len(expected)} (every 10th and the "
                            f"fault edges {edges}) equal to the CSV's")

        spec = os.path.join(source, "profiles/campaigns/pad-wear-sweep.yaml")
        replays = {}
        for fmt in ("csv", "hdf5", "mat"):
            replay_dir = os.path.join(work, "replay-" + fmt)
            r = subprocess.run([emu, "campaign", spec, "--replay", "3", "--no-plots", "--trace-format", fmt, "--out",
                                replay_dir], capture_output=True, text=True, timeout=300)
            if r.returncode not in (0, 6):
                problems.append(f"campaign --replay 3 --trace-format {fmt}: exit {r.returncode}: {r.stderr}")
                continue
            replays[fmt] = replay_dir
        if len(replays) == 3:
            replay_csv, _ = csv_frame(os.path.join(replays["csv"], "trace.csv"))
            replay_h5, _, replay_summary, _ = h5_frame(os.path.join(replays["hdf5"], "trace.h5"))
            replay_mat, _, _, _ = mat_frame(os.path.join(replays["mat"], "trace.mat"))
            if not replay_h5.equals(replay_csv) or not replay_mat.equals(replay_csv):
                problems.append("a campaign replay's trace.h5 or trace.mat differs from its trace.csv")
            with open(os.path.join(replays["hdf5"], "result.json")) as f:
                result = json.load(f)
            result.pop("wall_ms")
            replay_summary.pop("wall_ms")
            if replay_summary != result:
                problems.append("a replay's trace.h5 summary is not its result.json")
        refused = subprocess.run([emu, "campaign", spec, "--trace-format", "hdf5", "--out", os.path.join(work, "r")],
                                 capture_output=True, text=True, timeout=60)
        if refused.returncode != 2 or "--replay" not in refused.stderr:
            problems.append(f"--trace-format without --replay: exit {refused.returncode}, {refused.stderr.strip()}")

        # kill -9 in the middle of a real-time run.
        full_dir, killed_dir = os.path.join(work, "full"), os.path.join(work, "killed")
        run(emu, "sim", "--duration", "4", "--out", full_dir)
        full, _ = csv_frame(os.path.join(full_dir, "trace.csv"))
        process = subprocess.Popen([emu, "sim", "--mode", "realtime", "--on-overrun", "warn", "--duration", "4",
                                    "--trace-format", "hdf5", "--out", killed_dir],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        partial = os.path.join(killed_dir, "trace.h5.partial")
        seen, deadline = 0, time.monotonic() + 30
        while seen < 1000 and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.2)
            try:
                with h5py.File(partial, "r", swmr=True) as f:  # a reader beside the writer
                    seen = len(f["t"])
            except (OSError, KeyError):
                pass
        time.sleep(1.2)  # one more flush (at least once a second)
        process.send_signal(signal.SIGKILL)
        process.wait()
        if os.path.exists(os.path.join(killed_dir, "trace.h5")):
            problems.append("a killed run's trace was renamed into place")
        try:
            kept, _, kept_summary, _ = h5_frame(partial, swmr=True)
            print(f"kill -9 in a 4 s real-time run: a reader saw {seen} rows, {len(kept)} kept in trace.h5.partial")
            if seen < 1000 or len(kept) < seen:
                problems.append(f"a reader saw {seen} rows before the kill, {len(kept)} are kept")
            if kept_summary is not None:
                problems.append("a killed run's trace has a summary")
            if not kept.equals(full.iloc[:len(kept)]):
                problems.append("the rows a kill kept differ from the run's")
        except OSError as e:
            problems.append(f"trace.h5.partial does not open after a kill -9: {e}")
    for p in problems:
        print("FAILED:", p)
    if not problems:
        print("trace.h5 and trace.mat hold trace.csv bit for bit; --trace-every keeps the fault edges; a kill keeps "
              "trace.h5's flushed rows")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
