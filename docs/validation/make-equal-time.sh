#!/usr/bin/env bash
# Regenerates the equal-time study of docs/validation.md: builds lbl-equal-time,
# renders the default cloud with lbl (each model, lattice-only and single +
# multiple, at several tolerances) and with Monte Carlo (several time budgets,
# and the same time as each lbl run) against a converged Monte Carlo image,
# writes docs/validation/equal-time.csv, docs/images/validation-*.png and prints
# the table. Takes about 10 minutes (the reference alone 4).
# Usage: docs/validation/make-equal-time.sh [lbl-equal-time flags, e.g. --reference-seconds 600]
# (from the repository root). LBL_BUILD_DIR picks another build folder than build/release.
set -euo pipefail
cd "$(dirname "$0")/../.."
. docs/study-tools.sh
build_study_tool lbl-equal-time

need_matplotlib

images=$(mktemp -d)
trap 'rm -rf "$images"' EXIT
"$build/benchmarks/lbl-equal-time" --output docs/validation/equal-time.csv --images "$images" "$@" \
    | tee docs/validation/equal-time.txt
for name in reference lbl-physical-single-multiple lbl-seed-single-multiple monte-carlo-equal-time; do
    cp "$images/$name.png" "docs/images/validation-$name.png"
done
/usr/bin/python3 docs/validation/plot_equal_time.py docs/validation/equal-time.csv docs/images
