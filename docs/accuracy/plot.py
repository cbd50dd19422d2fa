#!/usr/bin/python3
"""Plots the CSV files of lbl-accuracy and prints their tables in markdown.

Usage: plot.py CSV_DIR IMAGE_DIR

Writes IMAGE_DIR/accuracy-d1q2.png and accuracy-d3q19.png (error against run
time and against spacing, log-log, every method) and accuracy-lighting.png
(residual, estimated and true error against steps and against time), for the
CSV files present. The observed order between two resolutions is
log2(e(dx) / e(dx/2)).
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LABELS = {
    "lbl_rho0.5": "lbl D1Q2, rho = 0.5",
    "lbl_rho0.8": "lbl D1Q2, rho = 0.8",
    "ftcs": "FTCS, r = 0.4",
    "crank_nicolson": "Crank-Nicolson, dt = 2T dx",
    "lbl_d3q19": "lbl D3Q19 (float), sigma_s 0.9, sigma_a 0.1",
    "ftcs7": "FTCS 7-point, r = 0.15",
}


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def by_method(rows):
    methods = {}
    for r in rows:
        methods.setdefault(r["method"], []).append(r)
    for rs in methods.values():
        rs.sort(key=lambda r: int(r["n"]))
    return methods


def order(coarse, fine):
    return math.log2(float(coarse) / float(fine))


def convergence_table(title, methods):
    print(f"\n### {title}\n")
    print("| method | n | dx | steps | L2 error | max error | seconds | order (L2) | order (max) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, rs in methods.items():
        for i, r in enumerate(rs):
            o2 = om = ""
            if i > 0:
                o2 = f"{order(rs[i - 1]['l2_error'], r['l2_error']):.2f}"
                om = f"{order(rs[i - 1]['max_error'], r['max_error']):.2f}"
            print(f"| {name} | {r['n']} | {float(r['dx']):.4g} | {r['steps']} | {float(r['l2_error']):.3g} | "
                  f"{float(r['max_error']):.3g} | {float(r['seconds']):.3g} | {o2} | {om} |")


def plot_convergence(methods, title, path):
    fig, (ax_time, ax_dx) = plt.subplots(1, 2, figsize=(11, 4.4))
    for name, rs in methods.items():
        label = LABELS.get(name, name)
        err = [float(r["l2_error"]) for r in rs]
        ax_time.loglog([float(r["seconds"]) for r in rs], err, "o-", label=label)
        ax_dx.loglog([float(r["dx"]) for r in rs], err, "o-", label=label)
        for r, e in zip(rs, err):
            ax_time.annotate(r["n"], (float(r["seconds"]), e), fontsize=6, xytext=(3, 3), textcoords="offset points")
    # A slope-2 guide through the finest point of the first method.
    first = next(iter(methods.values()))
    dx0, e0 = float(first[-1]["dx"]), float(first[-1]["l2_error"])
    dxs = [float(r["dx"]) for r in first]
    ax_dx.loglog(dxs, [e0 * (d / dx0) ** 2 for d in dxs], "k:", label="slope 2")
    ax_time.set_xlabel("wall time, s")
    ax_time.set_ylabel("L2 error of the density")
    ax_time.set_title(f"{title}: error against run time")
    ax_dx.set_xlabel("dx")
    ax_dx.set_ylabel("L2 error of the density")
    ax_dx.set_title(f"{title}: error against spacing")
    for ax in (ax_time, ax_dx):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def lighting(rows, path):
    steps = [int(r["steps"]) for r in rows]
    secs = [float(r["seconds"]) for r in rows]
    series = [("residual", "residual (relative L1 change per step)"),
              ("estimated_error", "estimated remaining error"),
              ("l1_error", "true relative L1 error"),
              ("max_error", "true max error / max density")]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    for ax, x, xlabel in ((axes[0], steps, "steps"), (axes[1], secs, "wall time, s")):
        for key, label in series:
            pts = [(xi, float(r[key])) for xi, r in zip(x, rows) if r[key] != "nan" and float(r[key]) > 0]
            ax.semilogy([p[0] for p in pts], [p[1] for p in pts], label=label)
        ax.axhline(1e-5, color="k", ls=":", lw=0.8, label="default tolerance 1e-5")
        ax.set_xlabel(xlabel)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_title("Default cloud, CPU: convergence against steps")
    axes[1].set_title("against time")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

    # The rows of the table: every decade of the residual, first crossing.
    print("\n### lighting\n")
    print("| steps | seconds | residual | estimated error | true L1 error | true max error | estimate / true |")
    print("|---|---|---|---|---|---|---|")
    next_decade = 1e-1
    for r in rows:
        res = float(r["residual"])
        if res <= next_decade or r is rows[-1]:
            est, l1 = float(r["estimated_error"]), float(r["l1_error"])
            ratio = f"{est / l1:.2f}" if not math.isnan(est) and l1 > 0 else ""
            print(f"| {r['steps']} | {float(r['seconds']):.2f} | {res:.3g} | {est:.3g} | {l1:.3g} | "
                  f"{float(r['max_error']):.3g} | {ratio} |")
            while next_decade >= res:
                next_decade /= 10


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot.py CSV_DIR IMAGE_DIR")
    src, out = sys.argv[1], sys.argv[2]
    if not os.path.isdir(out):
        sys.exit(f"plot.py: {out} is not a directory")
    found = False
    for name, title in (("d1q2", "D1Q2, 1-D"), ("d3q19", "D3Q19, 3-D")):
        path = os.path.join(src, f"{name}.csv")
        if os.path.exists(path):
            found = True
            methods = by_method(read(path))
            plot_convergence(methods, title, os.path.join(out, f"accuracy-{name}.png"))
            convergence_table(title, methods)
    path = os.path.join(src, "lighting.csv")
    if os.path.exists(path):
        found = True
        lighting(read(path), os.path.join(out, "accuracy-lighting.png"))
    if not found:
        sys.exit(f"plot.py: no d1q2.csv, d3q19.csv or lighting.csv in {src}")


if __name__ == "__main__":
    main()
