#!/usr/bin/env bash
# Build Kokkos (OpenMP + Serial, or CUDA + Serial) from the Kokkos sources shipped inside Debian's
# Trilinos source package, into a private prefix. Debian 12's binary Kokkos is Serial-only.
#
# The system's apt configuration is never touched: a private sources list (deb-src, derived from
# the system's own sources file) and a private list cache live in a temporary folder.
#
#   scripts/bootstrap_kokkos.sh PREFIX [openmp|cuda]
set -euo pipefail
prefix=$(realpath -m "$1")
backend=${2:-openmp}
src_cache=${HDZ_DEPS_DIR:-$(dirname "$prefix")}/src
mkdir -p "$src_cache"

log() { printf 'hdz-bootstrap: %s\n' "$*" >&2; }

kokkos_src="$src_cache/kokkos-3.4.1"
if [ ! -f "$kokkos_src/CMakeLists.txt" ]; then
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  mkdir -p "$tmp/parts" "$tmp/lists/partial" "$tmp/dl"
  sys=/etc/apt/sources.list.d/debian.sources
  if [ -f "$sys" ]; then
    sed 's/^Types:.*/Types: deb-src/' "$sys" > "$tmp/parts/src.sources"
  elif [ -f /etc/apt/sources.list ]; then
    grep -E '^deb ' /etc/apt/sources.list | sed 's/^deb /deb-src /' > "$tmp/parts/src.list"
  else
    log "no apt sources found; cannot fetch the Kokkos sources"; exit 1
  fi
  opts=(-o Dir::Etc::sourcelist=/dev/null -o Dir::Etc::sourceparts="$tmp/parts"
        -o Dir::State::Lists="$tmp/lists")
  log "fetching Debian's trilinos source package (Kokkos 3.4.1 inside)"
  apt-get "${opts[@]}" -qq update
  (cd "$tmp/dl" && apt-get "${opts[@]}" -qq source --download-only trilinos >/dev/null)
  orig=$(ls "$tmp"/dl/trilinos_*.orig.tar.* | head -n1)
  mkdir -p "$tmp/x"
  tar -xf "$orig" -C "$tmp/x" --wildcards '*/packages/kokkos/*'
  rm -rf "$kokkos_src"
  mv "$tmp"/x/*/packages/kokkos "$kokkos_src"
fi

build="$src_cache/build-kokkos-$backend"
rm -rf "$build"
args=(-DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_STANDARD=17 -DCMAKE_INSTALL_PREFIX="$prefix"
      -DKokkos_ENABLE_SERIAL=ON -DKokkos_ENABLE_OPENMP=ON -DBUILD_SHARED_LIBS=OFF
      -DCMAKE_POSITION_INDEPENDENT_CODE=ON)
if [ "$backend" = cuda ]; then
  # Debian's CUDA 11.8 (scripts/setup_cuda.sh) with its newest accepted host compiler, g++-11. A
  # newer nvcc earlier on PATH (CUDA 12/13 in /usr/local/cuda) does not compile Kokkos 3.4.1, so
  # /usr/bin goes first and CMake is told where the toolkit is.
  export NVCC_WRAPPER_DEFAULT_COMPILER=${NVCC_WRAPPER_DEFAULT_COMPILER:-g++-11}
  export PATH=/usr/bin:$PATH
  # Device code. Kokkos::Cuda::initialize aborts when the compute capability major of the running
  # kernels differs from the device's, so code for sm_80 (even JIT-compiled from its PTX) refuses
  # to start on an H100/H200 (9.0), and code for sm_90 on an A100 (8.0). HDZ_CUDA_ARCH lists the
  # compute capabilities to compile for (no dot; default 90: H100/H200; "80 90" adds the A100 at
  # the price of a second device compilation of every file). Kokkos 3.4.1 knows no Hopper option:
  # Ampere80 is set (its tuning is the A100's, and nothing in 3.4.1 changes it for 9.0) and the
  # compiler below turns Ampere80's -arch=sm_80 into the first architecture of the list.
  cuda_arch=${HDZ_CUDA_ARCH:-90}
  read -r -a archs <<<"$cuda_arch"
  [ ${#archs[@]} -gt 0 ] || { log "HDZ_CUDA_ARCH is empty"; exit 1; }
  for a in "${archs[@]}"; do
    [[ $a =~ ^[0-9]{2,3}$ ]] || { log "HDZ_CUDA_ARCH: '$a' is not a compute capability like 90"; exit 1; }
  done
  # nvcc_wrapper takes one -arch flag; further architectures go to nvcc itself (NVCC_APPEND_FLAGS).
  extra=""
  for a in "${archs[@]:1}"; do extra="${extra:+$extra }-gencode=arch=compute_$a,code=sm_$a"; done
  # The compiler of Kokkos and of every project built on it: nvcc_wrapper with the toolkit, host
  # compiler and device code fixed, so that every later rebuild (cmake --build from any shell)
  # compiles alike. Written before Kokkos is configured, since Kokkos is compiled with it too.
  mkdir -p "$prefix/bin"
  cp "$kokkos_src/bin/nvcc_wrapper" "$prefix/bin/"
  cat >"$prefix/bin/hdz_nvcc" <<EOF
#!/usr/bin/env bash
# nvcc_wrapper with the toolkit, host compiler and device code (compute capability $cuda_arch)
# of this Kokkos. Its Ampere80 flag -arch=sm_80 stands for sm_${archs[0]} (scripts/bootstrap_kokkos.sh).
export PATH=/usr/bin:\$PATH
export NVCC_WRAPPER_DEFAULT_COMPILER=$NVCC_WRAPPER_DEFAULT_COMPILER
export NVCC_APPEND_FLAGS="$extra"
args=()
for a in "\$@"; do
  if [ "\$a" = -arch=sm_80 ]; then args+=(-arch=sm_${archs[0]}); else args+=("\$a"); fi
done
exec "$prefix/bin/nvcc_wrapper" "\${args[@]}"
EOF
  chmod +x "$prefix/bin/hdz_nvcc"
  # No OpenMP on the host side: hdz launches every kernel on the default (CUDA) execution space
  # and has no host kernel of its own, so Serial is the host space. Without the OpenMP backend
  # Kokkos has fewer files to compile and nothing is compiled with -fopenmp.
  args=(-DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_STANDARD=17 -DCMAKE_INSTALL_PREFIX="$prefix"
        -DKokkos_ENABLE_SERIAL=ON -DKokkos_ENABLE_OPENMP=OFF -DBUILD_SHARED_LIBS=OFF
        -DCMAKE_POSITION_INDEPENDENT_CODE=ON
        -DKokkos_ENABLE_CUDA=ON -DKokkos_ENABLE_CUDA_LAMBDA=ON -DKokkos_ARCH_AMPERE80=ON
        -DCUDAToolkit_ROOT=/usr -DCMAKE_CXX_COMPILER="$prefix/bin/hdz_nvcc"
        -DCMAKE_CXX_FLAGS=-arch=sm_80)
fi
log "configuring Kokkos ($backend) -> $prefix"
cmake -S "$kokkos_src" -B "$build" "${args[@]}" >"$build.log" 2>&1 || { tail -n 30 "$build.log"; exit 1; }
cmake --build "$build" -j"$(nproc)" >>"$build.log" 2>&1 || { tail -n 30 "$build.log"; exit 1; }
cmake --install "$build" >>"$build.log" 2>&1
rm -rf "$build"
# What a CUDA prefix was built for; ./hdz rebuilds Kokkos and the project when the wish changes.
[ "$backend" = cuda ] && echo "$cuda_arch" >"$prefix/hdz_cuda_arch"
log "Kokkos ($backend) installed in $prefix"
