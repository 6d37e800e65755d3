// The per-grain drag state and its implicit half kick, see drag_state.hpp.
#include "src/coupling/drag_state.hpp"

#include <stdexcept>
#include <string>
#include <utility>

#include "src/core_base/scatter_reduce.hpp"

namespace hdz {
namespace coupling {

DragState::DragState(int capacity, int columns)
    : s_("hdz::coupling::drag", capacity, columns), s_tmp_("hdz::coupling::drag_tmp", capacity, columns) {}

// One velocity half kick h = dt/2 with the held drag taken implicitly. The grain (mass m, velocity
// v, the other forces F of the step) and its partner, the share m_f of the fluid's mass that the
// exchange assigned to it (velocity u_p), exchange the drag beta (u_p - v) by backward Euler:
//   v' = v + h F/m + J/m,  u_p' = u_p - J/m_f,  J = h beta (u_p' - v'),
// so (u_p' - v') = (u_p - v - h F/m) / (1 + h beta (1/m + 1/m_f)). The pair's momentum is exact,
// the relative velocity cannot overshoot however stiff the drag (beta dt / m is 10^2 - 10^5 in the
// slurry), and the impulses J summed over the exchange interval are what the fluid receives back.
// The work of the fluid forces is counted exactly per kick: m (v'^2 - v^2)/2 = (h F + J).(v + v')/2,
// of which (h F_fluid + J).(v + v')/2 is theirs. The contact damping and friction of the kick are
// counted the same way, h F_diss.(v + v')/2 (the DEM's count_dissipative_work leaves the
// translational part to this kick: its reconstruction of the kick, v' - v = h F/m, does not hold
// once the drag takes J/m out of it, and the wet budget drifted by watts).
// With an implicitness theta < 1 (the cfdem scheme's per-step drag, m_f infinite: inv_mf = 0 and
// u_p the held fluid velocity) the impulse is J = h beta [(1 - theta)(u_p - v) + theta (u_p' - v')],
// so (u_p - v - theta h F/m) / (1 + theta h beta (1/m + 1/m_f)) takes the place of the relative
// velocity: theta = 0 is the explicit drag at the kick's start velocity. theta = 1 multiplies by
// exactly 1, so the converged scheme's kicks are unchanged to the bit.
dem::KickDissipation DragState::half_kick(const Grains& g, double h, const dem::DissView& diss) {
  auto v = g.v;
  auto f = g.f;
  auto ff = g.f_fluid;
  auto m = g.m;
  auto S = s_;
  auto df = diss;
  const bool count = df.extent(0) > 0;
  const double th = theta_ * h;
  Sum6 sum;
  Kokkos::parallel_reduce(
      "hdz::coupling::drag_half_kick", Kokkos::RangePolicy<ExecSpace>(0, g.n_owned),
      KOKKOS_LAMBDA(int i, Sum6& acc) {
        const double mi = m(i), b = S(i, beta), imf = S(i, inv_mf);
        const double den = 1.0 + th * b * (1.0 / mi + imf);
        for (int d = 0; d < 3; ++d) {
          const double a = f(i, d) / mi;
          const double rel = (S(i, up + d) - v(i, d) - th * a) / den;
          const double J = h * b * rel;
          const double v0 = v(i, d);
          const double v1 = v0 + h * a + J / mi;
          v(i, d) = v1;
          S(i, up + d) -= J * imf;
          S(i, impulse + d) += J;
          const double vm = 0.5 * (v0 + v1);
          acc.v[0] += (h * ff(i, d) + J) * vm;
          if (count) {
            acc.v[1] -= h * df(i, d) * vm;      // normal damping
            acc.v[2] -= h * df(i, 3 + d) * vm;  // tangential damping and sliding
          }
        }
      },
      Kokkos::Sum<Sum6>(sum));
  fluid_work_ += sum.v[0];
  dem::KickDissipation out;
  out.normal = sum.v[1];
  out.sliding = sum.v[2];
  return out;
}

void DragState::gather(const IntView<>& old_index, int n_new) {
  auto s = s_;
  auto d = s_tmp_;
  const int ncol = static_cast<int>(s_.extent(1));
  Kokkos::parallel_for(
      "hdz::coupling::gather_drag", Kokkos::RangePolicy<ExecSpace>(0, n_new), KOKKOS_LAMBDA(int i) {
        const int o = old_index(i);
        for (int k = 0; k < ncol; ++k) d(i, k) = s(o, k);
      });
  std::swap(s_, s_tmp_);
}

std::vector<double> DragState::rows(int n) const {
  auto m = Kokkos::create_mirror_view_and_copy(HostSpace(), s_);
  const int nc = columns();
  std::vector<double> out(static_cast<std::size_t>(n) * nc);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < nc; ++k) out[static_cast<std::size_t>(i) * nc + k] = m(i, k);
  return out;
}

void DragState::set_rows(const std::vector<double>& rows, int n, int capacity) {
  const int nc = columns();
  if (capacity > static_cast<int>(s_.extent(0))) {
    Kokkos::resize(s_, capacity, nc);
    Kokkos::resize(s_tmp_, capacity, nc);
  }
  auto m = Kokkos::create_mirror_view_and_copy(HostSpace(), s_);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < nc; ++k) m(i, k) = rows[static_cast<std::size_t>(i) * nc + k];
  Kokkos::deep_copy(s_, m);
}

void DragState::total_fluid_force(const Grains& g, Vec3View<>& out) const {
  if (out.extent(0) < static_cast<std::size_t>(g.capacity()))
    out = Vec3View<>("hdz::coupling::total_fluid_force", g.capacity());
  auto o = out;
  auto ff = g.f_fluid;
  auto v = g.v;
  auto S = s_;
  Kokkos::parallel_for(
      "hdz::coupling::total_fluid_force", Kokkos::RangePolicy<ExecSpace>(0, g.n_owned), KOKKOS_LAMBDA(int i) {
        for (int d = 0; d < 3; ++d) o(i, d) = ff(i, d) + S(i, beta) * (S(i, up + d) - v(i, d));
      });
}

DragState::HostView DragState::save() const {
  // A host View of the default (right) layout: the checkpoint writes it element by element.
  HostView h("hdz::coupling::drag_checkpoint", s_.extent(0), s_.extent(1));
  auto m = Kokkos::create_mirror_view_and_copy(HostSpace(), s_);
  Kokkos::deep_copy(h, m);
  return h;
}

void DragState::restore(const HostView& h, double fluid_work) {
  // A decomposed rank's state may have grown past its grains' capacity at the checkpoint.
  if (h.extent(1) == s_.extent(1) && h.extent(0) > s_.extent(0)) {
    Kokkos::resize(s_, h.extent(0), s_.extent(1));
    Kokkos::resize(s_tmp_, h.extent(0), s_.extent(1));
  }
  if (h.extent(0) > s_.extent(0) || h.extent(1) != s_.extent(1))
    throw std::runtime_error("hdz::coupling: the checkpoint's drag state has " + std::to_string(h.extent(1)) +
                             " columns, this hdz keeps " + std::to_string(s_.extent(1)) +
                             " (a checkpoint of an older hdz: start the wet run again)");
  auto m = Kokkos::create_mirror_view(s_);
  for (std::size_t i = 0; i < h.extent(0); ++i)
    for (std::size_t k = 0; k < h.extent(1); ++k) m(i, k) = h(i, k);
  Kokkos::deep_copy(s_, m);
  fluid_work_ = fluid_work;
}

}  // namespace coupling
}  // namespace hdz
