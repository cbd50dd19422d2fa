"""The real-cloud matrix of docs/validation.md from make-cloud-matrix.sh's CSV: per scene, lbl's
relative MSE (lattice-only, single + multiple; the earlier renderer's beside it), its time, Monte
Carlo's at the same time, and the reference's own noise; a star marks an error that is not at
least five times that noise."""
import csv
import sys
from collections import defaultdict

rows = list(csv.DictReader(open(sys.argv[1])))
scenes = defaultdict(dict)
for r in rows:
    key = (r["albedo"], r["phase"], r["sun"])
    scenes[key][(r["method"], r["model"], r["light"])] = r
names = {"iso": "isotropic", "hg0.5": "HG 0.5", "hg0.85": "HG 0.85", "cloud": "cloud (20 um)"}


def cell(s, method, model, light, noise):
    r = s.get((method, model, light))
    if not r:
        return "-"
    e = float(r["rel_mse"])
    return f"{e:.3g}" + ("*" if e < 5 * noise else "")


print("| albedo | phase | sun | lbl lattice-only | lbl single + multiple | lbl s. + m., earlier renderer "
      "| lbl time (s) | Monte Carlo at equal time | reference noise |")
print("|---|---|---|---:|---:|---:|---:|---:|---:|")
for (albedo, phase, sun), s in sorted(scenes.items(), key=lambda kv: (float(kv[0][0]), list(names).index(kv[0][1]), kv[0][2] != "on")):
    ref = s.get(("reference", "physical", "all"))
    noise = float(ref["rel_mse"]) if ref else 0.0
    run = s.get(("lbl", "physical-d3q19", "single+multiple"))
    seconds = run["seconds"] if run else "-"
    print(f"| {albedo} | {names[phase]} | {sun} | {cell(s, 'lbl', 'physical-d3q19', 'lattice', noise)} "
          f"| {cell(s, 'lbl', 'physical-d3q19', 'single+multiple', noise)} "
          f"| {cell(s, 'lbl', 'physical-d3q19-none-isotropic', 'single+multiple', noise)} | {seconds} "
          f"| {cell(s, 'monte_carlo_equal_time', 'physical-d3q19', 'single+multiple', noise)} | {noise:.2g} |")
