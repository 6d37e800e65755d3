// Grain storage: structure of arrays in Views, owned entries [0, n_owned) followed by ghost
// entries [n_owned, n_owned + n_ghost) (filled by the MPI halo once the domain is decomposed).
//
// The fields are named in one place, for_each_grain_field below: allocation, growth, deep copies,
// the reorder (DemSolver::apply_order), checkpoints, the settled-sample cache and the particle
// snapshots all walk that list. A new per-grain field is a member of GrainsT and one line there.
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "src/core_base/types.hpp"

namespace hdz {

/// One grain field as the copies and files see it.
struct GrainField {
  const char* name;   ///< the member's name; its dataset in checkpoints (/dem/grains/NAME)
  const char* label;  ///< its dataset in the settled-sample cache and the particle snapshots
  unsigned use;       ///< which of those carry it (sample, snapshot)
  static constexpr unsigned sample = 1;    ///< kept in a settled-sample cache (the rest is reset)
  static constexpr unsigned snapshot = 2;  ///< written to the particle snapshots
};

/// Calls fn(field, get) for every grain field, in a fixed order, where get(g) returns the field's
/// View of any GrainsT g (host or device, const or not). Checkpoints store every field; the
/// forces (f, t, f_fluid) are recomputed from the state and the material is set by the scene, so
/// the sample cache and the snapshots leave them out.
template <class F>
void for_each_grain_field(F&& fn) {
  constexpr unsigned both = GrainField::sample | GrainField::snapshot;
  fn(
      GrainField{"x", "x", both}, [](auto& g) -> auto& { return g.x; });
  fn(
      GrainField{"v", "v", both}, [](auto& g) -> auto& { return g.v; });
  fn(
      GrainField{"w", "w", both}, [](auto& g) -> auto& { return g.w; });
  fn(
      GrainField{"f", "force", 0}, [](auto& g) -> auto& { return g.f; });
  fn(
      GrainField{"t", "torque", 0}, [](auto& g) -> auto& { return g.t; });
  fn(
      GrainField{"f_fluid", "fluid_force", 0}, [](auto& g) -> auto& { return g.f_fluid; });
  fn(
      GrainField{"r", "radius", both}, [](auto& g) -> auto& { return g.r; });
  fn(
      GrainField{"m", "mass", GrainField::sample}, [](auto& g) -> auto& { return g.m; });
  fn(
      GrainField{"mat", "material", 0}, [](auto& g) -> auto& { return g.mat; });
  fn(
      GrainField{"gid", "id", both}, [](auto& g) -> auto& { return g.gid; });
}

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
    for_each_grain_field([&](const GrainField& fd, auto get) {
      auto& v = get(*this);
      v = std::decay_t<decltype(v)>(prefix + "::" + fd.name, capacity);
    });
  }

  /// Grow (keeping contents) so that at least `capacity` entries fit.
  void reserve(int capacity) {
    if (capacity <= this->capacity()) return;
    for_each_grain_field([&](const GrainField&, auto get) { Kokkos::resize(get(*this), capacity); });
  }
};

using Grains = GrainsT<MemSpace>;
using HostGrains = GrainsT<HostSpace>;

/// Deep copy of every field and the counts (same capacity required on both sides).
template <class DstMS, class SrcMS>
void deep_copy_grains(GrainsT<DstMS>& dst, const GrainsT<SrcMS>& src) {
  if (dst.capacity() != src.capacity()) dst.allocate(src.capacity());
  for_each_grain_field([&](const GrainField&, auto get) { Kokkos::deep_copy(get(dst), get(src)); });
  dst.n_owned = src.n_owned;
  dst.n_ghost = src.n_ghost;
}

/// The components of one grain in a field: 3 for a vector field, 1 for a scalar one.
template <class V>
int grain_field_width(const V& v) {
  return V::rank == 1 ? 1 : static_cast<int>(v.extent(1));
}

/// The first n grains of a host field as a row-major array (double, or int64 for the integer
/// fields), the form the HDF5 files store; grain_field_dims gives its shape.
template <class V>
auto grain_field_rows(const V& v, int n) {
  using T =
      std::conditional_t<std::is_floating_point_v<typename V::non_const_value_type>, double, std::int64_t>;
  const int c = grain_field_width(v);
  std::vector<T> out(static_cast<std::size_t>(n) * c);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < c; ++k) {
      if constexpr (V::rank == 1)
        out[i] = static_cast<T>(v(i));
      else
        out[static_cast<std::size_t>(i) * c + k] = static_cast<T>(v(i, k));
    }
  return out;
}
template <class V>
std::vector<std::uint64_t> grain_field_dims(const V& v, int n) {
  std::vector<std::uint64_t> d = {static_cast<std::uint64_t>(n)};
  if (V::rank == 2) d.push_back(static_cast<std::uint64_t>(v.extent(1)));
  return d;
}
/// The inverse of grain_field_rows: rows (n times the field's width) into the first n grains.
template <class V, class T>
void set_grain_field_rows(const V& v, const std::vector<T>& rows, int n) {
  using E = typename V::non_const_value_type;
  const int c = grain_field_width(v);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < c; ++k) {
      if constexpr (V::rank == 1)
        v(i) = static_cast<E>(rows[i]);
      else
        v(i, k) = static_cast<E>(rows[static_cast<std::size_t>(i) * c + k]);
    }
}

}  // namespace hdz
