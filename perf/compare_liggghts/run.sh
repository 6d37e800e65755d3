#!/usr/bin/env bash
# Side by side on this machine, same two cores, one invocation: LIGGGHTS (2 MPI processes,
# split 1 x 1 x 2) and hdz (2 OpenMP threads) on the dam-break anchor scene in.dambreak.
# Both run nsettle + nmeasure steps (default 4000 + 4000); the rate is taken over the second
# block, the kinetic energy after the last step. Last line:
#   ratio <hdz grain-steps/s / LIGGGHTS grain-steps/s> ke_rel_diff <|KE_hdz - KE_lig| / KE_lig>
#
# Environment: LIGGGHTS_INPUT (the anchor input; default ../shared/anchors/liggghts/in.dambreak
# beside the repository), HDZ_DAMBREAK (a built hdz_dambreak; default: build it in
# build/compare with -march=native), NSETTLE, NMEASURE, REPEAT (runs of each code, default 1),
# HDZ_THREADS (default 2), COMPARE_KEEP (a folder to keep the LIGGGHTS log in).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
nsettle=${NSETTLE:-4000}
nmeasure=${NMEASURE:-4000}
repeat=${REPEAT:-1}
threads=${HDZ_THREADS:-2}
input=${LIGGGHTS_INPUT:-$root/../shared/anchors/liggghts/in.dambreak}
sudo_if_needed() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

if ! command -v liggghts >/dev/null 2>&1; then
  echo "compare: installing LIGGGHTS from Debian" >&2
  DEBIAN_FRONTEND=noninteractive sudo_if_needed apt-get install -y -qq liggghts openmpi-bin >/dev/null
fi
[ -f "$input" ] || { echo "compare: no LIGGGHTS input at $input (set LIGGGHTS_INPUT)" >&2; exit 2; }

bin=${HDZ_DAMBREAK:-}
if [ -z "$bin" ]; then
  build=${HDZ_COMPARE_BUILD:-$root/build/compare}
  kokkos=${Kokkos_ROOT:-$root/.deps/kokkos-openmp}
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DHDZ_NATIVE=ON -DKokkos_ROOT="$kokkos" >/dev/null
  cmake --build "$build" --target hdz_dambreak -j2 >/dev/null
  bin=$build/perf/hdz_dambreak
fi

work=$(mktemp -d)
trap '[ -n "${COMPARE_KEEP:-}" ] && cp "$work"/log.2 "$COMPARE_KEEP"/ 2>/dev/null; rm -rf "$work"' EXIT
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

python3 - "$lig_ke" "$hdz_ke" "${lig_rate[*]}" "${hdz_rate[*]}" <<'PY'
import statistics, sys
lig_ke, hdz_ke = float(sys.argv[1]), float(sys.argv[2])
lig = [float(v) for v in sys.argv[3].split()]
hdz = [float(v) for v in sys.argv[4].split()]
ml, mh = statistics.median(lig), statistics.median(hdz)
print(f"liggghts grain-steps/s {ml:.4e} (runs {' '.join(f'{v:.3e}' for v in lig)})")
print(f"hdz      grain-steps/s {mh:.4e} (runs {' '.join(f'{v:.3e}' for v in hdz)})")
print(f"ke liggghts {lig_ke:.6e} J  hdz {hdz_ke:.6e} J")
print(f"ratio {mh / ml:.3f} ke_rel_diff {abs(hdz_ke - lig_ke) / lig_ke:.4e}")
PY
