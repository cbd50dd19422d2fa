#!/usr/bin/env bash
# Regenerates the accuracy study: builds lbl-accuracy, runs every study into
# docs/accuracy/ (CSV), plots docs/images/accuracy-*.png and prints the tables
# of observed orders that docs/accuracy.md quotes.
# Usage: docs/accuracy/make-figures.sh [lbl-accuracy flags, e.g. --study d1q2]
# (from the repository root). LBL_BUILD_DIR picks another build folder than build/release;
# LBL_ACCURACY_THREADS the CPU threads (default 1: every method on one core, so that the
# times compare and do not depend on what else the machine runs).
set -euo pipefail
cd "$(dirname "$0")/../.."
. docs/study-tools.sh
build_study_tool lbl-accuracy

need_matplotlib

"$build/benchmarks/lbl-accuracy" --threads "${LBL_ACCURACY_THREADS:-1}" --output docs/accuracy "$@" | tee docs/accuracy/summary.txt
/usr/bin/python3 docs/accuracy/plot.py docs/accuracy docs/images
