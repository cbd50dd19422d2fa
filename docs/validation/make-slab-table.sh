#!/usr/bin/env bash
# Regenerates the slab validation table: builds lbl-slab-table, solves every case
# of tau x albedo x g with lbl (D3Q27, D3Q19, the seed's model), Monte Carlo and
# discrete ordinates, and writes docs/validation/slab.csv, docs/validation/slab-table.md
# (the table and the summary that docs/validation.md quotes) and prints the summary.
# Usage: docs/validation/make-slab-table.sh [lbl-slab-table flags, e.g. --photons 500000]
# (from the repository root). LBL_BUILD_DIR picks another build folder than build/release;
# LBL_SLAB_THREADS the CPU threads (default 1: every method on one core, so that the
# times compare; the 1-site-wide slab lattices only lose from more threads).
set -euo pipefail
cd "$(dirname "$0")/../.."
. docs/study-tools.sh
build_study_tool lbl-slab-table

"$build/benchmarks/lbl-slab-table" --threads "${LBL_SLAB_THREADS:-1}" --output docs/validation/slab.csv \
    --markdown docs/validation/slab-table.md "$@"
