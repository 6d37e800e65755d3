#!/usr/bin/env bash
# Cost of the in-situ analysis on an M-sized bed (44,088 grains of r = 4 mm): the same run with
# the analysis every 10 steps and without it, alternated in one invocation, medians of REPEAT.
#   perf/analysis_overhead.sh [STEPS=2000] [REPEAT=3]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
steps=${1:-2000}
repeat=${2:-3}
bin=${HDZ_BIN:-$here/build/openmp/bin/hdz}
[ -x "$bin" ] || (cd "$here" && HDZ_TARGET=hdz_driver ./hdz build)
export OMP_PROC_BIND=${OMP_PROC_BIND:-spread} OMP_PLACES=${OMP_PLACES:-threads}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# A lattice sample (no deposition) released onto the slope: the collapse is under way while
# the steps are timed, and the sample is the same in every repetition.
cat > "$tmp/m.toml" <<TOML
[scene]
name = "overhead"
[grains]
count = 44088
[geometry]
sample_height = 0.6  # 74 lattice layers of 8 mm
[sample]
method = "lattice"
[run]
max_steps = $steps
checkpoint_interval = 0
TOML
run_one() {  # run_one on|off -> wall seconds of the stepping loop
  "$bin" run "$tmp/m.toml" --out "$tmp/$1" --no-progress --quiet --set analysis.enabled=$([ "$1" = on ] && echo true || echo false) \
    | sed -n 's/.* simulated in \([0-9.]*\) s wall.*/\1/p'
}
on=(); off=()
for ((k = 0; k < repeat; ++k)); do
  off+=("$(run_one off)")
  on+=("$(run_one on)")
  echo "repetition $((k + 1)): without analysis ${off[-1]} s, with analysis every 10 steps ${on[-1]} s" >&2
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
m_on=$(median "${on[@]}"); m_off=$(median "${off[@]}")
awk -v a="$m_on" -v b="$m_off" -v n="$steps" 'BEGIN {printf "steps %d  without %.2f s  with %.2f s  overhead %.1f%%\n", n, b, a, 100 * (a - b) / b}'
