#!/usr/bin/env bash
# The droplet phase's Monte Carlo reference with deflections below a cone counted
# as none (lbl-equal-time --mc-forward-cone, reference::ForwardCone), against the
# exact tracer and other cones: the table of docs/validation.md. A 32^3 cloud,
# 40 x 30 pixels, albedo 0.999, sun (1, 0, -1); each reference runs the given
# seconds (default 150 for the exact one and 2 degrees, 100 for the others:
# about 10 minutes on 2 cores). Usage: docs/validation/make-cone-study.sh [seconds]
# (from the repository root). LBL_BUILD_DIR picks another build folder than build/release.
set -euo pipefail
cd "$(dirname "$0")/../.."
. docs/study-tools.sh
build_study_tool lbl-equal-time

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for cone in 0 2 0.5 1 4; do
    case $cone in 0 | 2) seconds=${1:-150} ;; *) seconds=${1:-100} ;; esac
    "$build/benchmarks/lbl-equal-time" --size 32 --width 40 --height 30 --reference-seconds "$seconds" \
        --mc-seconds 1 --tolerances 1e-5 --models physical --lattices d3q19 --no-full-size \
        --sigma-s 0.999 --sigma-a 0.001 --sun 1,0,-1 --phase cloud --mc-forward-cone "$cone" \
        --images "$work/cone-$cone" --output "$work/cone-$cone.csv" | grep -E "kept|reference:|lbl physical"
done
for cone in 0 0.5 1 4; do
    echo "cone $cone degrees against 2 degrees:"
    /usr/bin/python3 docs/validation/compare_references.py "$work/cone-$cone" "$work/cone-2"
done
