// The scatter and reduction types every component shares: the ScatterView of a View (duplicated
// on host backends, atomic on GPUs; contributions summed per thread copy in a fixed order) and
// SumN, N sums in one parallel_reduce.
#pragma once

#include <Kokkos_Core.hpp>
#include <Kokkos_ScatterView.hpp>

#include "src/core_base/types.hpp"

namespace hdz {

/// The sum-scatter target of a View type V (same data type and layout), on the default execution
/// space with Kokkos' default duplication and contribution for it.
template <class V>
using ScatterOf =
    Kokkos::Experimental::ScatterView<typename V::non_const_data_type, typename V::array_layout, ExecSpace>;

/// N sums in one reduction: Kokkos::Sum<SumN<N>>(s). Each component is its own sum, joined in
/// Kokkos' order (Kokkos 3.4 needs the volatile join).
template <int N>
struct SumN {
  double v[N];
  KOKKOS_INLINE_FUNCTION SumN() {
    for (int k = 0; k < N; ++k) v[k] = 0;
  }
  KOKKOS_INLINE_FUNCTION SumN& operator+=(const SumN& o) {
    for (int k = 0; k < N; ++k) v[k] += o.v[k];
    return *this;
  }
  KOKKOS_INLINE_FUNCTION void operator+=(const volatile SumN& o) volatile {
    for (int k = 0; k < N; ++k) v[k] += o.v[k];
  }
};
using Sum2 = SumN<2>;
using Sum3 = SumN<3>;
using Sum6 = SumN<6>;

}  // namespace hdz

namespace Kokkos {
template <int N>
struct reduction_identity<hdz::SumN<N>> {
  KOKKOS_FORCEINLINE_FUNCTION static hdz::SumN<N> sum() { return hdz::SumN<N>(); }
};
}  // namespace Kokkos
