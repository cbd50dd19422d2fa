#!/usr/bin/env bash
# Regenerates the real-cloud matrix of docs/validation.md: for albedo
# {0.9, 0.999, 0.99999} x phase {isotropic, HG 0.5, HG 0.85, cloud} x sun {on a
# lattice direction (1, 0, -1), between directions (2, 1, -3)}, lbl's physical
# model (D3Q19, delta-M, directional in-scattering; also without both, the
# earlier renderer) against a long Monte Carlo reference, and Monte Carlo given
# lbl's time. Writes docs/validation/cloud-matrix-<size>.csv (every run) and
# prints the table (docs/validation/cloud_matrix.py).
# Usage: docs/validation/make-cloud-matrix.sh [size [width height [reference seconds [runs [full width full height]]]]]
#   default 64 80 60 120 all: about an hour on 2 cores. runs: all (lbl with and without delta-M
#   and the directional in-scattering) or main (with both). With a full size, Monte Carlo is also
#   given lbl's time at that image size and judged by its own standard errors (it is unbiased), so
#   the judged image can be small enough for references whose noise is below a fifth of lbl's
#   errors: the 128^3 matrix is `128 40 30 90 main 160 120`, about an hour.
# The droplet phase's Monte Carlo counts deflections below 2 degrees as none
# (lbl-equal-time --mc-forward-cone; docs/validation.md measures what that changes).
# (from the repository root). LBL_BUILD_DIR picks another build folder than build/release.
set -euo pipefail
cd "$(dirname "$0")/../.."
. docs/study-tools.sh
build_study_tool lbl-equal-time

size=${1:-64}
width=${2:-80}
height=${3:-60}
reference=${4:-120}
runs=${5:-all}
full_width=${6:-}
full_height=${7:-}
case $runs in
    all) variants=(--truncations delta-m,none --in-scattering directional,isotropic) ;;
    main) variants=(--truncations delta-m --in-scattering directional) ;;
    *) echo "make-cloud-matrix.sh: runs $runs: expected all or main" >&2; exit 2 ;;
esac
if [ -n "$full_width" ]; then
    full=(--full-width "$full_width" --full-height "${full_height:?give the full height too}")
else
    full=(--no-full-size)
fi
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
            cloud) flags=(--phase cloud --mc-forward-cone 2) ;;
        esac
        for sun in on between; do
            if [ $sun = on ]; then s=1,0,-1; else s=2,1,-3; fi
            echo "== albedo $albedo, $phase, sun $sun" >&2
            "$build/benchmarks/lbl-equal-time" --size "$size" --width "$width" --height "$height" \
                --reference-seconds "$reference" --mc-seconds 1 --tolerances 1e-5 --models physical \
                --lattices d3q19 "${variants[@]}" "${full[@]}" --sigma-s "$albedo" --sigma-a "$absorption" --sun "$s" "${flags[@]}" \
                --output "$work/run.csv" >&2
            tail -n +2 "$work/run.csv" | sed "s/^/$albedo,$phase,$sun,/" >> "$work/all.csv"
        done
    done
done
cp "$work/all.csv" "$out"
/usr/bin/python3 docs/validation/cloud_matrix.py "$out"
