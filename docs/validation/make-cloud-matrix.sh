#!/usr/bin/env bash
# Regenerates the real-cloud matrix of docs/validation.md: for albedo
# {0.9, 0.999, 0.99999} x phase {isotropic, HG 0.5, HG 0.85, cloud} x sun {on a
# lattice direction (1, 0, -1), between directions (2, 1, -3)}, lbl's physical
# model (D3Q19, delta-M, directional in-scattering; also without both, the
# earlier renderer) against a long Monte Carlo reference, and Monte Carlo given
# lbl's time. Writes docs/validation/cloud-matrix-<size>.csv (every run) and
# prints the table (docs/validation/cloud_matrix.py).
# Usage: docs/validation/make-cloud-matrix.sh [size [width height [reference seconds]]]
#   default 64 80 60 120: about an hour on 2 cores; the issue's 128^3 at 160 x 120 needs
#   references of several minutes per scene to keep their noise below a fifth of lbl's errors.
# (from the repository root). LBL_BUILD_DIR picks another build folder than build/release.
set -euo pipefail
cd "$(dirname "$0")/../.."
. docs/study-tools.sh
build_study_tool lbl-equal-time

size=${1:-64}
width=${2:-80}
height=${3:-60}
reference=${4:-120}
out=docs/validation/cloud-matrix-$size.csv
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "albedo,phase,sun,method,model,light,setting,seconds,rel_mse" > "$work/all.csv"
for albedo in 0.9 0.999 0.99999; do
    absorption=$(/usr/bin/python3 -c "print(f'{1 - $albedo:.6g}')")
    for phase in iso hg0.5 hg0.85 cloud; do
        case $phase in
            iso) flags=(--g 0) ;;
            hg0.5) flags=(--g 0.5) ;;
            hg0.85) flags=(--g 0.85) ;;
            cloud) flags=(--phase cloud) ;;
        esac
        for sun in on between; do
            if [ $sun = on ]; then s=1,0,-1; else s=2,1,-3; fi
            echo "== albedo $albedo, $phase, sun $sun" >&2
            "$build/benchmarks/lbl-equal-time" --size "$size" --width "$width" --height "$height" \
                --reference-seconds "$reference" --mc-seconds 1 --tolerances 1e-5 --models physical \
                --lattices d3q19 --truncations delta-m,none --in-scattering directional,isotropic \
                --no-full-size --sigma-s "$albedo" --sigma-a "$absorption" --sun "$s" "${flags[@]}" \
                --output "$work/run.csv" >&2
            tail -n +2 "$work/run.csv" | sed "s/^/$albedo,$phase,$sun,/" >> "$work/all.csv"
        done
    done
done
cp "$work/all.csv" "$out"
/usr/bin/python3 docs/validation/cloud_matrix.py "$out"
