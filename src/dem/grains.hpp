// Grain storage: structure of arrays in Views, owned entries [0, n_owned) followed by ghost
// entries [n_owned, n_owned + n_ghost) (filled by the MPI halo once the domain is decomposed).
#pragma once

#include <string>

#include "src/core_base/types.hpp"

namespace hdz {

template <class MS = MemSpace>
struct GrainsT {
  Vec3View<MS> x;        ///< position [m]
  Vec3View<MS> v;        ///< velocity [m/s]
  Vec3View<MS> w;        ///< angular velocity [rad/s]
  Vec3View<MS> f;        ///< force [N]
  Vec3View<MS> t;        ///< torque [N m]
  Vec3View<MS> f_fluid;  ///< fluid force held between coupling exchanges [N]
  ScalarView<MS> r;      ///< radius [m]
  ScalarView<MS> m;      ///< mass [kg]
  IntView<MS> mat;       ///< material index
  IdView<MS> gid;        ///< global id, survives re-sorting and migration

  int n_owned = 0;
  int n_ghost = 0;

  GrainsT() = default;
  explicit GrainsT(int capacity, const std::string& prefix = "hdz::grains") { allocate(capacity, prefix); }

  int capacity() const { return static_cast<int>(r.extent(0)); }
  int size() const { return n_owned + n_ghost; }

  void allocate(int capacity, const std::string& prefix = "hdz::grains") {
    x = Vec3View<MS>(prefix + "::x", capacity);
    v = Vec3View<MS>(prefix + "::v", capacity);
    w = Vec3View<MS>(prefix + "::w", capacity);
    f = Vec3View<MS>(prefix + "::f", capacity);
    t = Vec3View<MS>(prefix + "::t", capacity);
    f_fluid = Vec3View<MS>(prefix + "::f_fluid", capacity);
    r = ScalarView<MS>(prefix + "::r", capacity);
    m = ScalarView<MS>(prefix + "::m", capacity);
    mat = IntView<MS>(prefix + "::mat", capacity);
    gid = IdView<MS>(prefix + "::gid", capacity);
  }

  /// Grow (keeping contents) so that at least `capacity` entries fit.
  void reserve(int capacity) {
    if (capacity <= this->capacity()) return;
    Kokkos::resize(x, capacity);
    Kokkos::resize(v, capacity);
    Kokkos::resize(w, capacity);
    Kokkos::resize(f, capacity);
    Kokkos::resize(t, capacity);
    Kokkos::resize(f_fluid, capacity);
    Kokkos::resize(r, capacity);
    Kokkos::resize(m, capacity);
    Kokkos::resize(mat, capacity);
    Kokkos::resize(gid, capacity);
  }
};

using Grains = GrainsT<MemSpace>;
using HostGrains = GrainsT<HostSpace>;

/// Deep copy of every field and the counts (same capacity required on both sides).
template <class DstMS, class SrcMS>
void deep_copy_grains(GrainsT<DstMS>& dst, const GrainsT<SrcMS>& src) {
  if (dst.capacity() != src.capacity()) dst.allocate(src.capacity());
  Kokkos::deep_copy(dst.x, src.x);
  Kokkos::deep_copy(dst.v, src.v);
  Kokkos::deep_copy(dst.w, src.w);
  Kokkos::deep_copy(dst.f, src.f);
  Kokkos::deep_copy(dst.t, src.t);
  Kokkos::deep_copy(dst.f_fluid, src.f_fluid);
  Kokkos::deep_copy(dst.r, src.r);
  Kokkos::deep_copy(dst.m, src.m);
  Kokkos::deep_copy(dst.mat, src.mat);
  Kokkos::deep_copy(dst.gid, src.gid);
  dst.n_owned = src.n_owned;
  dst.n_ghost = src.n_ghost;
}

}  // namespace hdz
