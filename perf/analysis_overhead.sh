#!/usr/bin/env bash
# Cost of the in-situ analysis on an M-sized bed (44,088 grains of r = 4 mm): the same run with
# the analysis every 10 steps and without it, alternated in one invocation, medians of REPEAT.
# With HDZ_BIN_BASE set to a second build (e.g. the previous version), that build is measured in
# the same invocation, interleaved run by run, so that both see the same machine load.
#   perf/analysis_overhead.sh [STEPS=2000] [REPEAT=3]
# Per build it prints the medians, the overhead, and the analysis stage's median device (sync) and
# host (async) seconds with the share of the host part that overlapped the DEM steps.
# HDZ_SET="key=value ..." adds --set options to the runs with the analysis (e.g.
# HDZ_SET=analysis.dissipation_count=end_of_step).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
steps=${1:-2000}
repeat=${2:-3}
bin=${HDZ_BIN:-$here/build/openmp/bin/hdz}
base=${HDZ_BIN_BASE:-}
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
# run_one BIN on|off TAG: the wall seconds of the stepping loop; with the analysis, also its stage
# line (calls, sync s, async s, waited s, overlap %) appended to $tmp/TAG.stage.
run_one() {
  local extra=()
  if [ "$2" = on ]; then for kv in ${HDZ_SET:-}; do extra+=(--set "$kv"); done; fi
  "$1" run "$tmp/m.toml" --out "$tmp/run" --no-progress --quiet \
    --set analysis.enabled=$([ "$2" = on ] && echo true || echo false) "${extra[@]}" >"$tmp/log"
  grep -E '^analysis ' "$tmp/log" >>"$tmp/$3.stage" || true
  sed -n 's/.* simulated in \([0-9.]*\) s wall.*/\1/p' "$tmp/log"
}
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
builds=(cur)
[ -n "$base" ] && builds=(base cur)
declare -A on off
for ((k = 0; k < repeat; ++k)); do
  for b in "${builds[@]}"; do
    exe=$bin
    [ "$b" = base ] && exe=$base
    t_off=$(run_one "$exe" off "$b")
    t_on=$(run_one "$exe" on "$b")
    off[$b]="${off[$b]:-} $t_off"
    on[$b]="${on[$b]:-} $t_on"
    echo "repetition $((k + 1)) ($b): without analysis $t_off s, with analysis every 10 steps $t_on s" >&2
  done
done
for b in "${builds[@]}"; do
  # shellcheck disable=SC2086
  m_on=$(median ${on[$b]})
  # shellcheck disable=SC2086
  m_off=$(median ${off[$b]})
  # columns of the stage line: name calls sync async waited overlap%
  sync=$(median $(awk '{print $3}' "$tmp/$b.stage"))
  async=$(median $(awk '{print $4}' "$tmp/$b.stage"))
  ovl=$(median $(awk '{sub("%", "", $6); print $6}' "$tmp/$b.stage"))
  name=$([ "$b" = base ] && echo "base ($base)" || echo "build ($bin)")
  awk -v a="$m_on" -v b="$m_off" -v n="$steps" -v s="$sync" -v h="$async" -v o="$ovl" -v nm="$name" 'BEGIN {
    printf "%s\n  steps %d  without %.2f s  with %.2f s  overhead %.1f%%  (analysis: device %.2f s, host %.2f s, host overlapped %.1f%%)\n",
      nm, n, b, a, 100 * (a - b) / b, s, h, o}'
done
