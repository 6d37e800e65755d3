#!/usr/bin/env bash
# Build Kokkos (OpenMP + Serial, optionally CUDA) from the Kokkos sources shipped inside Debian's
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
  # Device code: Kokkos 3.4.1 knows no Hopper option, and Kokkos::Cuda::initialize aborts when the
  # compute capability major of the running kernels differs from the device's, so sm_80 code alone
  # (even JIT-compiled from its PTX) refuses to start on an H100/H200. Ampere80 sets the -arch flag
  # (nvcc_wrapper accepts only one), and nvcc's NVCC_APPEND_FLAGS adds sm_90 machine code to every
  # object: one binary for A100 (8.0) and H100/H200 (9.0). HDZ_CUDA_GENCODE overrides the extra code.
  gencode=${HDZ_CUDA_GENCODE--gencode=arch=compute_90,code=sm_90}
  export NVCC_APPEND_FLAGS="${NVCC_APPEND_FLAGS:+$NVCC_APPEND_FLAGS }$gencode"
  args+=(-DKokkos_ENABLE_CUDA=ON -DKokkos_ENABLE_CUDA_LAMBDA=ON -DKokkos_ARCH_AMPERE80=ON
         -DCUDAToolkit_ROOT=/usr -DCMAKE_CXX_COMPILER="$kokkos_src/bin/nvcc_wrapper"
         -DCMAKE_CXX_FLAGS=-arch=sm_80)
fi
log "configuring Kokkos ($backend) -> $prefix"
cmake -S "$kokkos_src" -B "$build" "${args[@]}" >"$build.log" 2>&1 || { tail -n 30 "$build.log"; exit 1; }
cmake --build "$build" -j"$(nproc)" >>"$build.log" 2>&1 || { tail -n 30 "$build.log"; exit 1; }
cmake --install "$build" >>"$build.log" 2>&1
rm -rf "$build"
if [ "$backend" = cuda ]; then
  # The compiler for projects built on this Kokkos: the environment above, fixed in a script so
  # that every later rebuild (cmake --build from any shell) compiles alike.
  cat >"$prefix/bin/hdz_nvcc" <<EOF
#!/usr/bin/env bash
# nvcc_wrapper with the toolkit, host compiler and device code this Kokkos was built with.
export PATH=/usr/bin:\$PATH
export NVCC_WRAPPER_DEFAULT_COMPILER=$NVCC_WRAPPER_DEFAULT_COMPILER
export NVCC_APPEND_FLAGS="$NVCC_APPEND_FLAGS"
exec "$prefix/bin/nvcc_wrapper" "\$@"
EOF
  chmod +x "$prefix/bin/hdz_nvcc"
fi
log "Kokkos ($backend) installed in $prefix"
