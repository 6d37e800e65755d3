#!/usr/bin/env bash
# Run (or resume) the reduced wet cases to their end and publish each finished one under
# docs/results/<case>_reduced/ (summary.json as the run wrote it, and `hdz plot`'s figures).
#
#   scripts/run_reduced.sh [CASE ...]        CASE: M, B1, B2, T (default: all four, in turn)
#
# Each case runs in runs/<case>_reduced; a case with a checkpoint there is resumed, a finished one
# (summary.json status "completed") is only published. Interrupt with Ctrl-C: the run writes its
# checkpoint and the next call resumes it. Environment:
#   HDZ_BIN      the hdz program (default build/openmp/bin/hdz; resume with the build that
#                started the run: its summary.json "version" names it)
#   HDZ_THREADS  OpenMP threads per run (default 2; keep a run's count across its resumes, the
#                answer is deterministic for a given build and thread count)
#   HDZ_PARALLEL 1: run the cases given at the same time, one process each (give each
#                HDZ_THREADS=1 on two cores)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${HDZ_BIN:-build/openmp/bin/hdz}
threads=${HDZ_THREADS:-2}
cases=("$@")
[ ${#cases[@]} -eq 0 ] && cases=(M B1 B2 T)
[ -x "$bin" ] || { echo "run_reduced: no hdz program at $bin (./hdz build, or set HDZ_BIN)" >&2; exit 2; }

status_of() {  # the "status" of a run directory's summary.json, or "none"
  local f=$1/summary.json
  [ -f "$f" ] || { echo none; return; }
  python3 -c 'import json,sys; print(json.load(open(sys.argv[1])).get("status","none"))' "$f"
}

run_case() {
  local c=$1 dir=runs/${1}_reduced scene=inputs/reduced/$1.toml
  [ -f "$scene" ] || { echo "run_reduced: no scene $scene (cases: M B1 B2 T)" >&2; return 2; }
  if [ "$(status_of "$dir")" != completed ]; then
    local res=()
    [ -f "$dir/checkpoint.h5" ] && res=(--resume)
    echo "run_reduced: $c: ${res[*]:-start} ($threads threads, log $dir.log)"
    OMP_PROC_BIND=false OMP_NUM_THREADS=$threads "$bin" run "$scene" --out "$dir" "${res[@]}" \
      --no-progress >>"$dir.log" 2>&1 || { echo "run_reduced: $c stopped (see $dir.log)" >&2; return 1; }
  fi
  [ "$(status_of "$dir")" = completed ] || return 1
  local out=docs/results/${c}_reduced
  mkdir -p "$out"
  cp "$dir/summary.json" "$out/summary.json"
  ./hdz plot "$dir/${c}_reduced.h5" --out "$out" >/dev/null
  echo "run_reduced: $c: finished; summary and figures in $out (write its README)"
}

if [ "${HDZ_PARALLEL:-0}" = 1 ]; then
  pids=()
  for c in "${cases[@]}"; do run_case "$c" & pids+=($!); done
  rc=0
  for p in "${pids[@]}"; do wait "$p" || rc=1; done
  exit $rc
fi
for c in "${cases[@]}"; do run_case "$c"; done
