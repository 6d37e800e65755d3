#!/usr/bin/env bash
# The long versions of the hard cases (tests/stress): the same tests with their held phases
# HDZ_STRESS_SCALE times longer (default 5: the settled piles held 0.48 s, the slurry at rest
# 10^4 fluid steps), and the long-only ones, which skip themselves unless HDZ_STRESS_SCALE is set
# (the piles of both rolling models and three seeds held 0.48 s; CDT's creep against LIGGGHTS').
# Results: docs/stress.md. Usage: scripts/stress_long.sh [SCALE]   (from the repository root, after a build)
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin=${HDZ_BUILD_DIR:-$here/build/openmp}/tests/test_stress
[ -x "$bin" ] || { echo "stress_long: build first (./hdz build): $bin is missing" >&2; exit 2; }
export HDZ_STRESS_SCALE=${1:-5} OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} OMP_PROC_BIND=${OMP_PROC_BIND:-false}
echo "stress_long: HDZ_STRESS_SCALE=$HDZ_STRESS_SCALE, $OMP_NUM_THREADS threads"
"$bin" --gtest_also_run_disabled_tests 2>&1 |
  grep -E '^\[ *(OK|FAILED|RUN) *\]|^pile|^size ratio|^wall impact|^slurry|^suspended|^outflow|Failure|Expected|actual' || true
