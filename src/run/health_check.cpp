// The run's health check, see health_check.hpp. The healthy path is one reduction per phase (the
// grains: one number per grain; the fluid: one count per field and the stable step the next
// exchange uses anyway); the findings' details come from host copies, made only on a blow-up.
#include "src/run/health_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "kernels/dem/wall_geometry.hpp"

namespace hdz {

namespace {

// True for a finite number; written as x - x == 0 (false for inf and NaN), which needs no
// isfinite on the device.
KOKKOS_INLINE_FUNCTION bool health_finite(double x) { return x - x == 0.0; }

std::string fmt(const char* f, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, a);
  return buf;
}

// One entry of a finding's list, with how bad it is (the worst are named first).
struct Named {
  double badness;
  std::string text;
  std::int64_t gid;
  std::int64_t gid2;  // the partner of a pair (-1: none)
};

void fill_finding(HealthFinding& h, std::vector<Named>& v, int max_named) {
  std::stable_sort(v.begin(), v.end(), [](const Named& a, const Named& b) { return a.badness > b.badness; });
  h.count = static_cast<long long>(v.size());
  h.value = v.empty() ? 0.0 : v.front().badness;
  for (size_t k = 0; k < v.size() && static_cast<int>(k) < max_named; ++k) {
    h.what += (k == 0 ? ": " : ", ") + v[k].text;
    h.grains.push_back(v[k].gid);
    if (v[k].gid2 >= 0) h.grains.push_back(v[k].gid2);
  }
  if (static_cast<int>(v.size()) > max_named) h.what += ", ...";
}

// The grains' walls on the device and the set of those active now.
struct WallTable {
  Kokkos::View<dem::WallGeom*, MemSpace> geom;
  std::uint32_t mask = 0;
  explicit WallTable(const dem::DemSolver& dem) {
    const auto& ws = dem.params().walls;
    // Not initialised: on the host backend the mirror is the View itself and no kernel runs (on a
    // loaded CPU each parallel region's launch, not its work, is what a cheap check pays).
    geom = Kokkos::View<dem::WallGeom*, MemSpace>(
        Kokkos::ViewAllocateWithoutInitializing("hdz::health::walls"), ws.size());
    auto h = Kokkos::create_mirror_view(geom);
    for (size_t q = 0; q < ws.size(); ++q) {
      h(q) = ws[q].geom;
      if (dem.wall_active(static_cast<int>(q))) mask |= 1u << q;
    }
    Kokkos::deep_copy(geom, h);
  }
};

// The worst of each grain, in one reduction: the largest overlap / radius of its listed contacts
// (as the force kernel left them) and active walls (from the geometry now), +inf for a grain whose
// state is not finite or whose centre is behind a wall.
double grain_badness(const dem::DemSolver& dem, const WallTable& wt) {
  const auto& g = dem.grains();
  const auto& list = dem.neighbor_list();
  auto x = g.x, v = g.v, w = g.w, f = g.f, t = g.t;
  auto r = g.r;
  auto off = list.offsets;
  auto nb = list.neighbors;
  auto ov = list.overlap;
  auto walls = wt.geom;
  const std::uint32_t mask = wt.mask;
  const int nw = static_cast<int>(walls.extent(0));
  const int n_listed = list.n;
  double worst = 0.0;
  Kokkos::parallel_reduce(
      "hdz::health::grains", Kokkos::RangePolicy<ExecSpace>(0, g.n_owned),
      KOKKOS_LAMBDA(int i, double& a) {
        double s = 0.0;  // finite iff every component is (an overflowing sum is a blow-up too)
        for (int d = 0; d < 3; ++d) s += x(i, d) + v(i, d) + w(i, d) + f(i, d) + t(i, d);
        if (!health_finite(s)) {
          a = 1e308 * 10.0;  // +inf
          return;
        }
        double b = 0.0;
        if (i < n_listed)
          for (int k = off(i); k < off(i + 1); ++k)
            if (ov(k) > 0.0) b = math::fmax(b, ov(k) / math::fmin(r(i), r(nb(k))));
        for (int q = 0; q < nw; ++q) {
          if (!((mask >> q) & 1u)) continue;
          Vec3 en;
          const double dq = dem::wall_overlap(walls(q), load3(x, i), r(i), en);
          if (dq > r(i)) b = 1e308 * 10.0;  // the centre behind the wall: whatever the overlap bound
          if (dq > 0.0) b = math::fmax(b, dq / r(i));
        }
        a = math::fmax(a, b);
      },
      Kokkos::Max<double>(worst));
  return worst;
}

}  // namespace

std::array<int, 3> cell_of(const cfd::MacGrid& g, Vec3 x) {
  const double c[3] = {x.x, x.y, x.z};
  std::array<int, 3> ijk{};
  for (int d = 0; d < 3; ++d) {
    const double s = std::isfinite(c[d]) ? std::floor(c[d] / g.h[d]) : 0.0;
    ijk[d] = static_cast<int>(std::clamp(s, 0.0, static_cast<double>(g.n[d] - 1)));
  }
  return ijk;
}

std::string where(Vec3 x) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g, %.4g) m", x.x, x.y, x.z);
  return buf;
}

std::string HealthReport::message() const {
  char head[96];
  std::snprintf(head, sizeof head, "blow-up at step %lld (t = %.6g s): ", step, time);
  std::string s = head;
  for (size_t k = 0; k < findings.size(); ++k)
    s += (k ? "; " : "") + findings[k].check + ": " + findings[k].what;
  return s;
}

void check_grains(const HealthContext& c, std::vector<HealthFinding>& out) {
  const WallTable wt(c.dem);
  const double bound = c.limits.overlap_fraction;
  if (!(grain_badness(c.dem, wt) > bound)) return;

  // A blow-up: name the grains from host copies of the state.
  const auto& g = c.dem.grains();
  const auto& list = c.dem.neighbor_list();
  const auto& walls = c.dem.params().walls;
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), g.x);
  auto v = Kokkos::create_mirror_view_and_copy(HostSpace(), g.v);
  auto w = Kokkos::create_mirror_view_and_copy(HostSpace(), g.w);
  auto f = Kokkos::create_mirror_view_and_copy(HostSpace(), g.f);
  auto t = Kokkos::create_mirror_view_and_copy(HostSpace(), g.t);
  auto r = Kokkos::create_mirror_view_and_copy(HostSpace(), g.r);
  auto gid = Kokkos::create_mirror_view_and_copy(HostSpace(), g.gid);
  auto off = Kokkos::create_mirror_view_and_copy(HostSpace(), list.offsets);
  auto nb = Kokkos::create_mirror_view_and_copy(HostSpace(), list.neighbors);
  auto ov = Kokkos::create_mirror_view_and_copy(HostSpace(), list.overlap);
  std::vector<Named> bad_state, through, deep;
  const char* field_names[5] = {"position", "velocity", "angular velocity", "force", "torque"};
  for (int i = 0; i < g.n_owned; ++i) {
    const Vec3 xi{x(i, 0), x(i, 1), x(i, 2)};
    std::string which;
    for (int q = 0; q < 5; ++q) {
      const auto& a = q == 0 ? x : q == 1 ? v : q == 2 ? w : q == 3 ? f : t;
      bool fin = true;
      for (int d = 0; d < 3; ++d) fin = fin && std::isfinite(a(i, d));
      if (!fin) which += (which.empty() ? "" : ", ") + std::string(field_names[q]);
    }
    if (!which.empty()) {
      bad_state.push_back(
          {0.0, "grain " + std::to_string(gid(i)) + " (" + which + ") at " + where(xi), gid(i), -1});
      continue;
    }
    if (i < list.n)
      for (int k = off(i); k < off(i + 1); ++k) {
        const int j = nb(k);
        const double ratio = ov(k) / std::min(r(i), r(j));
        if (ov(k) > 0.0 && ratio > bound) {
          const Vec3 m{0.5 * (x(i, 0) + x(j, 0)), 0.5 * (x(i, 1) + x(j, 1)), 0.5 * (x(i, 2) + x(j, 2))};
          deep.push_back({ratio,
                          "grains " + std::to_string(gid(i)) + " and " + std::to_string(gid(j)) + " (" +
                              fmt("%.3g", ratio) + ") at " + where(m),
                          gid(i), gid(j)});
        }
      }
    for (size_t q = 0; q < walls.size(); ++q) {
      if (!c.dem.wall_active(static_cast<int>(q))) continue;
      Vec3 en;
      const double d = dem::wall_overlap(walls[q].geom, xi, r(i), en);
      if (d > r(i))
        through.push_back({d - r(i),
                           "grain " + std::to_string(gid(i)) + " through " + walls[q].name + " at " +
                               where(xi) + " (its centre " + fmt("%.3g", d - r(i)) + " m behind the wall)",
                           gid(i), -1});
      else if (d / r(i) > bound)
        deep.push_back({d / r(i),
                        "grain " + std::to_string(gid(i)) + " and wall " + walls[q].name + " (" +
                            fmt("%.3g", d / r(i)) + ") at " + where(xi),
                        gid(i), -1});
    }
  }
  const int mx = c.limits.max_named;
  if (!bad_state.empty()) {
    HealthFinding h;
    h.check = "grains.finite";
    h.what = std::to_string(bad_state.size()) + " grain(s) with a state that is not finite";
    fill_finding(h, bad_state, mx);
    out.push_back(h);
  }
  if (!through.empty()) {
    HealthFinding h;
    h.check = "grains.walls";
    h.what = std::to_string(through.size()) + " grain(s) through a wall";
    fill_finding(h, through, mx);
    out.push_back(h);
  }
  if (!deep.empty()) {
    HealthFinding h;
    h.check = "grains.overlap";
    h.bound = bound;
    h.what = std::to_string(deep.size()) + " contact(s) overlap more than " + fmt("%.3g", bound) +
             " of the smaller radius (run.blowup_overlap)";
    fill_finding(h, deep, mx);
    out.push_back(h);
  }
}

void check_fluid(const HealthContext& c, std::vector<HealthFinding>& out) {
  if (!c.fluid) return;
  const cfd::FluidSolver& fl = c.fluid->fluid();
  const auto& g = fl.grid();
  // pressure() has no const accessor; reading it changes nothing (no viscosity recomputed).
  const cfd::Field3<> views[5] = {fl.velocity(0), fl.velocity(1), fl.velocity(2),
                                  const_cast<cfd::FluidSolver&>(fl).pressure(), fl.alpha()};
  const char* names[5] = {"u_x", "u_y", "u_z", "pressure", "slurry fraction"};
  std::vector<Named> bad;
  for (int q = 0; q < 5; ++q) {
    const cfd::Field3<> a = views[q];
    int n_bad = 0;
    Kokkos::parallel_reduce(
        "hdz::health::fluid_finite",
        Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>(
            {0, 0, 0},
            {static_cast<long>(a.extent(0)), static_cast<long>(a.extent(1)), static_cast<long>(a.extent(2))}),
        KOKKOS_LAMBDA(int i, int j, int k, int& s) { s += health_finite(a(i, j, k)) ? 0 : 1; }, n_bad);
    if (n_bad == 0) continue;
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), a);
    for (int i = 0; i < static_cast<int>(h.extent(0)); ++i)
      for (int j = 0; j < static_cast<int>(h.extent(1)); ++j)
        for (int k = 0; k < static_cast<int>(h.extent(2)); ++k)
          if (!std::isfinite(h(i, j, k))) {
            const Vec3 xc{(i + 0.5) * g.h[0], (j + 0.5) * g.h[1], (k + 0.5) * g.h[2]};
            bad.push_back({0.0,
                           std::string(names[q]) + " of cell (" + std::to_string(i) + ", " +
                               std::to_string(j) + ", " + std::to_string(k) + ") at " + where(xc),
                           -1, -1});
          }
  }
  if (!bad.empty()) {
    HealthFinding h;
    h.check = "fluid.finite";
    h.what = std::to_string(bad.size()) + " value(s) of the fluid not finite";
    std::vector<Named> v = bad;
    fill_finding(h, v, c.limits.max_named);
    h.grains.clear();
    out.push_back(h);
    return;  // its stable step is meaningless
  }
  // The CFL: the next exchange's sub-steps, from the stable step the fluid allows now (the fluid
  // does not change between exchanges, and the exchange computes the same step).
  const int max_sub = c.fluid->params().max_substeps;
  const double dt_stable = fl.stable_dt();
  const double need = std::ceil(c.exchange_duration / dt_stable - 1e-9);
  if (!(need > max_sub)) return;
  // The cell of the largest face speed.
  double top = -1.0;
  int at[4] = {0, 0, 0, 0};
  for (int d = 0; d < 3; ++d) {
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), fl.velocity(d));
    for (int i = 0; i < static_cast<int>(h.extent(0)); ++i)
      for (int j = 0; j < static_cast<int>(h.extent(1)); ++j)
        for (int k = 0; k < static_cast<int>(h.extent(2)); ++k)
          if (std::fabs(h(i, j, k)) > top) {
            top = std::fabs(h(i, j, k));
            at[0] = d, at[1] = i, at[2] = j, at[3] = k;
          }
  }
  HealthFinding h;
  h.check = "fluid.cfl";
  h.value = need;
  h.bound = max_sub;
  h.count = 1;
  h.cells.push_back({std::min(at[1], g.n[0] - 1), std::min(at[2], g.n[1] - 1), std::min(at[3], g.n[2] - 1)});
  char buf[400];
  std::snprintf(
      buf, sizeof buf,
      "the next exchange (%.3g s) would need %.0f fluid sub-steps of the stable step %.3g s, more "
      "than the %d the sub-stepping allows: the largest speed is %.3g m/s (%s on face (%d, %d, %d), "
      "near %s)",
      c.exchange_duration, need, dt_stable, max_sub, top, names[at[0]], at[1], at[2], at[3],
      where({(at[1] + 0.5) * g.h[0], (at[2] + 0.5) * g.h[1], (at[3] + 0.5) * g.h[2]}).c_str());
  h.what = buf;
  out.push_back(h);
}

HealthCheck::HealthCheck(HealthLimits limits) : limits_(limits) {
  add(Phase::grains, "grains.state", check_grains);
  add(Phase::exchange, "fluid.state", check_fluid);
}

void HealthCheck::add(Phase phase, std::string name, Check check) {
  checks_.push_back({phase, std::move(name), std::move(check)});
}

std::vector<std::string> HealthCheck::names(Phase phase) const {
  std::vector<std::string> v;
  for (auto& c : checks_)
    if (c.phase == phase) v.push_back(c.name);
  return v;
}

HealthReport HealthCheck::run(Phase phase, const dem::DemSolver& dem, const coupling::CoupledFluid* fluid,
                              double exchange_duration, long long step) const {
  HealthReport rep;
  rep.step = step;
  rep.time = dem.time();
  const HealthContext ctx{dem, fluid, exchange_duration, limits_};
  for (auto& c : checks_)
    if (c.phase == phase) c.check(ctx, rep.findings);
  return rep;
}

void HealthCheck::require(Phase phase, const dem::DemSolver& dem, const coupling::CoupledFluid* fluid,
                          double exchange_duration, long long step) const {
  HealthReport rep = run(phase, dem, fluid, exchange_duration, step);
  if (ranks_) {
    // Which ranks found something, as bits of one sum (exact: each rank adds its own power of 2;
    // beyond 52 ranks the first 52 are named and the rest counted).
    double found[2] = {0, 0};
    if (!rep.ok()) {
      found[0] = rank_ < 52 ? std::ldexp(1.0, rank_) : 0;
      found[1] = 1;
    }
    ranks_->sum(found, 2);
    if (found[1] == 0) return;
    const auto bits = static_cast<std::uint64_t>(found[0]);
    std::string who;
    int first = -1;
    for (int r = 0; r < 52; ++r)
      if ((bits >> r) & 1u) {
        who += (who.empty() ? "" : ", ") + std::to_string(r);
        if (first < 0) first = r;
      }
    // The first finder's findings as text, to every rank (its bytes in one sum): rank 0, which
    // prints and records the run's end, names the grains even when they are another rank's.
    constexpr int kChars = 2048;
    std::vector<double> text(kChars, 0.0);
    if (rank_ == first) {
      std::string t;
      for (size_t k = 0; k < rep.findings.size(); ++k)
        t += (k ? "; " : "") + rep.findings[k].check + ": " + rep.findings[k].what;
      for (int k = 0; k < kChars - 1 && k < static_cast<int>(t.size()); ++k)
        text[k] = static_cast<unsigned char>(t[k]);
    }
    ranks_->sum(text.data(), kChars);
    if (!(found[1] == 1 && rank_ == first)) {
      std::string t;
      for (double c : text) {
        if (c == 0) break;
        t += static_cast<char>(static_cast<int>(c));
      }
      HealthFinding f;
      f.check = "ranks";
      f.what = "rank" + std::string(found[1] > 1 ? "s " : " ") + (who.empty() ? "beyond 51" : who) +
               " found a blow-up" +
               (first >= 0 && first != rank_ ? " (rank " + std::to_string(first) + ": " + t + ")" : "");
      f.count = static_cast<long long>(found[1]);
      rep.findings.push_back(std::move(f));
    }
    throw BlowUp(std::move(rep));
  }
  if (!rep.ok()) throw BlowUp(std::move(rep));
}

}  // namespace hdz
