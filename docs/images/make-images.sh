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
run cloud-g085 --g 0.85
run cloud-lattice-only --light lattice
run cloud-g085-lattice-only --g 0.85 --light lattice
run smoke --input "$smoke" --size 128 --sun 1,0.3,-1
