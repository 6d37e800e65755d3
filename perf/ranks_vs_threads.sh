#!/usr/bin/env bash
# hdz run on MPI ranks against threads, whole runs of one scene in one invocation: 1 rank x N
# threads and N ranks x 1 thread, alternated REPEAT times, medians of the stepping loop's
# grain-steps/s (the deposition, cached per thread count, is outside the loop's timing).
#   perf/ranks_vs_threads.sh [SCENE=inputs/demo_dry.toml] [STEPS=20000] [REPEAT=3] [N=2]
# Prints each run's rate, the medians and their ratio, and the load average before and after.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
scene=${1:-$here/inputs/demo_dry.toml}
steps=${2:-20000}
repeat=${3:-3}
n=${4:-2}
bin=${HDZ_BIN:-$here/build/openmp/bin/hdz}
[ -x "$bin" ] || (cd "$here" && HDZ_TARGET=hdz_driver ./hdz build)
mpirun=$(command -v mpirun) || { echo "ranks_vs_threads: no mpirun" >&2; exit 2; }
root=()
[ "$(id -u)" = 0 ] && root=(--allow-run-as-root)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
opts=(--set run.max_steps="$steps" --set run.checkpoint_interval=0 --no-progress --quiet)
# run_one threads|ranks: grain-steps/s of the run's stepping loop.
run_one() {
  if [ "$1" = threads ]; then
    OMP_NUM_THREADS=$n OMP_PROC_BIND=spread OMP_PLACES=threads "$bin" run "$scene" --out "$tmp/run" "${opts[@]}" >"$tmp/log"
  else
    "$mpirun" "${root[@]}" -np "$n" --bind-to core --map-by core -x OMP_NUM_THREADS=1 -x OMP_PROC_BIND=true \
      "$bin" run "$scene" --out "$tmp/run" "${opts[@]}" >"$tmp/log"
  fi
  sed -n 's/.* s wall (\([0-9.e+]*\) grain-steps\/s).*/\1/p' "$tmp/log"
}
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
t=() r=()
for ((k = 0; k < repeat; ++k)); do
  a=$(run_one threads)
  b=$(run_one ranks)
  t+=("$a")
  r+=("$b")
  echo "repetition $((k + 1)): 1 rank x $n threads $a grain-steps/s, $n ranks x 1 thread $b"
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
mt=$(median "${t[@]}")
mr=$(median "${r[@]}")
awk -v a="$mt" -v b="$mr" -v n="$n" -v s="$steps" -v sc="$(basename "$scene")" 'BEGIN {
  printf "%s, %d steps: medians 1 rank x %d threads %.3g, %d ranks x 1 thread %.3g grain-steps/s; ranks/threads %.2f\n",
    sc, s, n, a, n, b, b / a}'
