#!/usr/bin/env bash
# Regenerates the pictures in docs/images/ and the table of docs/lighting.md.
# Usage: docs/images/make-images.sh [SMOKE_VDB]   (from the repository root, after the release build)
# SMOKE_VDB defaults to ../shared/data/smoke.vdb, the sample volume beside the checkout.
set -euo pipefail
tool=build/release/examples/lbl-cloud
smoke=${1:-../shared/data/smoke.vdb}
out=docs/images
run() {
    local name=$1; shift
    echo "== $name: lbl-cloud $*"
    "$tool" --progress off "$@" --output "$out/$name.png" | tee "$out/$name.txt"
}
run cloud-default
run cloud-lattice-only --light lattice
run cloud-sun-between --sun 2,1,-3
run cloud-sun-between-lattice-only --sun 2,1,-3 --light lattice
run cloud-g085 --g 0.85
run seed-default --model seed
run seed-lattice-only --model seed --light lattice
run smoke --input "$smoke" --size 128 --sun 1,0.3,-1
