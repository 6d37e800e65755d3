#!/usr/bin/env bash
# Install Debian's CUDA 11.8 toolkit (package nvidia-cuda-toolkit-gcc, non-free component; it
# brings g++-11, the newest host compiler CUDA 11.8 accepts) and Ninja (ninja-build, which the
# CUDA build uses: it compiles a target's objects while the libraries it links are still being
# built). Kokkos 3.4.1 does not build with CUDA 12/13 (Kokkos_Cuda_Half.hpp), so a newer toolkit
# elsewhere on the machine is not used: callers put /usr/bin first on PATH.
#
# The system's apt configuration is never touched: the system's own sources file is copied with
# "Components: main contrib non-free" into a temporary folder, which also holds the package
# lists and the downloaded archives, and apt-get is pointed there with -o options.
#
#   scripts/setup_cuda.sh            install unless /usr/bin/nvcc is 11.8 already
#   HDZ_CUDA_FORCE=1 scripts/setup_cuda.sh   install even so
set -euo pipefail

log() { printf 'hdz-cuda: %s\n' "$*" >&2; }

want=11.8
nvcc_release() { "$1" --version 2>/dev/null | sed -n 's/.*release \([0-9.]*\),.*/\1/p'; }

if [ "${HDZ_CUDA_FORCE:-0}" != 1 ] && [ -x /usr/bin/nvcc ] &&
  [ "$(nvcc_release /usr/bin/nvcc)" = "$want" ] && command -v g++-11 >/dev/null && command -v ninja >/dev/null; then
  log "CUDA $want already installed (/usr/bin/nvcc)"
  exit 0
fi

as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

tmp=$(mktemp -d)
trap 'as_root rm -rf "$tmp"' EXIT
# apt downloads as the unprivileged _apt user, which must be able to enter the folder.
chmod 755 "$tmp"
mkdir -p "$tmp/parts" "$tmp/lists/partial" "$tmp/archives/partial"

sys=/etc/apt/sources.list.d/debian.sources
if [ -f "$sys" ]; then
  # deb822 format (Debian 12 default): same mirrors and suites, more components.
  sed 's/^Components:.*/Components: main contrib non-free/' "$sys" >"$tmp/parts/cuda.sources"
elif [ -f /etc/apt/sources.list ]; then
  # one-line format: append the components to every binary "deb" line.
  grep -E '^deb ' /etc/apt/sources.list | sed 's/$/ contrib non-free/' >"$tmp/parts/cuda.list"
else
  log "no apt sources found; cannot install CUDA $want"
  exit 1
fi

opts=(-o Dir::Etc::sourcelist=/dev/null -o Dir::Etc::sourceparts="$tmp/parts"
  -o Dir::State::Lists="$tmp/lists" -o Dir::Cache::archives="$tmp/archives")

t0=$(date +%s)
log "updating a private package list (main contrib non-free)"
as_root apt-get "${opts[@]}" -qq update
t1=$(date +%s)
log "installing nvidia-cuda-toolkit-gcc and ninja-build (CUDA $want + g++-11; about 1.6 GB of downloads)"
# Recommends would add about 0.7 GB more (documentation, profilers' GUIs) that the build needs not.
as_root env DEBIAN_FRONTEND=noninteractive apt-get "${opts[@]}" -y -qq --no-install-recommends \
  install nvidia-cuda-toolkit-gcc ninja-build >"$tmp/install.log" 2>&1 || {
  tail -n 30 "$tmp/install.log" >&2
  exit 1
}
t2=$(date +%s)
log "package lists $((t1 - t0)) s, download and install $((t2 - t1)) s"

got=$(nvcc_release /usr/bin/nvcc)
if [ "$got" != "$want" ]; then
  log "after installing, /usr/bin/nvcc reports '${got:-nothing}', not $want"
  exit 1
fi
command -v g++-11 >/dev/null || {
  log "g++-11 missing after the install"
  exit 1
}
log "CUDA $got installed: /usr/bin/nvcc, host compiler g++-11"
