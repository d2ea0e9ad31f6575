# SPDX-License-Identifier: Apache-2.0
"""Plots of a HEHPA fault campaign's report.

Usage: python3 plot_campaign.py OUT_DIR RESULTS.jsonl CAMPAIGN.json [LABEL TRACE.csv ...]
hehpa-emu pipes this script (compiled into the binary) to python3 for `campaign` and `merge`.
CAMPAIGN.json's "axes" say which axes are numbers (in SI, with their unit) and which are categories.
Writes verdicts.png: each run's verdict over the first two number axes (one number axis: over it
and the acceleration error; none: over the run index), one panel per value of the category axes
(the controller, the profile); and worst-runs.png: the worst runs' traces, each labelled.
"""
import csv
import itertools
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLORS = {"pass": "#27ae60", "fail": "#c0392b", "crashed": "#000000", "killed": "#8e44ad",
          "timeout": "#e67e22", "invalid": "#7f8c8d", "controller_crashed": "#2c3e50",
          "controller_timeout": "#d35400"}
MARKERS = {"pass": "o", "fail": "X"}
MAX_PANELS = 8

# How a value in SI is shown: pressures in bar, short times in ms (as the specs write them).
DISPLAY = {"Pa": ("bar", 1e-5), "Pa/s": ("bar/s", 1e-5)}


def number(value):
    """An axis value as a number: results since 0.2 hold numbers; older ones text such as "500 N"."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value)
    try:
        return float(str(value).split()[0])
    except (ValueError, IndexError):
        return None


def display(unit, values):
    """(label unit, factor) for an axis in SI `unit` holding `values`."""
    if unit in DISPLAY:
        return DISPLAY[unit]
    if unit == "s" and values and max(abs(v) for v in values) < 1:
        return "ms", 1e3
    return unit, 1.0


def axis_label(path, unit):
    return path if unit in ("", "-", None) else f"{path} [{unit}]"


def read_trace(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        names = [h.split("[")[0] for h in next(reader)]
        columns = {n: [] for n in names}
        for row in reader:
            for n, cell in zip(names, row):
                columns[n].append(float(cell))
    return columns


def describe_axes(info, lines):
    """The axes as campaign.json describes them, or (older files) as the values look."""
    axes = info.get("axes")
    if axes is not None:
        return axes
    paths = list(lines[0].get("values", {}).keys()) if lines else []
    described = []
    for p in paths:
        numeric = all(number(line.get("values", {}).get(p)) is not None for line in lines)
        described.append({"path": p, "kind": "number" if numeric else "category", "unit": ""})
    return described


def text_of(line, path):
    for key in ("values_text", "values"):
        if path in line.get(key, {}):
            return str(line[key][path])
    return "-"


def main():
    out_dir, results_path, campaign_path = sys.argv[1:4]
    rest = sys.argv[4:]
    traces = list(zip(rest[0::2], rest[1::2]))
    os.makedirs(out_dir, exist_ok=True)
    with open(results_path) as f:
        lines = [json.loads(line) for line in f if line.endswith("\n")]
    try:
        with open(campaign_path) as f:
            info = json.load(f)
    except OSError:
        info = {}
    axes = describe_axes(info, lines)
    numbers = [a for a in axes if a.get("kind") == "number"][:2]
    categories = [a for a in axes if a.get("kind") == "category"]

    # One panel per combination of the category axes' values, in the order the spec lists them.
    orders = []
    for a in categories:
        order = list(a.get("values_text", []))
        for line in lines:
            v = text_of(line, a["path"])
            if v not in order:
                order.append(v)
        orders.append(order)
    panels = [tuple(c) for c in itertools.product(*orders)] if categories else [()]
    panels = [p for p in panels
              if any(all(text_of(l, a["path"]) == v for a, v in zip(categories, p)) for l in lines)]
    shown = panels[:MAX_PANELS]

    def coordinate(line, axis):
        return number(line.get("values", {}).get(axis["path"]))

    x_axis = numbers[0] if numbers else None
    y_axis = numbers[1] if len(numbers) > 1 else None
    x_values = [v for l in lines if x_axis and (v := coordinate(l, x_axis)) is not None]
    y_values = [v for l in lines if y_axis and (v := coordinate(l, y_axis)) is not None]
    x_unit, x_scale = display(x_axis.get("unit", ""), x_values) if x_axis else ("", 1.0)
    y_unit, y_scale = display(y_axis.get("unit", ""), y_values) if y_axis else ("", 1.0)

    columns = min(len(shown), 2 if len(shown) <= 4 else 3)
    rows = math.ceil(len(shown) / columns)
    fig, grid = plt.subplots(rows, columns, figsize=(6.2 * columns, 4.6 * rows), sharex=True, sharey=True,
                             squeeze=False)
    legend = {}  # verdict -> a handle: one legend for every panel, below them, hiding no run
    for index, panel in enumerate(shown):
        ax = grid[index // columns][index % columns]
        members = [l for l in lines if all(text_of(l, a["path"]) == v for a, v in zip(categories, panel))]
        for verdict, color in COLORS.items():
            xs, ys = [], []
            for line in members:
                if line.get("verdict") != verdict:
                    continue
                x = coordinate(line, x_axis) * x_scale if x_axis else line["run"]
                if y_axis:
                    y = coordinate(line, y_axis)
                    y = y * y_scale if y is not None else None
                else:
                    y = line.get("figures", {}).get("a_error_max")
                if x is not None and y is not None:
                    xs.append(x)
                    ys.append(y)
            if xs:
                legend[verdict] = ax.scatter(xs, ys, c=color, marker=MARKERS.get(verdict, "s"), s=42, alpha=0.85,
                                             edgecolors="none")
        title = ", ".join(f"{a['path']}={v}" for a, v in zip(categories, panel)) or "every run"
        passed = sum(1 for l in members if l.get("verdict") == "pass")
        ax.set_title(f"{title}: {passed} of {len(members)} passed", fontsize=10)
        ax.grid(True, alpha=0.3)
        if index // columns == rows - 1 or index + columns >= len(shown):
            ax.set_xlabel(axis_label(x_axis["path"], x_unit) if x_axis else "run")
        if index % columns == 0:
            ax.set_ylabel(axis_label(y_axis["path"], y_unit) if y_axis
                          else "max |a_P - a_T| after settling [m/s^2]")
    for index in range(len(shown), rows * columns):
        grid[index // columns][index % columns].set_visible(False)
    suptitle = "verdict of each run"
    if len(panels) > len(shown):
        suptitle += f" (the first {len(shown)} of {len(panels)} panels)"
    fig.suptitle(suptitle)
    counts = {v: sum(1 for l in lines if l.get("verdict") == v) for v in legend}
    fig.legend([legend[v] for v in legend], [f"{v} ({counts[v]})" for v in legend], loc="lower center",
               ncol=len(legend), fontsize=9, frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(os.path.join(out_dir, "verdicts.png"), dpi=100)
    plt.close(fig)

    if traces:
        fig, (acc, brake) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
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
        acc.legend(loc="best", fontsize=7)
        acc.set_title("worst runs")
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, "worst-runs.png"), dpi=100)
        plt.close(fig)


if __name__ == "__main__":
    main()
