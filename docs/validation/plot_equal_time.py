#!/usr/bin/python3
"""Plots lbl-equal-time's CSV: relative MSE against run time, log-log.

Usage: plot_equal_time.py CSV IMAGE_DIR

Writes IMAGE_DIR/validation-equal-time.png: Monte Carlo's error against its
time budget, and lbl's (each model and lighting mode) at each steady-state
tolerance, with the reference image's own noise as a floor; and
IMAGE_DIR/validation-images.png, the reference, lbl physical, Monte Carlo at
lbl's time and lbl seed side by side (from the validation-*.png the study
wrote). Also prints the equal-time table in markdown.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    rows = list(csv.DictReader(open(sys.argv[1])))
    out = sys.argv[2]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    mc = [r for r in rows if r["method"] == "monte_carlo"]
    ax.loglog([float(r["seconds"]) for r in mc], [float(r["rel_mse"]) for r in mc], "o-", color="k",
              label="Monte Carlo (delta tracking, sun NEE)")
    styles = {("seed", "lattice"): ("s--", "tab:red"), ("seed", "single+multiple"): ("s-", "tab:red"),
              ("physical", "lattice"): ("^--", "tab:blue"), ("physical", "single+multiple"): ("^-", "tab:blue")}
    for (model, light), (marker, colour) in styles.items():
        pts = [r for r in rows if r["method"] == "lbl" and r["model"] == model and r["light"] == light]
        if not pts:
            continue
        ax.loglog([float(r["seconds"]) for r in pts], [float(r["rel_mse"]) for r in pts], marker, color=colour,
                  label=f"lbl {model}, {light}")
    ref = [r for r in rows if r["method"] == "reference"]
    if ref:
        ax.axhline(float(ref[0]["rel_mse"]), color="grey", lw=0.8, ls=":", label="reference's own noise")
    ax.set_xlabel("run time [s]")
    ax.set_ylabel("relative MSE against the converged Monte Carlo image")
    ax.set_title("Default cloud, 160 x 120 pixels: error against run time")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    os.makedirs(out, exist_ok=True)
    fig.savefig(os.path.join(out, "validation-equal-time.png"), dpi=110)

    panels = [("reference", "Monte Carlo reference"), ("lbl-physical-single-multiple", "lbl physical"),
              ("monte-carlo-equal-time", "Monte Carlo, same time"), ("lbl-seed-single-multiple", "lbl seed")]
    paths = [os.path.join(out, f"validation-{name}.png") for name, _ in panels]
    if all(os.path.exists(p) for p in paths):
        fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 2.7))
        for ax, p, (_, title) in zip(axes, paths, panels):
            ax.imshow(plt.imread(p))
            ax.set_title(title, fontsize=9)
            ax.axis("off")
        fig.tight_layout()
        fig.savefig(os.path.join(out, "validation-images.png"), dpi=110)

    print("| method | model | light | setting | seconds | relative MSE |")
    print("|---|---|---|---|---:|---:|")
    for r in rows:
        print(f"| {r['method']} | {r['model']} | {r['light']} | {r['setting']} | {r['seconds']} | {r['rel_mse']} |")


if __name__ == "__main__":
    main()
