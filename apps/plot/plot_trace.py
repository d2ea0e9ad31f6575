# SPDX-License-Identifier: Apache-2.0
"""Plots HEHPA traces like the paper's Figs. 4-14.

Usage: python3 plot_trace.py OUT_DIR LABEL=TRACE.csv [LABEL=TRACE.csv ...]
hehpa-emu pipes this script (compiled into the binary) to python3 for `sim --plots`.
Reference and targets are drawn from the first trace; each trace adds its measured curves.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLES = {  # the paper: FTSMC violet dashed, SMC green dotted
    "ftsmc": dict(color="#8e44ad", linestyle="--", linewidth=1.6),
    "smc": dict(color="#27ae60", linestyle=":", linewidth=1.8),
    "none": dict(color="#2c3e50", linestyle="-", linewidth=1.3),
}
REFERENCE = dict(color="black", linestyle="-", linewidth=1.0, alpha=0.8)


def read_trace(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        names = [h.split("[")[0] for h in header]
        columns = {n: [] for n in names}
        for row in reader:
            for n, cell in zip(names, row):
                columns[n].append(float(cell))
    return columns


def has_values(series):
    return any(not math.isnan(v) for v in series)


def style(label, index):
    if label in STYLES:
        return STYLES[label]
    palette = ["#8e44ad", "#27ae60", "#c0392b", "#2980b9"]
    return dict(color=palette[index % len(palette)], linestyle="--", linewidth=1.5)


def time_ms(trace):
    return [t * 1e3 for t in trace["t"]]


def scaled(series, factor):
    return [v * factor for v in series]


def panel(ax, traces, measured, reference, factor, ylabel, title, reference_label):
    first = traces[0][1]
    if reference and reference in first and has_values(first[reference]):
        ax.plot(time_ms(first), scaled(first[reference], factor), label=reference_label, **REFERENCE)
    for i, (label, trace) in enumerate(traces):
        ax.plot(time_ms(trace), scaled(trace[measured], factor), label=label, **style(label, i))
    ax.set_xlabel("t [ms]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def target_panel(ax, traces, measured, target, factor, ylabel, title):
    """Measured against each run's own target (each controller has its own internal targets)."""
    for i, (label, trace) in enumerate(traces):
        st = style(label, i)
        if has_values(trace[target]):
            ax.plot(time_ms(trace), scaled(trace[target], factor), label=label + " target",
                    color=st["color"], linestyle="-", linewidth=0.9, alpha=0.55)
        ax.plot(time_ms(trace), scaled(trace[measured], factor), label=label, **st)
    ax.set_xlabel("t [ms]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)


FIGURES = [
    # file, kind, measured, reference/target, factor, y label, title
    ("acceleration", "ref", "a_P", "a_T", 1.0, "a [m/s$^2$]", "Acceleration tracking"),
    ("velocity", "ref", "v_P", "v_T", 1.0, "v [m/s]", "Velocity tracking"),
    ("position", "ref", "x_P", "x_T", 1e3, "x [mm]", "Displacement tracking"),
    ("disturbance", "ref", "Phi_D", None, 1e-3, "$\\Phi_D$ [kN]", "Composite disturbance"),
    ("brake_pressure", "target", "p_B", "p_BT", 1e-5, "p [bar]", "Brake pressure control"),
    ("spool_position", "target", "x_SV", "chi_SVT", 1e3, "x [mm]", "Servo spool displacement control"),
    ("supply_pressure", "ref", "p_S", None, 1e-5, "p [bar]", "Supply pressure"),
    ("pc_spool_position", "target", "x_PC", "chi_PCT", 1e3, "x [mm]", "Pressure-control spool"),
    ("servo_voltage", "ref", "u_s", None, 1.0, "u [V]", "Servo valve command"),
    ("pc_voltage", "ref", "u_PC", None, 1.0, "u [V]", "Pressure-control valve command"),
]


def draw(ax, figure, traces):
    _, kind, measured, other, factor, ylabel, title = figure
    if kind == "target":
        target_panel(ax, traces, measured, other, factor, ylabel, title)
    else:
        panel(ax, traces, measured, other, factor, ylabel, title, "reference")


def main():
    out_dir = sys.argv[1]
    traces = []
    for arg in sys.argv[2:]:
        label, path = arg.split("=", 1)
        traces.append((label, read_trace(path)))
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for figure in FIGURES:
        if figure[0] == "disturbance" and not any(any(v != 0 for v in t["Phi_D"]) for _, t in traces):
            continue
        fig, ax = plt.subplots(figsize=(7, 3.6))
        draw(ax, figure, traces)
        fig.tight_layout()
        path = os.path.join(out_dir, figure[0] + ".png")
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)

    # Acceleration error, and a zoom on the disturbance where it acts.
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for i, (label, t) in enumerate(traces):
        ax.plot(time_ms(t), [a - r for a, r in zip(t["a_P"], t["a_T"])], label=label, **style(label, i))
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("$a_P - a_T$ [m/s$^2$]")
    ax.set_title("Acceleration tracking error")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    path = os.path.join(out_dir, "acceleration_error.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    written.append(path)

    first = traces[0][1]
    active = [t for t, f in zip(first["t"], first["Phi_D"]) if f != 0]
    if active:
        lo, hi = (active[0] - 0.002) * 1e3, (active[-1] + 0.004) * 1e3
        fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
        panel(axes[0], traces, "a_P", "a_T", 1.0, "a [m/s$^2$]", "Acceleration around the disturbance",
              "reference")
        panel(axes[1], traces, "Phi_D", None, 1e-3, "$\\Phi_D$ [kN]", "Composite disturbance", None)
        for ax in axes:
            ax.set_xlim(lo, hi)
        fig.tight_layout()
        path = os.path.join(out_dir, "disturbance_zoom.png")
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)

    # One page with every panel.
    fig, axes = plt.subplots(5, 2, figsize=(13, 16))
    for ax, figure in zip(axes.flat, FIGURES):
        draw(ax, figure, traces)
    fig.suptitle("HEHPA closed-loop run: " + ", ".join(label for label, _ in traces))
    fig.tight_layout()
    path = os.path.join(out_dir, "overview.png")
    fig.savefig(path, dpi=90)
    plt.close(fig)
    written.append(path)
    print("\n".join(written))


if __name__ == "__main__":
    main()
