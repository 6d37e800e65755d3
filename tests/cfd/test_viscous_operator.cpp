// The two-pass viscous operator (stresses stored once per cell and edge, then differenced at
// the faces) against the face-by-face reference form of the same discretisation, on grids that
// exercise every boundary rule: no-slip walls, a solid block, an open top, a moving lid,
// periodic axes and a flat (one periodic cell) axis. Both are linear maps of the same
// stencil; they differ only in the summation order of the edge viscosity, so they must agree to
// round-off (relative 1e-12 of the largest term), with and without the lid's boundary values.
// And the operator itself against a manufactured solution: closed-form velocity and viscosity
// fields (variable viscosity, every cross term d_e(mu d_d u_e) nonzero), the exact div(2 mu D(u))
// against the discrete one at second order between two grids.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>

#include "kernels/cfd/viscous_stress.hpp"
#include "src/cfd/fluid_solver.hpp"

using namespace hdz::cfd;

namespace {

void fill_random(FluidSolver& s, const FaceSet<>& x, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int d = 0; d < 3; ++d) {
    auto h = Kokkos::create_mirror_view(x.c[d]);
    for (std::size_t i = 0; i < h.extent(0); ++i)
      for (std::size_t j = 0; j < h.extent(1); ++j)
        for (std::size_t k = 0; k < h.extent(2); ++k) h(i, j, k) = u(rng);
    Kokkos::deep_copy(x.c[d], h);
  }
  // A viscosity field with large contrasts (the capped slurry against air).
  auto mh = Kokkos::create_mirror_view(s.viscosity());
  std::uniform_real_distribution<double> lg(-5.0, 4.0);
  for (std::size_t i = 0; i < mh.extent(0); ++i)
    for (std::size_t j = 0; j < mh.extent(1); ++j)
      for (std::size_t k = 0; k < mh.extent(2); ++k) mh(i, j, k) = std::pow(10.0, lg(rng));
  Kokkos::deep_copy(s.viscosity(), mh);
}

FaceSet<> make_faces(const MacGrid& g, const char* name) {
  FaceSet<> f;
  for (int d = 0; d < 3; ++d)
    f.c[d] = Field3<>(std::string(name), g.nface(d, 0), g.nface(d, 1), g.nface(d, 2));
  return f;
}

void compare(const FluidParams& p, unsigned seed) {
  FluidSolver s(p);
  s.fill_slurry();
  const MacGrid& g = s.grid();
  FaceSet<> x = make_faces(g, "x"), y1 = make_faces(g, "y1"), y2 = make_faces(g, "y2");
  fill_random(s, x, seed);
  s.update_edge_viscosity();
  for (double bc : {0.0, 1.0}) {
    const double dt = 1e-3;
    s.apply_viscous(x, y1, dt, bc);
    s.apply_viscous_facewise(x, y2, dt, bc);
    double scale = 0.0, err = 0.0;
    for (int d = 0; d < 3; ++d) {
      auto a = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y1.c[d]);
      auto b = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y2.c[d]);
      for (std::size_t i = 0; i < a.extent(0); ++i)
        for (std::size_t j = 0; j < a.extent(1); ++j)
          for (std::size_t k = 0; k < a.extent(2); ++k) {
            scale = std::max(scale, std::fabs(b(i, j, k)));
            err = std::max(err, std::fabs(a(i, j, k) - b(i, j, k)));
          }
    }
    ASSERT_GT(scale, 0.0);
    EXPECT_LE(err, 1e-12 * scale) << "bc = " << bc << ", largest term " << scale;
  }
}

// The viscous preconditioner's operator for component D is the same-component block of the
// viscous operator: applied to a vector that is nonzero on the unknown faces of D alone, the two
// agree on those faces to round-off (the cross terms only couple D to the other components).
void compare_preconditioner_block(const FluidParams& p, unsigned seed) {
  FluidSolver s(p);
  s.fill_slurry();
  const MacGrid& g = s.grid();
  FaceSet<> x = make_faces(g, "x"), y = make_faces(g, "y");
  fill_random(s, x, seed);
  s.update_edge_viscosity();
  const double dt = 1e-3;
  s.build_viscous_preconditioner(dt);
  for (int D = 0; D < 3; ++D) {
    FaceSet<> xd = make_faces(g, "xd");
    auto m = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.face_mask(D));
    auto xh = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x.c[D]);
    auto xdh = Kokkos::create_mirror_view(xd.c[D]);
    int unknowns = 0;
    for (std::size_t i = 0; i < m.extent(0); ++i)
      for (std::size_t j = 0; j < m.extent(1); ++j)
        for (std::size_t k = 0; k < m.extent(2); ++k) {
          const bool u = m(i, j, k) == face_unknown;
          unknowns += u;
          xdh(i, j, k) = u ? xh(i, j, k) : 0.0;
        }
    if (unknowns == 0) continue;  // a component that is not solved for
    Kokkos::deep_copy(xd.c[D], xdh);
    s.apply_viscous(xd, y, dt, 0.0);
    Field3<> yp("yp", g.nface(D, 0), g.nface(D, 1), g.nface(D, 2));
    s.apply_viscous_preconditioner_operator(D, xd.c[D], yp);
    auto a = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y.c[D]);
    auto b = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), yp);
    double scale = 0.0, err = 0.0;
    for (std::size_t i = 0; i < a.extent(0); ++i)
      for (std::size_t j = 0; j < a.extent(1); ++j)
        for (std::size_t k = 0; k < a.extent(2); ++k) {
          if (m(i, j, k) != face_unknown) {
            EXPECT_EQ(b(i, j, k), 0.0);  // the preconditioner leaves the other faces at zero
            continue;
          }
          scale = std::max(scale, std::fabs(a(i, j, k)));
          err = std::max(err, std::fabs(a(i, j, k) - b(i, j, k)));
        }
    ASSERT_GT(scale, 0.0);
    EXPECT_LE(err, 1e-12 * scale) << "component " << D << ", largest term " << scale;
  }
}

// The grids of the tests below, each exercising some of the boundary rules.
FluidParams walls_solid_open_top() {
  FluidParams p;
  p.n[0] = 12;
  p.n[1] = 5;
  p.n[2] = 7;
  p.length[0] = 1.2;
  p.length[1] = 0.4;
  p.length[2] = 0.6;
  p.solids.push_back(Box{{0.7, -1.0, -1.0}, {0.9, 1.0, 0.3}});
  return p;
}

FluidParams lid_periodic_x() {
  FluidParams p;
  p.n[0] = 8;
  p.n[1] = 4;
  p.n[2] = 6;
  p.periodic_x = true;
  p.top_open = false;
  p.lid_velocity[0] = 1.0;
  p.lid_velocity[1] = 0.5;
  return p;
}

FluidParams flat_axis() {
  FluidParams p;  // 2-D: one periodic cell across y, gravity in the plane
  p.n[0] = 10;
  p.n[1] = 1;
  p.n[2] = 6;
  p.periodic_y = true;
  p.solids.push_back(Box{{0.5, -1.0, -1.0}, {0.6, 1.0, 0.5}});
  return p;
}

// The manufactured fields on the unit cube (m x m x m/2 cells: the fields vary slowly along z),
// periodic in x and y, walls at z = 0 and 1 (none of
// them has a symmetry that would cancel a term):
//   u = sin(2 pi x + 0.4) cos(2 pi y) cos(1.3 z), v = cos(2 pi x) sin(2 pi y + 0.7) (1 + z^2),
//   w = cos(2 pi x + 0.2) cos(2 pi y - 0.5) sin(2.1 z + 0.3),
//   mu = exp(0.8 sin(2 pi x) cos(2 pi y + 0.3) + 0.5 z)   (a contrast of about 8 across the box).
double mms_velocity(int d, double x, double y, double z) {
  const double tp = 2.0 * M_PI;
  if (d == 0) return std::sin(tp * x + 0.4) * std::cos(tp * y) * std::cos(1.3 * z);
  if (d == 1) return std::cos(tp * x) * std::sin(tp * y + 0.7) * (1.0 + z * z);
  return std::cos(tp * x + 0.2) * std::cos(tp * y - 0.5) * std::sin(2.1 * z + 0.3);
}
double mms_viscosity(double x, double y, double z) {
  return std::exp(0.8 * std::sin(2.0 * M_PI * x) * std::cos(2.0 * M_PI * y + 0.3) + 0.5 * z);
}

// d/dx_e of f at p by the fourth-order central difference with step 1e-3: its error (~1e-12
// times the fifth derivative, ~1e-10 after nesting, with round-off ~1e-13 / 1e-3) is far below the
// discretisation error checked (~1e-3 of the largest term).
template <class F>
double ddx(const F& f, int e, const double* p) {
  const double dl = 1e-3;
  double q[4][3];
  const double off[4] = {-2 * dl, -dl, dl, 2 * dl};
  for (int s = 0; s < 4; ++s)
    for (int c = 0; c < 3; ++c) q[s][c] = p[c] + (c == e ? off[s] : 0.0);
  return (f(q[0]) - 8.0 * f(q[1]) + 8.0 * f(q[2]) - f(q[3])) / (12.0 * dl);
}

// The exact sum_e d_e (mu (d_e u_d + d_d u_e)) at p.
double mms_divergence(int d, const double* p) {
  double s = 0.0;
  for (int e = 0; e < 3; ++e) {
    auto flux = [d, e](const double* q) {
      auto ud = [d](const double* r) { return mms_velocity(d, r[0], r[1], r[2]); };
      auto ue = [e](const double* r) { return mms_velocity(e, r[0], r[1], r[2]); };
      return mms_viscosity(q[0], q[1], q[2]) * (ddx(ud, e, q) + ddx(ue, d, q));
    };
    s += ddx(flux, e, p);
  }
  return s;
}

// max over the faces of component d at least two cells from the walls of
// |A u - (-div 2 mu D u)| / max |div 2 mu D u|, on an m x m x m/2 grid (dt = 1e300: the rho/dt u term of
// the operator is below 1e-290). Faces near the walls are left out: there the stencil reads the
// wall's mirror ghosts, a first-order boundary closure (its error is O(h) in the operator, as for
// any cell-centred ghost, and does not limit the solution's order).
std::array<double, 3> mms_error(int m) {
  FluidParams p;
  p.n[0] = p.n[1] = m;
  p.n[2] = m / 2;
  p.length[0] = p.length[1] = p.length[2] = 1.0;
  p.periodic_x = p.periodic_y = true;
  p.top_open = false;
  FluidSolver s(p);
  s.fill_slurry();
  const MacGrid& g = s.grid();
  {
    auto mh = Kokkos::create_mirror_view(s.viscosity());
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j)
        for (int k = 0; k < m / 2; ++k)
          mh(i, j, k) = mms_viscosity((i + 0.5) * g.h[0], (j + 0.5) * g.h[1], (k + 0.5) * g.h[2]);
    Kokkos::deep_copy(s.viscosity(), mh);
  }
  s.update_edge_viscosity();
  FaceSet<> x = make_faces(g, "x"), y = make_faces(g, "y");
  auto face_centre = [&](int d, std::size_t i, std::size_t j, std::size_t k, double* c) {
    const std::size_t I[3] = {i, j, k};
    for (int e = 0; e < 3; ++e) c[e] = (I[e] + (e == d ? 0.0 : 0.5)) * g.h[e];
  };
  for (int d = 0; d < 3; ++d) {
    auto h = Kokkos::create_mirror_view(x.c[d]);
    for (std::size_t i = 0; i < h.extent(0); ++i)
      for (std::size_t j = 0; j < h.extent(1); ++j)
        for (std::size_t k = 0; k < h.extent(2); ++k) {
          double c[3];
          face_centre(d, i, j, k, c);
          h(i, j, k) = mms_velocity(d, c[0], c[1], c[2]);
        }
    Kokkos::deep_copy(x.c[d], h);
  }
  s.apply_viscous(x, y, 1e300, 0.0);
  std::array<double, 3> err{};
  for (int d = 0; d < 3; ++d) {
    auto a = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y.c[d]);
    double scale = 0.0, e = 0.0;
    int checked = 0;
    for (std::size_t i = 0; i < a.extent(0); ++i)
      for (std::size_t j = 0; j < a.extent(1); ++j)
        for (std::size_t k = 0; k < a.extent(2); ++k) {
          double c[3];
          face_centre(d, i, j, k, c);
          if (c[2] < 2.0 * g.h[2] - 1e-12 || c[2] > 1.0 - 2.0 * g.h[2] + 1e-12) continue;
          const double ex = mms_divergence(d, c);
          scale = std::max(scale, std::fabs(ex));
          e = std::max(e, std::fabs(a(i, j, k) + ex));
          ++checked;
        }
    EXPECT_GT(checked, m * m * (m / 2 - 5)) << "component " << d;
    err[d] = e / scale;
  }
  return err;
}

}  // namespace

// Second order: from 20 x 20 x 10 to 40 x 40 x 20 cells the error of every component falls by
// about 4. Measured: 2.96e-2 / 2.19e-2 / 2.48e-2 -> 7.81e-3 / 5.70e-3 / 6.57e-3 (u, v, w), orders
// 1.92 / 1.95 / 1.92 (1.93-1.99 from 32^3 to 64^3: at 20 cells per wavelength the h^4 term still
// shows). The bounds: an order above 1.85, and the fine grid's error within 10 % of the measured
// 7.81e-3 (a stencil that loses a cross term or evaluates the edge viscosity off its edge breaks
// both).
TEST(CfdViscousOperator, VariableViscosityManufacturedSolutionAtSecondOrder) {
  const auto c = mms_error(20), f = mms_error(40);
  for (int d = 0; d < 3; ++d) {
    const double order = std::log2(c[d] / f[d]);
    std::printf(
        "[viscous MMS] component %d: relative error %.3e (20^2 x 10) -> %.3e (40^2 x 20), order %.2f\n", d,
        c[d], f[d], order);
    EXPECT_GT(order, 1.85) << "component " << d;
    EXPECT_LT(f[d], 8.6e-3) << "component " << d;
  }
}

TEST(CfdViscousOperator, PreconditionerIsTheSameComponentBlock) {
  compare_preconditioner_block(walls_solid_open_top(), 11);
  compare_preconditioner_block(lid_periodic_x(), 12);
  compare_preconditioner_block(flat_axis(), 13);
}

TEST(CfdViscousOperator, TwoPassEqualsFacewiseWithWallsSolidAndOpenTop) {
  compare(walls_solid_open_top(), 1);
}

TEST(CfdViscousOperator, TwoPassEqualsFacewiseWithLidAndPeriodicX) { compare(lid_periodic_x(), 2); }

TEST(CfdViscousOperator, TwoPassEqualsFacewiseOnAFlatAxis) { compare(flat_axis(), 3); }

TEST(CfdViscousOperator, TwoPassEqualsFacewiseFullyPeriodicPlane) {
  FluidParams p;  // the Poiseuille set-up: periodic x and y, walls at z = 0 and a lid at rest
  p.n[0] = 1;
  p.n[1] = 1;
  p.n[2] = 16;
  p.periodic_x = p.periodic_y = true;
  p.top_open = false;
  p.gravity[0] = 1.0;
  p.gravity[1] = 0.0;
  p.gravity[2] = 0.0;
  compare(p, 4);
}

// --- Two speed-ups that must leave every double as it was -------------------------------------

// update_viscosity forms each edge's shear rate once and each cell reads its four per family; the
// reference here is the per-cell form it replaced: every cell calls edge_shear for its twelve
// edges. The same doubles are required (EXPECT_EQ), on grids with walls, a solid, the open top, a
// lid, periodic axes (whose last edge wraps onto the first) and a flat axis.
void compare_shear_rate(const FluidParams& p, unsigned seed) {
  FluidSolver s(p);
  s.fill_slurry();
  const MacGrid g = s.grid();
  {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int d = 0; d < 3; ++d) {
      auto h = Kokkos::create_mirror_view(s.velocity(d));
      for (std::size_t i = 0; i < h.extent(0); ++i)
        for (std::size_t j = 0; j < h.extent(1); ++j)
          for (std::size_t k = 0; k < h.extent(2); ++k) h(i, j, k) = u(rng);
      Kokkos::deep_copy(s.velocity(d), h);
    }
  }
  s.update_viscosity();
  const MaskSet M{{s.face_mask(0), s.face_mask(1), s.face_mask(2)}};
  FaceSet<> U;
  for (int d = 0; d < 3; ++d) U.c[d] = std::as_const(s).velocity(d);
  Field3<> ref("reference_shear_rate", g.n[0], g.n[1], g.n[2]);
  const Flag3<> solid = s.solid();
  Kokkos::parallel_for(
      "test::shear_rate_per_cell",
      Kokkos::MDRangePolicy<hdz::ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {g.n[0], g.n[1], g.n[2]}),
      KOKKOS_LAMBDA(int i, int j, int k) {
        if (solid(i, j, k)) {
          ref(i, j, k) = 0.0;
          return;
        }
        const int I[3] = {i, j, k};
        double g2 = 0.0;
        for (int d = 0; d < 3; ++d) {
          const double Ddd = face_gradient(g, U.c[d], M.c[d], d, d, i, j, k, 1.0);
          g2 += 2.0 * Ddd * Ddd;
        }
        for (int d = 0; d < 3; ++d)
          for (int e = d + 1; e < 3; ++e) {
            if (g.flat(d) && g.flat(e)) continue;
            double s2 = 0.0;
            for (int a = 0; a <= 1; ++a)
              for (int b = 0; b <= 1; ++b) {
                const double sh = edge_shear(g, U, M, d, e, I, I[d] + a, I[e] + b, 1.0);
                s2 += sh * sh;
              }
            g2 += 0.25 * s2;
          }
        ref(i, j, k) = hdz::math::sqrt(g2);
      });
  auto got = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), std::as_const(s).shear_rate());
  auto want = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), ref);
  int cells = 0, nonzero = 0;
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k) {
        ++cells;
        nonzero += want(i, j, k) > 0.0;
        EXPECT_EQ(got(i, j, k), want(i, j, k)) << "cell " << i << " " << j << " " << k;
      }
  EXPECT_GT(nonzero, cells / 2);  // the comparison is not of zeros
}

TEST(CfdViscosity, EdgeShearFormedOnceGivesTheSameShearRateAsPerCell) {
  compare_shear_rate(walls_solid_open_top(), 21);
  compare_shear_rate(lid_periodic_x(), 22);
  compare_shear_rate(flat_axis(), 23);
  FluidParams p = lid_periodic_x();  // periodic in x and y: both wraps
  p.periodic_y = true;
  compare_shear_rate(p, 24);
}

// The viscous CG reads the operator's mass term from the values viscous_solve stored in the pass
// that forms the right-hand side; apply_viscous forms it per face. After a solve, the two applies
// must give the same doubles. A different step must change the result, so the term is not zero.
void compare_cached_mass_term(const FluidParams& p, unsigned seed) {
  FluidSolver s(p);
  s.fill_slurry();
  const MacGrid& g = s.grid();
  FaceSet<> x = make_faces(g, "x"), y1 = make_faces(g, "y1"), y2 = make_faces(g, "y2"),
            y3 = make_faces(g, "y3");
  fill_random(s, x, seed);
  s.update_edge_viscosity();
  const double dt = 1e-3;
  s.viscous_solve(dt);
  for (double bc : {0.0, 1.0}) {
    s.apply_viscous(x, y1, dt, bc);
    s.apply_viscous_cached(x, y2, bc);
    s.apply_viscous(x, y3, 2.0 * dt, bc);
    double differs = 0.0;
    for (int d = 0; d < 3; ++d) {
      auto a = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y1.c[d]);
      auto b = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y2.c[d]);
      auto c = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y3.c[d]);
      for (std::size_t i = 0; i < a.extent(0); ++i)
        for (std::size_t j = 0; j < a.extent(1); ++j)
          for (std::size_t k = 0; k < a.extent(2); ++k) {
            EXPECT_EQ(a(i, j, k), b(i, j, k))
                << "bc " << bc << " component " << d << " face " << i << " " << j << " " << k;
            differs = std::max(differs, std::fabs(a(i, j, k) - c(i, j, k)));
          }
    }
    EXPECT_GT(differs, 0.0) << "the mass term should depend on the step";
  }
}

TEST(CfdViscousOperator, CachedMassTermGivesTheSameOperator) {
  compare_cached_mass_term(walls_solid_open_top(), 31);
  compare_cached_mass_term(lid_periodic_x(), 32);
  compare_cached_mass_term(flat_axis(), 33);
}
