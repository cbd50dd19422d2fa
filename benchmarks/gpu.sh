#!/usr/bin/env bash
# The GL compute path on a machine with an NVIDIA GPU, through EGL's device
# platform: builds lbl-bench, runs the generated step at 128^3 and 256^3
# (isotropic and HG) and prints MLUPS and the fraction of the card's memory
# bandwidth.
#
#   benchmarks/gpu.sh [--peak-gbs N]
#
# Without --peak-gbs the peak is looked up from the card's name (nvidia-smi).
set -euo pipefail
cd "$(dirname "$0")/.."

peak=""
while [ $# -gt 0 ]; do
    case "$1" in
        --peak-gbs) peak="$2"; shift 2 ;;
        *) echo "gpu.sh: unknown argument $1 (expected --peak-gbs N)" >&2; exit 2 ;;
    esac
done

name=$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1 || true)
if [ -z "$peak" ]; then
    case "$name" in
        *H200*) peak=4800 ;;
        *H100*SXM*|*H100*HBM3*) peak=3350 ;;
        *H100*NVL*) peak=3900 ;;
        *H100*) peak=2000 ;;
        *A100*80GB*) peak=2039 ;;
        *A100*) peak=1555 ;;
        *L40S*|*L40*) peak=864 ;;
        *) echo "gpu.sh: unknown card '${name:-none}': give its peak with --peak-gbs N" >&2; exit 2 ;;
    esac
fi

scripts/install-deps
cmake --preset release >/dev/null
cmake --build --preset release --target lbl-bench >/dev/null
out=$(mktemp)
build/release/benchmarks/lbl-bench --gl=egl --gl-sizes=128,256 --benchmark_filter='gl_step/SoA' \
    --benchmark_min_time=1 --benchmark_format=json >"$out"
python3 - "$out" "$peak" "$name" <<'PY'
import json, sys
data = json.load(open(sys.argv[1])); peak = float(sys.argv[2])
print(f"card: {sys.argv[3] or '?'}, peak {peak:.0f} GB/s")
print("| kernel | n^3 | ms/step | MLUPS | GB/s | of peak | device |")
print("|---|---|---|---|---|---|---|")
for b in data["benchmarks"]:
    if "error_message" in b:
        print(f"| {b['name']} | error: {b['error_message']} |"); continue
    print(f"| {b['name'].split('/n:')[0]} | {b['name'].split('/n:')[1].split('/')[0]} | {b['real_time']:.2f} | "
          f"{b['MLUPS']:.0f} | {b['GB/s']:.0f} | {b['GB/s'] / peak:.2f} | {b.get('label', '')} |")
PY
