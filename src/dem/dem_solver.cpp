// DemSolver implementation: LIGGGHTS nve/sphere velocity Verlet, neighbour maintenance (outflow,
// re-sort, rebuild), the dynamic reductions and checkpoints. The contact kernel and the reductions
// over the contacts are in dem_solver_contacts.cpp.
#include "src/dem/dem_solver.hpp"

#include <cstdio>
#include <stdexcept>

#include "kernels/dem/contact_walk.hpp"
#include "kernels/dem/hertz_mindlin.hpp"
#include "kernels/dem/sphere.hpp"
#include "kernels/dem/wall_geometry.hpp"
#include "src/core_base/scatter_reduce.hpp"

namespace hdz {
namespace dem {

namespace {
// A View of V's shape with the default layout of memory space MS (host mirrors of GPU Views are
// LayoutLeft, the checkpoint's host Views LayoutRight).
template <class MS, class V>
Kokkos::View<typename V::non_const_data_type, MS> alloc_like(const V& v) {
  using R = Kokkos::View<typename V::non_const_data_type, MS>;
  if constexpr (R::rank_dynamic == 1)
    return R(v.label(), v.extent(0));
  else
    return R(v.label(), v.extent(0), v.extent(1));
}
template <class V>
Kokkos::View<typename V::non_const_data_type, HostSpace> host_copy(const V& v) {
  static_assert(V::rank_dynamic >= 1 && V::rank_dynamic <= 2, "host_copy: rank 1 or 2");
  auto h = alloc_like<HostSpace>(v);
  auto m = Kokkos::create_mirror_view_and_copy(HostSpace(), v);  // v's layout, on the host
  Kokkos::deep_copy(h, m);                                       // host to host: layouts may differ
  return h;
}
template <class V>
Kokkos::View<typename V::non_const_data_type, MemSpace> device_copy(const V& h) {
  static_assert(V::rank_dynamic >= 1 && V::rank_dynamic <= 2, "device_copy: rank 1 or 2");
  auto d = alloc_like<MemSpace>(h);
  auto m = Kokkos::create_mirror_view(d);  // d's layout, on the host
  Kokkos::deep_copy(m, h);
  Kokkos::deep_copy(d, m);
  return d;
}
}  // namespace

DemSolver::DemSolver(const DemParams& params, const HostGrains& grains) : params_(params) {
  if (params_.walls.size() > 30) throw std::runtime_error("hdz::dem: at most 30 walls");
  setup_tables();
  set_grains(grains);
}

void DemSolver::setup_tables() {
  const int nm = params_.n_materials();
  if (nm == 0) throw std::runtime_error("hdz::dem: no materials");
  auto ch = Kokkos::create_mirror_view(
      coeff_ = Kokkos::View<PairCoeff**, MemSpace>("hdz::dem::pair_coeff", nm, nm));
  for (int a = 0; a < nm; ++a)
    for (int b = 0; b < nm; ++b) {
      const Material& A = params_.materials[a];
      const Material& B = params_.materials[b];
      PairCoeff c;
      c.E_eff = mixed_E(A.E, A.nu, B.E, B.nu);
      c.G_eff = mixed_G(A.E, A.nu, B.E, B.nu);
      c.beta = restitution_beta(params_.restitution.at(a * nm + b));
      c.mu = params_.friction.at(a * nm + b);
      c.mu_r = params_.rolling_friction.at(a * nm + b);
      ch(a, b) = c;
    }
  Kokkos::deep_copy(coeff_, ch);
  const int nw = static_cast<int>(params_.walls.size());
  walls_ = Kokkos::View<WallGeom*, MemSpace>("hdz::dem::walls", nw);
  wall_mat_ = IntView<>("hdz::dem::wall_mat", nw);
  auto wh = Kokkos::create_mirror_view(walls_);
  auto mh = Kokkos::create_mirror_view(wall_mat_);
  for (int w = 0; w < nw; ++w) {
    wh(w) = params_.walls[w].geom;
    mh(w) = params_.walls[w].mat;
  }
  Kokkos::deep_copy(walls_, wh);
  Kokkos::deep_copy(wall_mat_, mh);
}

void DemSolver::set_grains(const HostGrains& hg) {
  const int cap = hg.capacity();
  g_ = Grains(cap, "hdz::dem::grains");
  g_tmp_ = Grains(cap, "hdz::dem::grains_tmp");
  deep_copy_grains(g_, hg);
  const int nw = static_cast<int>(params_.walls.size());
  wall_hist_ = Kokkos::View<double**, MemSpace>("hdz::dem::wall_history", cap, WallHistory::columns(nw));
  wall_hist_tmp_ =
      Kokkos::View<double**, MemSpace>("hdz::dem::wall_history_tmp", cap, WallHistory::columns(nw));
  wall_touch_ = IntView<>("hdz::dem::wall_touch", cap);
  wall_touch_tmp_ = IntView<>("hdz::dem::wall_touch_tmp", cap);
  wall_cand_ = IntView<>("hdz::dem::wall_candidates", cap);
  x_ref_ = Vec3View<>("hdz::dem::x_ref", cap);
  f_pair_ = Vec3View<>("hdz::dem::f_pair", cap);
  t_pair_ = Vec3View<>("hdz::dem::t_pair", cap);
  f_scatter_ = Scatter3(f_pair_);
  t_scatter_ = Scatter3(t_pair_);
  allocate_dissipation(cap);
  kick_.reset();
  decomp_.reset();
  n_interior_ = -1;
  forward_pending_ = false;
  list_ = NeighborList();
  step_ = 0;
  last_sort_step_ = 0;
  check_time_step();
  update_wall_mask();
  rebuild(false);
  // Initial forces, as LIGGGHTS' setup: the springs are not advanced.
  compute_forces_impl(false);
  for (int k = 0; k < 3; ++k) dissipated_[k] = diss_pending_[k] = 0.0;
  if (params_.track_dissipation && params_.exact_dissipation) count_dissipative_work(true);
}

void DemSolver::allocate_dissipation(int capacity) {
  diss_ready_ = false;
  if (!(params_.track_dissipation && params_.exact_dissipation)) {
    diss_force_ = DissView();
    diss_pair_ = DissView();
    diss_scatter_ = Scatter12();
    return;
  }
  diss_force_ = DissView("hdz::dem::dissipative_force", capacity);
  diss_pair_ = DissView("hdz::dem::dissipative_force_pair", capacity);
  diss_scatter_ = Scatter12(diss_pair_);
}

void DemSolver::check_time_step() {
  auto hr = host_copy(g_.r);
  auto hm = host_copy(g_.mat);
  dt_rayleigh_ = 0;
  for (int i = 0; i < g_.n_owned; ++i) {
    const Material& M = params_.materials.at(hm(i));
    const double t = dem::rayleigh_time(hr(i), M.rho, M.E, M.nu);
    if (dt_rayleigh_ == 0 || t < dt_rayleigh_) dt_rayleigh_ = t;
  }
  if (dt_rayleigh_ == 0) return;
  const double ratio = params_.dt / dt_rayleigh_;
  const auto verdict = time_step_verdict(ratio, params_.force_dt, params_.dt_warn, params_.dt_refuse);
  if (verdict == TimeStepVerdict::refuse) {
    char msg[256];
    std::snprintf(msg, sizeof msg,
                  "hdz::dem: dt = %.3e s is %.3f of the Rayleigh time %.3e s (limit %.2f); "
                  "set force_dt to run anyway",
                  params_.dt, ratio, dt_rayleigh_, params_.dt_refuse);
    throw std::runtime_error(msg);
  }
  if (verdict == TimeStepVerdict::warn)
    std::fprintf(stderr, "hdz::dem: warning: dt = %.3e s is %.3f of the Rayleigh time %.3e s (> %.2f)\n",
                 params_.dt, ratio, dt_rayleigh_, params_.dt_warn);
}

void DemSolver::update_wall_mask() {
  std::uint32_t mask = 0;
  const double t = time();
  for (std::size_t w = 0; w < params_.walls.size(); ++w) {
    const double tr = params_.walls[w].t_remove;
    if (tr < 0 || t < tr) mask |= (1u << w);
  }
  const std::uint32_t removed = wall_mask_ & ~mask;
  if (removed && step_ > 0) {
    // A removed wall leaves no history behind.
    const WallHistory wh{wall_hist_};
    auto wt = wall_touch_;
    const int nw = static_cast<int>(params_.walls.size());
    Kokkos::parallel_for(
        "hdz::dem::clear_wall_history", Kokkos::RangePolicy<ExecSpace>(0, g_.n_owned), KOKKOS_LAMBDA(int i) {
          for (int w = 0; w < nw; ++w)
            if ((removed >> w) & 1u) {
              wh.clear(i, w);
              wt(i) &= ~(1 << w);
            }
        });
  }
  wall_mask_ = mask;
}

void DemSolver::integrate_initial() {
  Kokkos::Profiling::pushRegion("hdz::dem::integrate_initial");
  auto x = g_.x;
  auto v = g_.v;
  auto w = g_.w;
  auto f = g_.f;
  auto t = g_.t;
  auto m = g_.m;
  auto r = g_.r;
  auto xr = x_ref_;
  const double dt = params_.dt, dtf = 0.5 * params_.dt;
  const double x_end = params_.x_end;
  const bool hooked = kick_ != nullptr;
  if (hooked) take_half_kick();  // the velocity half kick, taken by the hook (the fluid's drag)
  double d2max = 0;
  // LIGGGHTS fix nve/sphere initial_integrate; the displacement since the last build rides along.
  Kokkos::parallel_reduce(
      "hdz::dem::integrate_initial", Kokkos::RangePolicy<ExecSpace>(0, g_.n_owned),
      KOKKOS_LAMBDA(int i, double& mx) {
        const double dtfm = dtf / m(i);
        const double dtirotate = dtf / sphere_inertia_kick_order(m(i), r(i));
        double d2 = 0;
        for (int d = 0; d < 3; ++d) {
          if (!hooked) v(i, d) += dtfm * f(i, d);
          x(i, d) += dt * v(i, d);
          w(i, d) += dtirotate * t(i, d);
          const double dd = x(i, d) - xr(i, d);
          d2 += dd * dd;
        }
        if (x(i, 0) > x_end) d2 = 1e300;  // a grain past the outflow forces the removal pass
        mx = d2 > mx ? d2 : mx;
      },
      Kokkos::Max<double>(d2max));
  max_disp2_ = d2max;
  Kokkos::Profiling::popRegion();
}

void DemSolver::integrate_final() {
  Kokkos::Profiling::pushRegion("hdz::dem::integrate_final");
  auto v = g_.v;
  auto w = g_.w;
  auto f = g_.f;
  auto t = g_.t;
  auto m = g_.m;
  auto r = g_.r;
  const double dtf = 0.5 * params_.dt;
  const bool hooked = kick_ != nullptr;
  if (hooked) take_half_kick();
  Kokkos::parallel_for(
      "hdz::dem::integrate_final", Kokkos::RangePolicy<ExecSpace>(0, g_.n_owned), KOKKOS_LAMBDA(int i) {
        const double dtfm = dtf / m(i);
        const double dtirotate = dtf / sphere_inertia_kick_order(m(i), r(i));
        for (int d = 0; d < 3; ++d) {
          if (!hooked) v(i, d) += dtfm * f(i, d);
          w(i, d) += dtirotate * t(i, d);
        }
      });
  if (diss_ready_) count_dissipative_work(false);
  ++step_;
  Kokkos::Profiling::popRegion();
}

void DemSolver::take_half_kick() {
  const KickDissipation d = kick_->half_kick(g_, 0.5 * params_.dt, diss_force_);
  dissipated_[0] += d.normal;
  dissipated_[1] += d.sliding;
}

// The kinetic energy that a force F of step n+1 (acting on v, and a torque on w) changes over its
// two half kicks, v_{n+1/2} -> v_{n+1} (integrate_final) and v_{n+1} -> v_{n+3/2} (the next
// integrate_initial), is exactly (dt/2) F . (v_{n+1} -+ (dt/4m) F_tot) for the first and the second
// (F_tot the grain's whole force, which makes both kicks): together F . v_{n+1} dt. Counted so, the
// dissipated energy at an integer step is exact to round-off for the rate forces (damping, CDT
// rolling): the budget then closes to the Verlet error of the conservative forces (second order),
// and a torque that chatters about rest no longer adds a positive F . v_{n+1/2} dt every step. The
// second half is held in `diss_pending_` until its kick has happened (it is part of a checkpoint).
void DemSolver::count_dissipative_work(bool setup) {
  auto v = g_.v;
  auto w = g_.w;
  auto f = g_.f;
  auto t = g_.t;
  auto m = g_.m;
  auto r = g_.r;
  auto df = diss_force_;
  const double q = 0.25 * params_.dt;
  // With a half-kick hook, the kicks count the translational part themselves (half_kick.hpp).
  const double tr_on = kick_ ? 0.0 : 1.0;
  Sum6 sum;
  Kokkos::parallel_reduce(
      "hdz::dem::dissipative_work", Kokkos::RangePolicy<ExecSpace>(0, g_.n_owned),
      KOKKOS_LAMBDA(int i, Sum6& acc) {
        const double qm = q / m(i), qi = q / sphere_inertia_kick_order(m(i), r(i));
        const Vec3 vi = load3(v, i), wi = load3(w, i);
        const Vec3 dv = qm * load3(f, i), dw = qi * load3(t, i);  // (dt/4m) F_tot, (dt/4I) T_tot
        const Vec3 fn{df(i, 0), df(i, 1), df(i, 2)}, ft{df(i, 3), df(i, 4), df(i, 5)};
        const Vec3 tt{df(i, 6), df(i, 7), df(i, 8)}, tr{df(i, 9), df(i, 10), df(i, 11)};
        acc.v[0] += tr_on * dot(fn, vi);
        acc.v[1] += tr_on * dot(ft, vi) + dot(tt, wi);
        acc.v[2] += dot(tr, wi);
        acc.v[3] += tr_on * dot(fn, dv);
        acc.v[4] += tr_on * dot(ft, dv) + dot(tt, dw);
        acc.v[5] += dot(tr, dw);
      },
      Kokkos::Sum<Sum6>(sum));
  const double h = 0.5 * params_.dt;
  for (int k = 0; k < 3; ++k) {
    const double first = -h * (sum.v[k] - sum.v[k + 3]);
    const double second = -h * (sum.v[k] + sum.v[k + 3]);
    if (!setup) dissipated_[k] += diss_pending_[k] + first;
    diss_pending_[k] = second;
  }
  diss_ready_ = false;
}

void DemSolver::neighbour_update() {
  Kokkos::Profiling::pushRegion("hdz::dem::neighbour_update");
  update_wall_mask();
  const double half = 0.5 * params_.skin;
  if (decomp_) {
    // Every rank rebuilds when one must: the ghosts and the migration are collective.
    const double d2 = decomp_->max_over_ranks(rebuild_requested_ ? 1e300 : max_disp2_);
    if (d2 > half * half)
      rebuild_decomposed(true, false);
    else {
      decomp_->forward_begin(g_);  // completed in compute_forces, after the interior rows
      forward_pending_ = true;
    }
  } else if (rebuild_requested_ || max_disp2_ > half * half) {
    rebuild(true);
  }
  Kokkos::Profiling::popRegion();
}

namespace {
// dst(i) = src(from(i)) for the first n rows of a grain-indexed View (every component of a row).
// One overload per rank: nvcc refuses a device lambda that first captures inside an if constexpr.
template <class V>
void gather_rows_rank(const std::string& label, const V& dst, const V& src, const IntView<>& from, int n,
                      std::integral_constant<int, 1>) {
  Kokkos::parallel_for(
      label, Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) { dst(i) = src(from(i)); });
}
template <class V>
void gather_rows_rank(const std::string& label, const V& dst, const V& src, const IntView<>& from, int n,
                      std::integral_constant<int, 2>) {
  const int nc = static_cast<int>(dst.extent(1));
  Kokkos::parallel_for(
      label, Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        const int o = from(i);
        for (int k = 0; k < nc; ++k) dst(i, k) = src(o, k);
      });
}
template <class V>
void gather_rows(const std::string& label, const V& dst, const V& src, const IntView<>& from, int n) {
  gather_rows_rank(label, dst, src, from, n, std::integral_constant<int, static_cast<int>(V::rank)>{});
}
}  // namespace

void DemSolver::apply_order(const IntView<>& old_index, int n_new) {
  for_each_grain_field([&](const GrainField& fd, auto get) {
    gather_rows(std::string("hdz::dem::gather_grains::") + fd.name, get(g_tmp_), get(g_), old_index, n_new);
  });
  gather_rows("hdz::dem::gather_grains::wall_history", wall_hist_tmp_, wall_hist_, old_index, n_new);
  gather_rows("hdz::dem::gather_grains::wall_touch", wall_touch_tmp_, wall_touch_, old_index, n_new);
  g_tmp_.n_owned = n_new;
  g_tmp_.n_ghost = 0;
  std::swap(g_, g_tmp_);
  std::swap(wall_hist_, wall_hist_tmp_);
  std::swap(wall_touch_, wall_touch_tmp_);
  g_tmp_.n_owned = 0;
  if (kick_) kick_->gather(old_index, n_new);
}

void DemSolver::rebuild(bool allow_sort) {
  Kokkos::Profiling::pushRegion("hdz::dem::rebuild");
  const int n0 = g_.n_owned;
  IntView<> old_index("hdz::dem::old_index", n0);
  Kokkos::parallel_for(
      "hdz::dem::identity", Kokkos::RangePolicy<ExecSpace>(0, n0),
      KOKKOS_LAMBDA(int i) { old_index(i) = i; });
  int n = n0;

  // 1. Outflow: grains past x_end leave, counted with their mass; survivors keep their order.
  if (params_.x_end < std::numeric_limits<double>::infinity() && n0 > 0) {
    auto x = g_.x;
    auto m = g_.m;
    const double x_end = params_.x_end;
    int n_out = 0;
    double m_out = 0;
    Kokkos::parallel_reduce(
        "hdz::dem::outflow_count", Kokkos::RangePolicy<ExecSpace>(0, n0),
        KOKKOS_LAMBDA(int i, int& c) { c += x(i, 0) > x_end ? 1 : 0; }, n_out);
    if (n_out > 0) {
      Kokkos::parallel_reduce(
          "hdz::dem::outflow_mass", Kokkos::RangePolicy<ExecSpace>(0, n0),
          KOKKOS_LAMBDA(int i, double& s) { s += x(i, 0) > x_end ? m(i) : 0.0; }, m_out);
      IntView<> keep("hdz::dem::keep_index", n0 - n_out);
      Kokkos::parallel_scan(
          "hdz::dem::outflow_compact", Kokkos::RangePolicy<ExecSpace>(0, n0),
          KOKKOS_LAMBDA(int i, int& upd, bool fin) {
            if (x(i, 0) <= x_end) {
              if (fin) keep(upd) = i;
              ++upd;
            }
          });
      apply_order(keep, n0 - n_out);
      old_index = keep;  // composed with the identity
      n = n0 - n_out;
      outflow_.grains_removed += n_out;
      outflow_.mass_removed += m_out;
    }
  }

  // 2. Periodic re-sort into cell order for locality.
  bin_grains(g_.x, g_.r, n, params_.skin, bins_);
  if (allow_sort && params_.sort_interval > 0 && step_ - last_sort_step_ >= params_.sort_interval) {
    IntView<> perm("hdz::dem::sort_perm", n);
    Kokkos::deep_copy(perm, Kokkos::subview(bins_.order, std::make_pair(0, n)));
    apply_order(perm, n);
    IntView<> composed("hdz::dem::old_index", n);
    auto prev = old_index;
    Kokkos::parallel_for(
        "hdz::dem::compose_order", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(int i) { composed(i) = prev(perm(i)); });
    old_index = composed;
    last_sort_step_ = step_;
    bin_grains(g_.x, g_.r, n, params_.skin, bins_);
  }

  // 3. The list, and the history of every pair still listed.
  const bool with_roll = params_.rolling == RollingModel::epsd2;
  NeighborList fresh;
  build_half_list(g_.x, g_.r, n, params_.skin, bins_, fresh, with_roll);
  carry_history(list_, old_index, fresh, with_roll);
  list_ = fresh;
  Kokkos::deep_copy(x_ref_, g_.x);
  update_wall_candidates();
  max_disp2_ = 0;
  rebuild_requested_ = false;
  ++n_rebuilds_;
  Kokkos::Profiling::popRegion();
}

void DemSolver::update_wall_candidates() {
  // A grain moves at most skin/2 between builds: walls farther than r + skin cannot touch it.
  auto x = x_ref_;
  auto r = g_.r;
  auto walls = walls_;
  auto wc = wall_cand_;
  const int nw = static_cast<int>(params_.walls.size());
  const double skin = params_.skin;
  Kokkos::parallel_for(
      "hdz::dem::wall_candidates", Kokkos::RangePolicy<ExecSpace>(0, g_.n_owned), KOKKOS_LAMBDA(int i) {
        int c = 0;
        for (int q = 0; q < nw; ++q) {
          Vec3 en;
          if (wall_overlap(walls(q), load3(x, i), r(i), en) > -skin) c |= (1 << q);
        }
        wc(i) = c;
      });
}

void DemSolver::step() {
  integrate_initial();
  neighbour_update();
  compute_forces();
  integrate_final();
}

void DemSolver::run(int n_steps) {
  for (int k = 0; k < n_steps; ++k) step();
}

Energies DemSolver::energies() const {
  auto x = g_.x;
  auto v = g_.v;
  auto w = g_.w;
  auto m = g_.m;
  auto r = g_.r;
  const Vec3 g = params_.gravity;
  Sum3 s;
  Kokkos::parallel_reduce(
      "hdz::dem::energies", Kokkos::RangePolicy<ExecSpace>(0, g_.n_owned),
      KOKKOS_LAMBDA(int i, Sum3& a) {
        const Vec3 vi = load3(v, i), wi = load3(w, i);
        a.v[0] += 0.5 * m(i) * dot(vi, vi);
        a.v[1] += 0.5 * sphere_inertia(m(i), r(i)) * dot(wi, wi);
        a.v[2] -= m(i) * dot(g, load3(x, i));
      },
      Kokkos::Sum<Sum3>(s));
  return Energies{s.v[0], s.v[1], s.v[2]};
}

Vec3 DemSolver::momentum() const {
  auto v = g_.v;
  auto m = g_.m;
  Sum3 s;
  Kokkos::parallel_reduce(
      "hdz::dem::momentum", Kokkos::RangePolicy<ExecSpace>(0, g_.n_owned),
      KOKKOS_LAMBDA(int i, Sum3& a) {
        for (int d = 0; d < 3; ++d) a.v[d] += m(i) * v(i, d);
      },
      Kokkos::Sum<Sum3>(s));
  return Vec3{s.v[0], s.v[1], s.v[2]};
}

Dissipation DemSolver::dissipated() const {
  return Dissipation{dissipated_[0], dissipated_[1], dissipated_[2]};
}

DemCheckpoint DemSolver::save() const {
  Kokkos::fence();
  DemCheckpoint c;
  c.grains = HostGrains(g_.capacity(), "hdz::dem::checkpoint");
  deep_copy_grains(c.grains, g_);
  c.offsets = host_copy(list_.offsets);
  c.neighbors = host_copy(list_.neighbors);
  c.shear = host_copy(list_.shear);
  c.roll = host_copy(list_.roll);
  c.overlap = host_copy(list_.overlap);
  c.wall_history = host_copy(wall_hist_);
  c.wall_touch = host_copy(wall_touch_);
  c.x_ref = host_copy(x_ref_);
  c.step = step_;
  c.last_sort_step = last_sort_step_;
  for (int k = 0; k < 3; ++k) {
    c.dissipated[k] = dissipated_[k];
    c.dissipation_pending[k] = diss_pending_[k];
  }
  c.outflow = outflow_;
  if (decomp_) {
    c.decomposition = decomp_->save_state();
    c.n_interior = n_interior_;
  }
  return c;
}

void DemSolver::restore(const DemCheckpoint& c, std::shared_ptr<Decomposition> d) {
  if (!c.decomposition.empty() && !d)
    throw std::runtime_error(
        "hdz::dem: this checkpoint is of a decomposed run: restore it with its decomposition");
  const int cap = c.grains.capacity();
  g_ = Grains(cap, "hdz::dem::grains");
  g_tmp_ = Grains(cap, "hdz::dem::grains_tmp");
  deep_copy_grains(g_, c.grains);
  list_ = NeighborList();
  list_.offsets = device_copy(c.offsets);
  list_.neighbors = device_copy(c.neighbors);
  list_.shear = device_copy(c.shear);
  list_.roll = device_copy(c.roll);
  list_.overlap = device_copy(c.overlap);
  list_.n = static_cast<int>(c.offsets.extent(0)) - 1;
  list_.n_slots = static_cast<int>(c.neighbors.extent(0));
  wall_hist_ = device_copy(c.wall_history);
  wall_hist_tmp_ = Kokkos::View<double**, MemSpace>("hdz::dem::wall_history_tmp", cap, wall_hist_.extent(1));
  wall_touch_ = device_copy(c.wall_touch);
  wall_touch_tmp_ = IntView<>("hdz::dem::wall_touch_tmp", cap);
  x_ref_ = device_copy(c.x_ref);
  wall_cand_ = IntView<>("hdz::dem::wall_candidates", cap);
  f_pair_ = Vec3View<>("hdz::dem::f_pair", cap);
  t_pair_ = Vec3View<>("hdz::dem::t_pair", cap);
  f_scatter_ = Scatter3(f_pair_);
  t_scatter_ = Scatter3(t_pair_);
  allocate_dissipation(cap);
  step_ = c.step;
  last_sort_step_ = c.last_sort_step;
  for (int k = 0; k < 3; ++k) {
    dissipated_[k] = c.dissipated[k];
    diss_pending_[k] = c.dissipation_pending[k];
  }
  outflow_ = c.outflow;
  kick_.reset();
  decomp_.reset();
  n_interior_ = -1;
  forward_pending_ = false;
  if (!c.decomposition.empty()) {
    d->restore_state(c.decomposition);
    decomp_ = std::move(d);
    n_interior_ = c.n_interior;
  }
  rebuild_requested_ = false;
  max_disp2_ = 0;
  wall_mask_ = 0;
  update_wall_mask();
  update_wall_candidates();  // a function of x_ref: identical to the saved run's
}

}  // namespace dem
}  // namespace hdz
