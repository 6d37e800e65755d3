// The two-pass viscous operator (stresses stored once per cell and edge, then differenced at
// the faces) against the face-by-face reference form of the same discretisation, on grids that
// exercise every boundary rule: no-slip walls, a solid block, an open top, a moving lid,
// periodic axes and a flat (one periodic cell) axis. Both are linear maps of the same
// stencil; they differ only in the summation order of the edge viscosity, so they must agree to
// round-off (relative 1e-12 of the largest term), with and without the lid's boundary values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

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

}  // namespace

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
