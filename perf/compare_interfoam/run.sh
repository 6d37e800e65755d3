#!/usr/bin/env bash
# interFoam against hdz on the hbDamBreak3D scene (160 x 10 x 60, fixed step 5e-5 s), both on
# the same two cores in one invocation. Installs OpenFOAM from Debian if it is missing.
#   perf/compare_interfoam/run.sh [END_TIME (0.01)] [HDZ_BUILD_DIR (build/openmp)]
# Environment: HDZ_ANCHORS (the reference scenes, default: ../shared/anchors beside the repo).
# Last line: ratio <interFoam s/step / hdz s/step> front_rel_diff <|x_hdz - x_foam| / x_foam>
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
end=${1:-0.01}
build=${2:-$root/build/openmp}
anchors=${HDZ_ANCHORS:-$root/../shared/anchors}
case_dir=$anchors/openfoam/hbDamBreak3D

foam_env() { set +u; source /usr/share/openfoam/etc/bashrc >/dev/null 2>&1 || true; set -u; }
foam_env
if ! command -v interFoam >/dev/null 2>&1; then
  echo "run.sh: installing OpenFOAM from Debian (large)" >&2
  if [ "$(id -u)" = 0 ]; then s=""; else s=sudo; fi
  $s apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $s apt-get install -y -qq openfoam openmpi-bin >/dev/null
  foam_env
fi
exe=$build/perf/hdz_hbdambreak
[ -x "$exe" ] || cmake --build "$build" --target hdz_hbdambreak -j2

echo "== interFoam, 2 processes ==" >&2
foam_out=$(bash "$case_dir/run.sh" 160 10 60 "$end" 2)
echo "$foam_out" >&2
foam_steps=$(echo "$foam_out" | sed -n 's/^steps: \([0-9]*\).*/\1/p')
foam_dir=$(echo "$foam_out" | sed -n 's/.*dir: \(.*\)$/\1/p')
# Per step from the ExecutionTime printed after every step (rank 0's CPU time, 0.01 s
# resolution), first step excluded as hdz excludes its warm-up step: start-up is not counted.
foam_sps=$(grep -E "^ExecutionTime" "$foam_dir/log.interFoam" | awk '{t[NR]=$3} END {if (NR > 1) print (t[NR]-t[1])/(NR-1); else print t[1]}')
foam_clock=$(grep -E "^ExecutionTime" "$foam_dir/log.interFoam" | tail -1 | awk '{print $7}')
if [ -d "$foam_dir/processor0" ]; then
  (cd "$foam_dir" && reconstructPar -latestTime > log.reconstructPar 2>&1)
fi
# Slurry front on the bed: the alpha = 0.5 crossing along the first cell row (max over y),
# cells in blockMesh order (x fastest, then y, then z), 1 cm cells. On stderr, the figures hdz
# prints too: the column height at the back wall (sum of alpha dz over the first column, mean
# over y), the largest speed in the slurry (alpha >= 0.5; cell centres, largest component), and
# how much of the slurry sits at the regularization's cap nu0 (interFoam's nu1 field).
foam_front=$(python3 - "$foam_dir" 160 10 60 <<'PY'
import os, re, sys
d, nx, ny, nz = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
times = [t for t in os.listdir(d) if re.fullmatch(r"[0-9.e+-]+", t) and t != "0"]
last = os.path.join(d, max(times, key=float))
def scalars(name):
    txt = open(os.path.join(last, name)).read()
    m = re.search(r"internalField\s+nonuniform\s+List<scalar>\s+(\d+)\s*\((.*?)\)\s*;", txt, re.S)
    return [float(v) for v in m.group(2).split()] if m else None
a = scalars("alpha.water")
h, best = 1.6 / nx, 0.0
for j in range(ny):
    row = [a[i + nx * j] for i in range(nx)]  # z = 0 layer
    last_i = max([i for i in range(nx) if row[i] >= 0.5], default=-1)
    if last_i < 0: continue
    x = (last_i + 0.5) * h
    if last_i + 1 < nx: x += (row[last_i] - 0.5) / (row[last_i] - row[last_i + 1]) * h
    best = max(best, x)
print(best)
col = sum(a[nx * (j + ny * k)] for j in range(ny) for k in range(nz)) * (0.6 / nz) / ny
msg = "interFoam physics: column_height %.4f" % col
try:
    txt = open(os.path.join(last, "U")).read()
    body = re.search(r"internalField\s+nonuniform\s+List<vector>\s+\d+\s*\((.*?)\n\)\s*;", txt, re.S).group(1)
    u = [tuple(map(float, t.split())) for t in re.findall(r"\(([^()]*)\)", body)]
    msg += " max_slurry_speed %.4f" % max(max(abs(c) for c in v) for v, al in zip(u, a) if al >= 0.5)
except (OSError, AttributeError, ValueError):
    pass
# The cap is the case's own nu0 (constant/transportProperties), not a copy of it.
nu0 = re.search(r"\bnu0\s+([0-9.eE+-]+)\s*;", open(os.path.join(d, "constant", "transportProperties")).read())
nu1 = scalars("nu1") if os.path.exists(os.path.join(last, "nu1")) else None
s = sorted(n for n, al in zip(nu1, a) if al >= 0.5) if nu1 and nu0 else []
if s:
    cap = float(nu0.group(1))
    share = lambda b: sum(1 for n in s if n < b) / len(s)
    msg += (" regularization: slurry cells %d, at the cap %.4f, nu < 1 %.4f, nu < 0.1 %.4f, nu < 0.01 %.4f, median nu %.4g m2/s"
            % (len(s), sum(1 for n in s if n >= 0.9999 * cap) / len(s), share(1), share(0.1), share(0.01), s[len(s) // 2]))
print(msg, file=sys.stderr)
PY
)
echo "interFoam: $foam_steps steps, $foam_sps s/step (ExecutionTime), wall ClockTime $foam_clock s in all, front $foam_front m" >&2

echo "== hdz, 2 OpenMP threads ==" >&2
hdz_out=$(OMP_NUM_THREADS=2 OMP_PROC_BIND=spread OMP_PLACES=threads "$exe" --nx 160 --ny 10 --nz 60 --end "$end" --dt 5e-5)
echo "$hdz_out" >&2
hdz_sps=$(echo "$hdz_out" | sed -n 's/^s_per_step \(.*\)/\1/p')
hdz_front=$(echo "$hdz_out" | sed -n 's/^front \(.*\)/\1/p')
python3 -c "
f, h = $foam_sps, $hdz_sps
xf, xh = $foam_front, $hdz_front
print('ratio %.3f front_rel_diff %.4f' % (f / h, abs(xh - xf) / xf))"
