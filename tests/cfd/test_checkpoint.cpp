// Checkpoint save/restore of the fluid state: a restored run continues bit for bit (through
// host arrays and through the HDF5 file), and the field/XDMF writer produces readable output.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "src/cfd/fluid_output.hpp"
#include "tests/cfd/fluid_scenes.hpp"

using namespace hdz::cfd;

namespace {

FluidParams small_scene() {
  FluidParams p;
  p.n[0] = 24;
  p.n[1] = 2;
  p.n[2] = 10;
  p.length[0] = 1.6;
  p.length[1] = 0.1;
  p.length[2] = 0.6;
  p.set_capped_cap_from_nu0(10.0);
  p.dt_fixed = 5e-4;
  p.solids.push_back(Box{{1.2, -1.0, -1.0}, {1.26, 1.0, 0.12}});  // a barrier block
  return p;
}

void start(FluidSolver& s) { test_scenes::fill_slurry_column(s); }

// Largest |u_a - u_b| over the cell-centred velocities, and the largest |u_b|.
void speed_difference(const FluidSolver& a, const FluidSolver& b, double& dmax, double& umax) {
  for (int d = 0; d < 3; ++d) {
    const auto va = a.host_cell_field(a.velocity(d)), vb = b.host_cell_field(b.velocity(d));
    for (std::size_t q = 0; q < va.size(); ++q) {
      umax = std::max(umax, std::fabs(vb[q]));
      dmax = std::max(dmax, std::fabs(va[q] - vb[q]));
    }
  }
}

bool same(const FluidState& a, const FluidState& b) {
  bool ok = a.time == b.time && a.step == b.step && a.alpha == b.alpha && a.p == b.p;
  for (int d = 0; d < 3; ++d) ok = ok && a.u[d] == b.u[d] && a.visc_inc[d] == b.visc_inc[d];
  return ok && a.visc_inc_dt == b.visc_inc_dt;
}

}  // namespace

TEST(CfdCheckpoint, RestoredRunIsBitIdentical) {
  FluidSolver a(small_scene());
  start(a);
  for (int n = 0; n < 5; ++n) a.step(a.stable_dt());
  const FluidState mid = a.save_state();
  const std::string path = "hdz_cfd_checkpoint_test.h5";
  {
    hdz::io::H5File f(path, hdz::io::H5File::Mode::create);
    save_checkpoint(f, a, "/checkpoint/fluid");
    f.close();
  }
  for (int n = 0; n < 5; ++n) a.step(a.stable_dt());
  const FluidState end_a = a.save_state();

  FluidSolver b(small_scene());  // through host arrays
  b.restore_state(mid);
  for (int n = 0; n < 5; ++n) b.step(b.stable_dt());
  EXPECT_TRUE(same(end_a, b.save_state()));

  FluidSolver c(small_scene());  // through the HDF5 file
  {
    hdz::io::H5File f(path, hdz::io::H5File::Mode::read);
    load_checkpoint(f, c, "/checkpoint/fluid");
  }
  for (int n = 0; n < 5; ++n) c.step(c.stable_dt());
  EXPECT_TRUE(same(end_a, c.save_state()));
  std::remove(path.c_str());
}

TEST(CfdCheckpoint, FieldsAndXdmf) {
  FluidSolver s(small_scene());
  start(s);
  s.step(5e-4);
  const std::string h5 = "hdz_cfd_fields_test.h5", xmf = "hdz_cfd_fields_test.xmf";
  std::vector<FieldSnapshot> snaps;
  {
    hdz::io::H5File f(h5, hdz::io::H5File::Mode::create);
    snaps.push_back(write_fields(f, s, "/fluid/fields/000001"));
    f.close();
  }
  write_xdmf(xmf, h5, s.grid(), snaps);
  hdz::io::H5File f(h5, hdz::io::H5File::Mode::read);
  const auto dims = f.dims("/fluid/fields/000001/alpha");
  ASSERT_EQ(dims.size(), 3u);
  EXPECT_EQ(dims[0], 10u);  // z slowest
  EXPECT_EQ(dims[2], 24u);  // x fastest
  const auto a = f.read_doubles("/fluid/fields/000001/alpha");
  // x fastest: the first cell row at the bed starts inside the column (x < 0.4 m).
  EXPECT_DOUBLE_EQ(a[0], 1.0);
  EXPECT_DOUBLE_EQ(a[23], 0.0);
  std::ifstream x(xmf);
  std::string text((std::istreambuf_iterator<char>(x)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("3DCoRectMesh"), std::string::npos);
  EXPECT_NE(text.find(h5 + ":/fluid/fields/000001/u_x"), std::string::npos);
  std::remove(h5.c_str());
  std::remove(xmf.c_str());
}

TEST(CfdViscousWarmStart, SameFlowInFewerIterations) {
  // The viscous CG started from u* plus the last step's increment solves the same system to the
  // same tolerance: after 20 steps of the slurry column collapsing against the barrier (the
  // viscosity at its cap in the unyielded core) the two runs differ only by the solver's error,
  // which shrinks with the tolerance: at most 1e-4 of the largest speed at rtol = 1e-6 (the
  // default) and 1e-6 of it at rtol = 1e-8. And the warm solves take fewer iterations.
  for (const double rtol : {1e-6, 1e-8}) {
    FluidParams pw = small_scene(), pc = small_scene();
    pw.viscous_rtol = pc.viscous_rtol = rtol;
    pw.viscous_warm_start = true;
    pc.viscous_warm_start = false;
    FluidSolver w(pw), c(pc);
    start(w);
    start(c);
    long long iw = 0, ic = 0;
    for (int n = 0; n < 20; ++n) {
      iw += w.step(5e-4).viscous_iterations;
      ic += c.step(5e-4).viscous_iterations;
    }
    double umax = 0.0, dmax = 0.0;
    speed_difference(w, c, dmax, umax);
    EXPECT_GT(umax, 0.03);  // the column is moving
    EXPECT_LE(dmax, 100.0 * rtol * umax) << rtol;
    EXPECT_LT(iw, ic) << rtol;
    std::printf(
        "rtol %.0e: viscous CG iterations over 20 steps: warm %lld, cold %lld; max |du| / max |u| = %.2e\n",
        rtol, iw, ic, dmax / umax);
  }
}

TEST(CfdViscousMultigrid, ConvergesToTheSameFlowInFewerIterations) {
  // The viscous CG preconditioned by the per-component V-cycles solves the same system as the
  // Jacobi-preconditioned one. After 20 steps of the collapsing column (nu0 dt / h^2 = 1.1 in the
  // capped core) against a reference solved to rtol 1e-11 (Jacobi): the multigrid runs' error
  // is the solver's, so it shrinks with the tolerance (by more than 30 from 1e-6 to 1e-8, the
  // tolerance's factor 100 less the slack of the stopping test; measured 430) and is at most
  // 1e-5 of the largest speed at 1e-8 (measured 1.3e-6); and they take fewer iterations than
  // Jacobi at the same tolerance.
  FluidParams pr = small_scene();
  pr.viscous_rtol = 1e-11;
  pr.viscous_multigrid = false;
  FluidSolver ref(pr);
  start(ref);
  for (int n = 0; n < 20; ++n) ref.step(5e-4);
  double err[2] = {0.0, 0.0}, umax = 0.0;
  for (int t = 0; t < 2; ++t) {
    const double rtol = t == 0 ? 1e-6 : 1e-8;
    FluidParams pm = small_scene(), pj = small_scene();
    pm.viscous_rtol = pj.viscous_rtol = rtol;
    pm.viscous_multigrid = true;
    pj.viscous_multigrid = false;
    FluidSolver m(pm), j(pj);
    start(m);
    start(j);
    long long im = 0, ij = 0;
    for (int n = 0; n < 20; ++n) {
      im += m.step(5e-4).viscous_iterations;
      ij += j.step(5e-4).viscous_iterations;
    }
    speed_difference(m, ref, err[t], umax);
    EXPECT_LT(im, ij) << rtol;
    std::printf("rtol %.0e: viscous CG iterations over 20 steps: multigrid %lld, Jacobi %lld\n", rtol, im,
                ij);
  }
  std::printf("multigrid against the rtol 1e-11 reference: max |du| / max |u| = %.2e (1e-6), %.2e (1e-8)\n",
              err[0] / umax, err[1] / umax);
  EXPECT_GT(umax, 0.03);  // the column is moving
  EXPECT_LT(err[1], err[0] / 30.0);
  EXPECT_LE(err[1], 1e-5 * umax);
}
