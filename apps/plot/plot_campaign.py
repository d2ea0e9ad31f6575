# SPDX-License-Identifier: Apache-2.0
"""Plots of a HEHPA fault campaign's report.

Usage: python3 plot_campaign.py OUT_DIR RESULTS.jsonl X_AXIS Y_AXIS [LABEL=TRACE.csv ...]
hehpa-emu pipes this script (compiled into the binary) to python3 for `campaign` and `merge`.
X_AXIS/Y_AXIS name campaign axes with numeric values ("" when there is none: the run index is used).
Writes verdicts.png (each run's verdict over the plane) and worst-runs.png (the worst runs' traces).
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLORS = {"pass": "#27ae60", "fail": "#c0392b", "crashed": "#000000", "timeout": "#e67e22", "invalid": "#7f8c8d"}


def number(text):
    try:
        return float(str(text).split()[0])
    except (ValueError, IndexError):
        return None


def read_trace(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        names = [h.split("[")[0] for h in next(reader)]
        columns = {n: [] for n in names}
        for row in reader:
            for n, cell in zip(names, row):
                columns[n].append(float(cell))
    return columns


def main():
    out_dir, results_path, x_axis, y_axis = sys.argv[1:5]
    traces = [a.split("=", 1) for a in sys.argv[5:]]
    os.makedirs(out_dir, exist_ok=True)
    with open(results_path) as f:
        lines = [json.loads(line) for line in f if line.endswith("\n")]

    fig, ax = plt.subplots(figsize=(7, 5))
    for verdict, color in COLORS.items():
        xs, ys = [], []
        for line in lines:
            if line.get("verdict") != verdict:
                continue
            values = line.get("values", {})
            x = number(values.get(x_axis)) if x_axis else line["run"]
            y = number(values.get(y_axis)) if y_axis else line.get("figures", {}).get("a_error_max")
            if x is not None and y is not None:
                xs.append(x)
                ys.append(y)
        if xs:
            ax.scatter(xs, ys, c=color, label=f"{verdict} ({len(xs)})", s=28, alpha=0.8, edgecolors="none")
    ax.set_xlabel(x_axis or "run")
    ax.set_ylabel(y_axis or "max |a_P - a_T| after settling [m/s^2]")
    ax.set_title("verdict of each run")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "verdicts.png"), dpi=110)
    plt.close(fig)

    if traces:
        fig, (acc, brake) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
        for i, (label, path) in enumerate(traces):
            c = read_trace(path)
            if i == 0:
                acc.plot(c["t"], c["a_T"], color="black", linewidth=1.0, label="a_T (reference)")
            acc.plot(c["t"], c["a_P"], linewidth=1.2, label=label)
            brake.plot(c["t"], [p / 1e5 for p in c["p_B"]], linewidth=1.2, label=label)
        acc.set_ylabel("a_P [m/s^2]")
        brake.set_ylabel("p_B [bar]")
        brake.set_xlabel("t [s]")
        for a in (acc, brake):
            a.grid(True, alpha=0.3)
            a.legend(loc="best", fontsize=8)
        acc.set_title("worst runs")
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, "worst-runs.png"), dpi=110)
        plt.close(fig)


if __name__ == "__main__":
    main()
