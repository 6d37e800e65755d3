#!/usr/bin/env bash
# Side by side on this machine, same two cores, one invocation: LIGGGHTS (2 MPI processes,
# split 1 x 1 x 2) and hdz (2 OpenMP threads), two comparisons.
# 1. The dam-break anchor scene in.dambreak. Both run nsettle + nmeasure steps (default
#    4000 + 4000); the rate is taken over the second block, the kinetic energy after the last step.
# 2. One imported state: gen_imported writes a random moving polydisperse packing as a LIGGGHTS
#    data file; LIGGGHTS (in.imported, read_data) and hdz (hdz_imported, import_grains) start
#    from it and run IMPORTED_STEPS steps (default 8000) with the physics of in.dambreak. Line:
#      imported E_t_liggghts <J> E_t_hdz <J> E_r_liggghts <J> E_r_hdz <J> et_rel_diff <(hdz - lig) / lig>
#      er_rel_diff <(hdz - lig) / lig>   (translational, rotational KE; signed, one line)
# Last line (of comparison 1; other tools parse it):
#   ratio <hdz grain-steps/s / LIGGGHTS grain-steps/s> ke_rel_diff <|KE_hdz - KE_lig| / KE_lig>
#
# Environment: LIGGGHTS_INPUT (the anchor input; default ../shared/anchors/liggghts/in.dambreak
# beside the repository), HDZ_DAMBREAK (a built hdz_dambreak; default: build it in
# build/compare with -march=native), NSETTLE, NMEASURE, REPEAT (runs of each code, default 1),
# HDZ_THREADS (default 2), COMPARE_KEEP (a folder to keep the LIGGGHTS logs in).
# Second comparison: IMPORTED_N (grains, default 9000), IMPORTED_SEED (default 1), IMPORTED_STEPS
# (default 8000), HDZ_IMPORTED and HDZ_GEN_IMPORTED (built programs; default: beside
# HDZ_DAMBREAK if there, else built as above).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
nsettle=${NSETTLE:-4000}
nmeasure=${NMEASURE:-4000}
repeat=${REPEAT:-1}
threads=${HDZ_THREADS:-2}
input=${LIGGGHTS_INPUT:-$root/../shared/anchors/liggghts/in.dambreak}
imp_n=${IMPORTED_N:-9000}
imp_seed=${IMPORTED_SEED:-1}
imp_steps=${IMPORTED_STEPS:-8000}
sudo_if_needed() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

if ! command -v liggghts >/dev/null 2>&1; then
  echo "compare: installing LIGGGHTS from Debian" >&2
  DEBIAN_FRONTEND=noninteractive sudo_if_needed apt-get install -y -qq liggghts openmpi-bin >/dev/null
fi
[ -f "$input" ] || { echo "compare: no LIGGGHTS input at $input (set LIGGGHTS_INPUT)" >&2; exit 2; }

bin=${HDZ_DAMBREAK:-}
imp_bin=${HDZ_IMPORTED:-} gen_bin=${HDZ_GEN_IMPORTED:-}
if [ -n "$bin" ]; then
  [ -n "$imp_bin" ] || imp_bin=$(dirname "$bin")/hdz_imported
  [ -n "$gen_bin" ] || gen_bin=$(dirname "$bin")/gen_imported
fi
targets=()
[ -n "$bin" ] || targets+=(hdz_dambreak)
[ -x "$imp_bin" ] || { targets+=(hdz_imported); imp_bin=""; }
[ -x "$gen_bin" ] || { targets+=(gen_imported); gen_bin=""; }
if [ ${#targets[@]} -gt 0 ]; then
  build=${HDZ_COMPARE_BUILD:-$root/build/compare}
  kokkos=${Kokkos_ROOT:-$root/.deps/kokkos-openmp}
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DHDZ_NATIVE=ON -DKokkos_ROOT="$kokkos" >/dev/null
  cmake --build "$build" --target "${targets[@]}" -j2 >/dev/null
  [ -n "$bin" ] || bin=$build/perf/hdz_dambreak
  [ -n "$imp_bin" ] || imp_bin=$build/perf/hdz_imported
  [ -n "$gen_bin" ] || gen_bin=$build/perf/gen_imported
fi

work=$(mktemp -d)
trap '[ -n "${COMPARE_KEEP:-}" ] && cp "$work"/log.2 "$work"/log.imported.2 "$COMPARE_KEEP"/ 2>/dev/null; rm -rf "$work"' EXIT
sed 's/^create_box/processors 1 1 2\ncreate_box/' "$input" > "$work/in.z2"

lig_rate=() lig_ke="" hdz_rate=() hdz_ke=""
for k in $(seq "$repeat"); do
  (cd "$work" && mpirun --allow-run-as-root --oversubscribe -np 2 liggghts -in in.z2 -var nsettle "$nsettle" \
     -var nmeasure "$nmeasure" -log log.2 -echo none -screen none)
  # Second "Loop time" line: the measured block. Thermo line of the last step: step atoms ke rke.
  t=$(grep "^Loop time" "$work/log.2" | sed -n 2p | awk '{print $4}')
  atoms=$(grep "^Loop time" "$work/log.2" | sed -n 2p | awk '{for (i = 1; i < NF; ++i) if ($(i + 1) ~ /^atoms/) print $i}')
  lig_ke=$(awk -v s=$((nsettle + nmeasure)) '$1 == s && NF == 4 {print $3}' "$work/log.2" | tail -1)
  lig_rate+=("$(python3 -c "print($atoms * $nmeasure / $t)")")
  echo "liggghts run $k: loop ${t} s for $nmeasure steps, $atoms grains, ke $lig_ke" >&2

  out=$(OMP_NUM_THREADS=$threads OMP_PROC_BIND=spread OMP_PLACES=threads "$bin" --nsettle "$nsettle" \
          --nmeasure "$nmeasure" 2>/dev/null | grep '^hdz ')
  echo "hdz run $k: $out" >&2
  hdz_ke=$(echo "$out" | awk '{for (i = 1; i < NF; ++i) if ($i == "ke") print $(i + 1)}')
  hdz_rate+=("$(echo "$out" | awk '{for (i = 1; i < NF; ++i) if ($i == "grain_steps_per_s") print $(i + 1)}')")
done

# Second comparison: both codes from one imported LIGGGHTS state (once, after the repeats above).
"$gen_bin" --n "$imp_n" --seed "$imp_seed" --out "$work/state.data" >&2
sed 's/^read_data/processors 1 1 2\nread_data/' "$here/in.imported" > "$work/in.imported.z2"
(cd "$work" && mpirun --allow-run-as-root --oversubscribe -np 2 liggghts -in in.imported.z2 -var data state.data \
   -var nsteps "$imp_steps" -log log.imported.2 -echo none -screen none)
imp_t=$(grep "^Loop time" "$work/log.imported.2" | tail -1 | awk '{print $4}')
read -r imp_lig_ke imp_lig_rke < <(awk -v s="$imp_steps" '$1 == s && NF == 4 {print $3, $4}' "$work/log.imported.2" | tail -1)
echo "liggghts imported: loop ${imp_t} s for $imp_steps steps, $imp_n grains, ke $imp_lig_ke rke $imp_lig_rke" >&2
imp_out=$(OMP_NUM_THREADS=$threads OMP_PROC_BIND=spread OMP_PLACES=threads "$imp_bin" --data "$work/state.data" \
            --nsteps "$imp_steps" 2>/dev/null | grep '^hdz_imported ')
echo "hdz imported: $imp_out" >&2
field() { echo "$imp_out" | awk -v k="$1" '{for (i = 1; i < NF; ++i) if ($i == k) print $(i + 1)}'; }

python3 - "$lig_ke" "$hdz_ke" "${lig_rate[*]}" "${hdz_rate[*]}" "$imp_lig_ke" "$imp_lig_rke" "$(field ke)" \
  "$(field rke)" "$(python3 -c "print($imp_n * $imp_steps / $imp_t)")" "$(field grain_steps_per_s)" <<'PY'
import statistics, sys
lig_ke, hdz_ke = float(sys.argv[1]), float(sys.argv[2])
lig = [float(v) for v in sys.argv[3].split()]
hdz = [float(v) for v in sys.argv[4].split()]
il_et, il_er, ih_et, ih_er, il_rate, ih_rate = (float(v) for v in sys.argv[5:11])
ml, mh = statistics.median(lig), statistics.median(hdz)
print(f"imported grain-steps/s liggghts {il_rate:.4e} hdz {ih_rate:.4e}")
print(f"imported E_t_liggghts {il_et:.10g} E_t_hdz {ih_et:.10g} E_r_liggghts {il_er:.10g} E_r_hdz {ih_er:.10g} "
      f"et_rel_diff {(ih_et - il_et) / il_et:.4e} er_rel_diff {(ih_er - il_er) / il_er:.4e}")
print(f"liggghts grain-steps/s {ml:.4e} (runs {' '.join(f'{v:.3e}' for v in lig)})")
print(f"hdz      grain-steps/s {mh:.4e} (runs {' '.join(f'{v:.3e}' for v in hdz)})")
print(f"ke liggghts {lig_ke:.6e} J  hdz {hdz_ke:.6e} J")
print(f"ratio {mh / ml:.3f} ke_rel_diff {abs(hdz_ke - lig_ke) / lig_ke:.4e}")
PY
