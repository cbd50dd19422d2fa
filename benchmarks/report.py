#!/usr/bin/env python3
"""Turns lbl-bench JSON output into the tables of docs/performance.md.

    lbl-bench --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
              --benchmark_format=json > bench.json
    benchmarks/report.py bench.json [more.json ...] [--update docs/performance.md]

Later files replace the rows of earlier ones (e.g. a full run, then the target
rows again with more repetitions). Without --update the markdown is printed. With it, the text between the
markers '<!-- lbl-bench:begin -->' and '<!-- lbl-bench:end -->' is replaced.
Rates are medians over the repetitions when there are several. The ratios
to the ceilings are measured inside each benchmark: every kernel step is
followed by a stream-only step and a copy of the same bytes, timed apart.
"""
import argparse
import json
import re
import sys

BEGIN, END = "<!-- lbl-bench:begin -->", "<!-- lbl-bench:end -->"
LAYOUTS = ("SoA", "AoS", "AoSoA", "SoA-AA", "AoS-AA", "AoSoA-AA", "SoA-AA-half")  # -AA: in place; -half: FP16
SEED_STEPS = 6600  # steps to steady state of the seed's 128^3 run: L^2 / (pi^2 D), L = 128, D = 0.25


def load(path):
    with open(path) as f:
        data = json.load(f)
    rows = {}
    aggregated = any(b.get("run_type") == "aggregate" for b in data["benchmarks"])
    for b in data["benchmarks"]:
        if aggregated and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"])
        m = re.match(r"(.*)/n:(\d+)/threads:(\d+)", name)
        if name.startswith("collide_only/"):
            rows[(name.split("/real_time")[0], 0, 1)] = {"MLUPS": b["MLUPS"]}
            continue
        if not m:
            continue
        kind, n, threads = m.group(1), int(m.group(2)), int(m.group(3))
        rows[(kind, n, threads)] = {
            "ms": b["real_time"] if b.get("time_unit") == "ms" else b["real_time"] * 1e-6,
            "MLUPS": b["MLUPS"],
            "GBs": b["GB/s"],
            "vs_stream": b.get("vs_stream_only"),
            "vs_copy": b.get("vs_copy"),
        }
    return data.get("context", {}), rows


def table(context, rows):
    out = []
    sizes = sorted({k[1] for k in rows if k[1] > 0})
    threads = sorted({k[2] for k in rows})
    out.append(f"Machine: {context.get('cpu_model') or '?'}, {context.get('num_cpus', '?')} CPUs at "
               f"{context.get('mhz_per_cpu', '?')} MHz (as reported by Google Benchmark), run on "
               f"{context.get('date', '?')}; CPU kernels on {context.get('lbl_isa', '?')}. "
               f"float populations, D3Q19, open lattice with a density field; bytes per site update: "
               f"156 for collisions (19 read, 19 written, density), 148 for the physical ones (they leave "
               f"the rest direction out: 18 and 18), 152 for the stream-only kernel; half the population "
               f"bytes in half storage.")
    out.append("")
    out.append("| kernel | layout | code | n^3 | threads | ms/step | MLUPS | GB/s | / stream-only beside | / copy beside |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    for n in sizes:
        for t in threads:
            copy = rows.get(("stream_copy", n, t))
            if copy:
                out.append(f"| STREAM-style copy (memcpy) | | | {n} | {t} | {copy['ms']:.2f} | {copy['MLUPS']:.1f} | "
                           f"{copy['GBs']:.2f} | | 1.00 |")
            loop = rows.get(("stream_copy_loop", n, t))
            if loop and copy:
                out.append(f"| STREAM-style copy (SIMD loop) | | | {n} | {t} | {loop['ms']:.2f} | "
                           f"{loop['MLUPS']:.1f} | {loop['GBs']:.2f} | | {loop['GBs'] / copy['GBs']:.2f} |")
            for layout in LAYOUTS:
                for kernel in ("stream_only", "isotropic", "hg", "physical_isotropic", "physical_hg"):
                    for code in ("simd", "scalar"):
                        key = (f"stream_only/{layout}/{code}" if kernel == "stream_only"
                               else f"step/{layout}/{kernel}/{code}", n, t)
                        r = rows.get(key)
                        if not r:
                            continue
                        vs_stream = f"{r['vs_stream']:.2f}" if kernel != "stream_only" else ""
                        vs_copy = f"{r['vs_copy']:.2f}"
                        label = {"stream_only": "stream-only", "isotropic": "isotropic", "hg": "HG",
                                 "physical_isotropic": "physical isotropic", "physical_hg": "physical HG"}[kernel]
                        out.append(f"| {label} | {layout} | {code} | {n} | {t} | {r['ms']:.2f} | {r['MLUPS']:.1f} | "
                                   f"{r['GBs']:.2f} | {vs_stream} | {vs_copy} |")
    return out


def targets(rows):
    out = []
    n = max(k[1] for k in rows)
    compute = {k[0].split("/", 1)[1]: v["MLUPS"] for k, v in rows.items() if k[0].startswith("collide_only/")}
    t_all = max(k[2] for k in rows)

    def get(kind, threads=t_all):
        return rows.get((kind, n, threads))

    float_layouts = [l for l in LAYOUTS if not l.endswith("-half")]
    best = max(float_layouts, key=lambda l: get(f"step/{l}/isotropic/simd")["GBs"]
               if get(f"step/{l}/isotropic/simd") else 0)
    iso = get(f"step/{best}/isotropic/simd")
    iso1 = get(f"step/{best}/isotropic/simd", 1)
    best_hg = max(float_layouts, key=lambda l: get(f"step/{l}/hg/simd")["GBs"]
                  if get(f"step/{l}/hg/simd") else 0)
    hg = get(f"step/{best_hg}/hg/simd")
    out.append(f"| target ({n}^3, {t_all} threads unless stated) | measured | goal |")
    out.append("|---|---|---|")
    out.append(f"| isotropic, best layout ({best}), SIMD / stream-only | {iso['vs_stream']:.2f} | >= 0.85 |")
    out.append(f"| isotropic, best layout ({best}), SIMD / STREAM copy | {iso['vs_copy']:.2f} | >= 0.60 |")
    out.append(f"| HG, best layout ({best_hg}), SIMD / stream-only | {hg['vs_stream']:.2f} | >= 0.70 |")
    for layout in LAYOUTS:
        for t in sorted({k[2] for k in rows}):
            s, c = get(f"step/{layout}/hg/simd", t), get(f"step/{layout}/hg/scalar", t)
            if s and c:
                out.append(f"| HG SIMD / scalar, {layout}, {t} thread(s) | {s['MLUPS'] / c['MLUPS']:.2f} | >= 3 |")
    stream = get("stream_only/SoA-AA/simd")
    loop = get("stream_copy_loop")
    if stream:
        out.append(f"| stream-only SoA-AA / memcpy copy beside | {stream['vs_copy']:.2f} | >= 0.80 |")
        if loop:
            out.append(f"| stream-only SoA-AA / SIMD-loop copy (separate rows) | {stream['GBs'] / loop['GBs']:.2f} | "
                       f">= 0.80 |")
    patterns = [k for k in rows
                if k[0].startswith("stream_only/") and "-half" not in k[0] and k[1] == n and k[2] == t_all]
    if patterns:
        top = max(patterns, key=lambda k: rows[k]["vs_copy"])
        out.append(f"| best stream-only ({top[0].split('/')[1]}) / memcpy copy beside | {rows[top]['vs_copy']:.2f} | "
                   f">= 0.80 |")
    for kernel in ("isotropic", "hg", "physical_isotropic", "physical_hg"):
        wide, avx2 = compute.get(f"{kernel}/avx512"), compute.get(f"{kernel}/avx2")
        if wide and avx2:
            out.append(f"| {kernel} collide-only, AVX-512 / AVX2 | {wide / avx2:.2f} | >= 1.3 |")
    for kernel in ("isotropic", "physical_isotropic", "physical_hg"):
        full, half = get(f"step/SoA-AA/{kernel}/simd"), get(f"step/SoA-AA-half/{kernel}/simd")
        if full and half:
            out.append(f"| {kernel} SoA-AA step, float / half storage time | {full['ms'] / half['ms']:.2f} | >= 1.6 |")
    if iso1 and t_all > 1:
        out.append(f"| isotropic {best} SIMD, {t_all} threads / 1 thread | {iso['MLUPS'] / iso1['MLUPS']:.2f} | >= 1.7 |")
    if compute:
        out.append("")
        out.append("Compute ceiling, the site update alone on values in registers (MLUPS per thread): " +
                   ", ".join(f"{k} {v:.0f}" for k, v in sorted(compute.items())) + ".")
    step = iso["ms"]
    out.append("")
    out.append(f"One {n}^3 isotropic step with a density field ({best}, SIMD, {t_all} threads): {step:.1f} ms. "
               f"The seed's {n}^3 lighting run to steady state, about {SEED_STEPS} steps (L^2 / (pi^2 D) for "
               f"L = 128, D = 0.25), projects to {SEED_STEPS * step / 1000:.0f} s, against the seed's 30 minutes "
               f"on one CPU and 58 seconds on a 2006 GPU.")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("json", nargs="+")
    ap.add_argument("--update", metavar="MARKDOWN")
    args = ap.parse_args()
    context, rows = {}, {}
    for path in args.json:
        more_context, more_rows = load(path)
        if not more_rows:
            sys.exit(f"{path}: no lbl-bench results")
        context = more_context or context
        rows.update(more_rows)
    text = "\n".join(targets(rows) + [""] + table(context, rows))
    if not args.update:
        print(text)
        return
    with open(args.update) as f:
        doc = f.read()
    if BEGIN not in doc or END not in doc:
        sys.exit(f"{args.update}: markers {BEGIN} and {END} not found")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    with open(args.update, "w") as f:
        f.write(head + BEGIN + "\n" + text + "\n" + END + tail)


if __name__ == "__main__":
    main()
