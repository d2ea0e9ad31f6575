#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""trace.h5 as h5py and pandas read it, against trace.csv of the same run.

Usage: trace_formats.py HEHPA_EMU SOURCE_DIR

- the same run with --trace-format csv and hdf5: every column, its unit and every value bit for bit;
  the summary attribute is summary.json; pandas reads both into equal frames;
- --trace-every 10: every 10th step and each step where a fault starts or ends, values as the CSV's;
- kill -9 during a real-time run: trace.h5.partial opens and holds every row flushed (at least the
  first second's), each equal to the undisturbed run's.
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


def csv_frame(path):
    frame = pandas.read_csv(path, float_precision="round_trip").astype("float64")  # HDF5 keeps doubles
    units = {c.split("[")[0]: c.split("[")[1].rstrip("]") for c in frame.columns}
    frame.columns = [c.split("[")[0] for c in frame.columns]
    return frame, units


def h5_frame(path, swmr=False):
    # A file whose writer was killed in single-writer/multiple-reader mode opens as a SWMR reader.
    with h5py.File(path, "r", swmr=swmr) as f:
        columns = json.loads(f.attrs["columns"])
        frame = pandas.DataFrame({c: f[c][:] for c in columns})
        units = {c: f[c].attrs["unit"] for c in columns}
        summary = json.loads(f.attrs["summary"]) if "summary" in f.attrs else None
        metadata = json.loads(f.attrs["metadata"])
    return frame, units, summary, metadata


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

        # kill -9 in the middle of a real-time run.
        full_dir, killed_dir = os.path.join(work, "full"), os.path.join(work, "killed")
        run(emu, "sim", "--duration", "4", "--out", full_dir)
        full, _ = csv_frame(os.path.join(full_dir, "trace.csv"))
        process = subprocess.Popen([emu, "sim", "--mode", "realtime", "--on-overrun", "warn", "--duration", "4",
                                    "--trace-format", "hdf5", "--out", killed_dir],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(2.5)
        process.send_signal(signal.SIGKILL)
        process.wait()
        partial = os.path.join(killed_dir, "trace.h5.partial")
        if os.path.exists(os.path.join(killed_dir, "trace.h5")):
            problems.append("a killed run's trace was renamed into place")
        try:
            kept, _, kept_summary, _ = h5_frame(partial, swmr=True)
            print(f"kill -9 after 2.5 s of a 4 s run: {len(kept)} rows kept in trace.h5.partial")
            if len(kept) < 10000:
                problems.append(f"a kill after 2.5 s kept {len(kept)} rows, fewer than the first second's 10000")
            if kept_summary is not None:
                problems.append("a killed run's trace has a summary")
            if not kept.equals(full.iloc[:len(kept)]):
                problems.append("the rows a kill kept differ from the run's")
        except OSError as e:
            problems.append(f"trace.h5.partial does not open after a kill -9: {e}")
    for p in problems:
        print("FAILED:", p)
    if not problems:
        print("trace.h5 holds trace.csv bit for bit; --trace-every keeps the fault edges; a kill keeps the flushed rows")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
