"""The real-cloud matrix of docs/validation.md from make-cloud-matrix.sh's CSV: per scene, lbl's
relative MSE (lattice-only, single + multiple; the earlier renderer's beside it), its time, Monte
Carlo's at the same time, and the reference's own noise; a star marks an error that is not at
least five times that noise. With a full-size measurement, lbl's time at that image size
and Monte Carlo's error there in the same time, from its own standard errors."""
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


full = any(k[0] == "monte_carlo_full_size_noise" for s in scenes.values() for k in s)
earlier = any(k[1] == "physical-d3q19-none-isotropic" for s in scenes.values() for k in s)
head = ["albedo", "phase", "sun", "lbl lattice-only", "lbl single + multiple"]
if earlier:
    head.append("lbl s. + m., earlier renderer")
head += ["lbl time (s)", "Monte Carlo at equal time"]
if full:
    head += ["full size", "lbl time there (s)", "Monte Carlo there at equal time (its own noise)"]
head.append("reference noise")
print("| " + " | ".join(head) + " |")
print("|---|---|---|" + "---:|" * (len(head) - 3))
for (albedo, phase, sun), s in sorted(scenes.items(), key=lambda kv: (float(kv[0][0]), list(names).index(kv[0][1]), kv[0][2] != "on")):
    ref = s.get(("reference", "physical", "all"))
    noise = float(ref["rel_mse"]) if ref else 0.0
    run = s.get(("lbl", "physical-d3q19", "single+multiple"))
    seconds = run["seconds"] if run else "-"
    cells = [albedo, names[phase], sun, cell(s, "lbl", "physical-d3q19", "lattice", noise),
             cell(s, "lbl", "physical-d3q19", "single+multiple", noise)]
    if earlier:
        cells.append(cell(s, "lbl", "physical-d3q19-none-isotropic", "single+multiple", noise))
    cells += [seconds, cell(s, "monte_carlo_equal_time", "physical-d3q19", "single+multiple", noise)]
    if full:
        big = s.get(("lbl_full_size", "physical", "single+multiple"))
        mc = s.get(("monte_carlo_full_size_noise", "physical", "all"))
        cells += [big["setting"] if big else "-", big["seconds"] if big else "-",
                  f"{float(mc['rel_mse']):.3g}" if mc else "-"]
    cells.append(f"{noise:.2g}")
    print("| " + " | ".join(cells) + " |")
