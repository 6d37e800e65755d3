#!/usr/bin/env bash
# The settled pile of the hard case (tests/stress, docs/stress.md "CDT against LIGGGHTS") held by
# hdz and by LIGGGHTS (1 process), both rolling models, several seeds. Per model and seed:
#   hdz       insert, settle NSETTLE steps, hold NHOLD (the test's path; hdz_pile), writing the
#             inserted state and the state at the start of the hold as LIGGGHTS data files;
#   hdz-data  hdz holds the written hold-start state read back (contact history empty);
#   lig-data  LIGGGHTS holds the same hold-start state (read_data, history empty);
#   lig-own   LIGGGHTS settles its own pile from the same inserted grains, then holds.
# One line per run:
#   pile <code> <model> seed <S>: drift <m> beyond <k> ke0 <J> kemax <J>
# (largest displacement of a grain from its hold-start position at the end of the hold, the
# number of grains beyond 20 um there, translational kinetic energy at the start of the hold and
# its largest value sampled every 1000 steps.)
#
# Environment: HDZ_PILE (a built hdz_pile; default build/openmp/perf/hdz_pile), SEEDS (default
# "5 11 23"), MODELS (default "cdt epsd2"), NSETTLE, NHOLD (default 20000 each), HDZ_THREADS
# (default 1), PILE_KEEP (a folder for the data files and LIGGGHTS logs; default a temporary one).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
bin=${HDZ_PILE:-$root/build/openmp/perf/hdz_pile}
seeds=${SEEDS:-5 11 23}
models=${MODELS:-cdt epsd2}
nsettle=${NSETTLE:-20000}
nhold=${NHOLD:-20000}
threads=${HDZ_THREADS:-1}
[ -x "$bin" ] || { echo "run_pile: build hdz_pile first (./hdz build): $bin is missing" >&2; exit 2; }
command -v liggghts >/dev/null 2>&1 || { echo "run_pile: liggghts is missing (apt-get install liggghts)" >&2; exit 2; }
work=${PILE_KEEP:-$(mktemp -d)}
mkdir -p "$work"
export OMP_NUM_THREADS=$threads OMP_PROC_BIND=${OMP_PROC_BIND:-false}

# The hdz summary line -> the common form.
hdz_line() {  # hdz_line CODE MODEL SEED < hdz_pile output
  awk -v c="$1" -v m="$2" -v s="$3" '/^pile rolling/ {
    for (i = 1; i <= NF; ++i) { if ($i == "drift") d = $(i + 1); if ($i == "KE_t") { k0 = $(i + 1); km = $(i + 4) } }
    sub(/\(/, "", $13); printf "pile %s %s seed %s: drift %s beyond %s ke0 %s kemax %s\n", c, m, s, d, $13, k0, km }'
}
# The LIGGGHTS log of the hold (thermo every 1000 steps: step atoms ke rke dmax nfar) -> the same.
lig_line() {  # lig_line CODE MODEL SEED LOG
  awk -v c="$1" -v m="$2" -v s="$3" '
    /Step +Atoms +KinEng +rke +dmax +nfar/ { hold = 1; first = 1; next }
    hold && /^Loop time/ { hold = 0 }
    hold && NF == 6 && $1 ~ /^[0-9]+$/ {
      if (first) { k0 = $3; first = 0; next }
      if ($3 > km) km = $3; d = $5; nf = $6 }
    END { printf "pile %s %s seed %s: drift %.3e beyond %d ke0 %.3e kemax %.3e\n", c, m, s, d, nf, k0, km }' "$4"
}

for m in $models; do
  for s in $seeds; do
    out=$("$bin" --seed "$s" --rolling "$m" --settle "$nsettle" --hold "$nhold" \
      --write-insertion "$work/ins$s.data" --write-settled "$work/settled_${m}_$s.data")
    dt=$(awk '/^hdz_pile dt/ {print $3}' <<<"$out")
    hdz_line hdz "$m" "$s" <<<"$out"
    "$bin" --data "$work/settled_${m}_$s.data" --rolling "$m" --hold "$nhold" | hdz_line hdz-data "$m" "$s"
    liggghts -in "$here/in.pile" -var data "$work/settled_${m}_$s.data" -var rolling "$m" -var dt "$dt" \
      -var nsettle 0 -var nhold "$nhold" -log "$work/lig_data_${m}_$s.log" -echo none -screen none
    lig_line lig-data "$m" "$s" "$work/lig_data_${m}_$s.log"
    liggghts -in "$here/in.pile" -var data "$work/ins$s.data" -var rolling "$m" -var dt "$dt" \
      -var nsettle "$nsettle" -var nhold "$nhold" -log "$work/lig_own_${m}_$s.log" -echo none -screen none
    lig_line lig-own "$m" "$s" "$work/lig_own_${m}_$s.log"
  done
done
echo "run_pile: files in $work"
