// Unit tests of the fluid-force laws (kernels/coupling/fluid_forces.hpp) against their closed
// forms: hand-computed values, the Stokes limit of the Dallavalle/Di Felice drag, the peak of chi,
// the limits of C_vm, the potential-flow added mass, the apparent slurry viscosity.
#include <gtest/gtest.h>

#include <cmath>

#include "kernels/coupling/fluid_forces.hpp"

using namespace hdz;
using namespace hdz::coupling;

namespace {

/// SPEC §4 drag as printed, for comparison with the kernel's rewritten (division-free) form.
Vec3 spec_drag(Vec3 uf, Vec3 up, double eps, double rho, double mu, double r) {
  const Vec3 u = uf - up;
  const double m = norm(u);
  const double re = 2.0 * eps * rho * r * m / mu;
  const double cd = std::pow(0.63 + 4.8 / std::sqrt(re), 2);
  const double chi = 3.7 - 0.65 * std::exp(-std::pow(1.5 - std::log10(re), 2) / 2.0);
  return (0.5 * cd * M_PI * rho * r * r * m * std::pow(eps, 1.0 - chi)) * u;
}

/// The drag evaluated in a device kernel, to check that the law runs there as on the host.
Vec3 device_drag(Vec3 uf, Vec3 up, double eps, double rho, double mu, double r) {
  Kokkos::View<double[3], MemSpace> out("hdz::test::drag");
  Kokkos::parallel_for(
      "hdz::test::device_drag", Kokkos::RangePolicy<ExecSpace>(0, 1), KOKKOS_LAMBDA(int) {
        const Vec3 f = di_felice_drag(uf, up, eps, rho, mu, r);
        out(0) = f.x;
        out(1) = f.y;
        out(2) = f.z;
      });
  auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), out);
  return {h(0), h(1), h(2)};
}

}  // namespace

TEST(CouplingLaws, ReynoldsAndDallavalleHandValues) {
  // Re = 2 * 0.5 * 1000 * 1e-3 * 0.1 / 1e-3 = 100.
  EXPECT_NEAR(particle_reynolds(0.5, 1000.0, 1e-3, 0.1, 1e-3), 100.0, 1e-12);
  // (0.63 + 4.8/10)^2 = 1.11^2, (0.63 + 4.8)^2 = 5.43^2, (0.63 + 2.4)^2 = 3.03^2: round-off only.
  EXPECT_NEAR(dallavalle_cd(100.0), 1.2321, 1e-14);
  EXPECT_NEAR(dallavalle_cd(1.0), 29.4849, 1e-13);
  EXPECT_NEAR(dallavalle_cd(4.0), 9.1809, 1e-13);
}

TEST(CouplingLaws, DallavalleStokesLimitIs2304OverRe) {
  // Re C_d = (0.63 sqrt(Re) + 4.8)^2 -> 4.8^2 = 23.04 (not Stokes' 24: the correlation is 4% low
  // at creeping flow). At Re = 1e-8 the correction 2 * 0.63 * 1e-4 / 4.8 = 2.6e-5: tolerance 5e-5.
  const double re = 1e-8;
  EXPECT_NEAR(re * dallavalle_cd(re) / 23.04, 1.0, 5e-5);
  EXPECT_NEAR(dallavalle_cd(re) / (24.0 / re), 0.96, 5e-5);
  // Zero slip: finite drag coefficient beta = 5.76 pi mu r eps^-3.7 (round-off).
  const double mu = 2e-3, r = 3e-3, eps = 0.6;
  EXPECT_NEAR(di_felice_beta(eps, 1000.0, mu, r, 0.0), 5.76 * M_PI * mu * r * std::pow(eps, -3.7),
              1e-14 * 5.76 * M_PI * mu * r * std::pow(eps, -3.7));
  const Vec3 f0 = di_felice_drag(Vec3{1, 2, 3}, Vec3{1, 2, 3}, eps, 1000.0, mu, r);
  EXPECT_EQ(f0.x, 0.0);
  EXPECT_EQ(f0.y, 0.0);
  EXPECT_EQ(f0.z, 0.0);
}

TEST(CouplingLaws, ChiPeakSymmetryAndLimits) {
  // Minimum 3.7 - 0.65 = 3.05 at log10 Re = 1.5, symmetric in log10 Re about it.
  EXPECT_NEAR(di_felice_chi(std::pow(10.0, 1.5)), 3.05, 1e-14);
  const double one_decade = 3.7 - 0.65 * std::exp(-0.5);  // 3.305759...
  EXPECT_NEAR(di_felice_chi(std::pow(10.0, 0.5)), one_decade, 1e-13);
  EXPECT_NEAR(di_felice_chi(std::pow(10.0, 2.5)), one_decade, 1e-13);
  EXPECT_LT(di_felice_chi(std::pow(10.0, 1.45)), di_felice_chi(std::pow(10.0, 1.4)));
  EXPECT_LT(di_felice_chi(std::pow(10.0, 1.55)), di_felice_chi(std::pow(10.0, 1.6)));
  // Limits 3.7: exactly at Re = 0, within exp(-(1.5 + 8)^2/2) ~ 1e-20 at Re = 1e-8 and 1e12.
  EXPECT_EQ(di_felice_chi(0.0), 3.7);
  EXPECT_NEAR(di_felice_chi(1e-8), 3.7, 1e-15);
  EXPECT_NEAR(di_felice_chi(1e12), 3.7, 1e-15);
}

TEST(CouplingLaws, DiFeliceDragHandValueAndSpecForm) {
  // eps = 1, rho = 1000, r = 1 mm, |u| = 0.05 m/s, mu = 1e-3: Re = 100, C_d = 1.2321,
  // F = 0.5 * 1.2321 * pi * 1000 * 1e-6 * 0.05^2 = 4.8384463e-6 N along uf - up.
  const Vec3 f = di_felice_drag(Vec3{0, 0, 0.05}, Vec3{0, 0, 0}, 1.0, 1000.0, 1e-3, 1e-3);
  const double ref = 0.5 * 1.2321 * M_PI * 1000.0 * 1e-6 * 0.0025;
  EXPECT_NEAR(f.z, ref, 1e-14 * ref);
  EXPECT_EQ(f.x, 0.0);
  EXPECT_EQ(f.y, 0.0);
  // The division-free form equals the printed SPEC form at any eps, Re: round-off (1e-12
  // relative, a few pow/exp/log of O(1) arguments).
  const double eps_set[] = {0.35, 0.5, 0.8, 1.0};
  const double mu_set[] = {1e-3, 0.1, 10.0};
  for (double eps : eps_set)
    for (double mu : mu_set) {
      const Vec3 uf{0.3, -0.1, 0.02}, up{-0.2, 0.4, 0.5};
      const Vec3 a = di_felice_drag(uf, up, eps, 1600.0, mu, 4e-3);
      const Vec3 b = spec_drag(uf, up, eps, 1600.0, mu, 4e-3);
      const Vec3 d = device_drag(uf, up, eps, 1600.0, mu, 4e-3);
      EXPECT_NEAR(norm(a - b), 0.0, 1e-12 * norm(b)) << eps << " " << mu;
      EXPECT_NEAR(norm(a - d), 0.0, 1e-12 * norm(b)) << eps << " " << mu;
      EXPECT_GT(dot(a, uf - up), 0.0);  // the drag pulls the grain towards the fluid velocity
    }
}

TEST(CouplingLaws, Buoyancy) {
  const double V = 4.0 / 3.0 * M_PI * 1e-9;
  const Vec3 g{9.81 * std::sin(0.3), 0.0, -9.81 * std::cos(0.3)};
  const Vec3 fb = buoyancy(1600.0, V, g);
  EXPECT_NEAR(norm(fb + (1600.0 * V) * g), 0.0, 1e-16 * 1600.0 * V * 9.81);
  EXPECT_LT(dot(fb, g), 0.0);  // against gravity
}

TEST(CouplingLaws, VirtualMassCoefficientLimitsAndHandValue) {
  const double r = 2e-3;
  // u = 0: A_c = 0, C_vm = 2.1 - 0.132 / 0.12 = 1 (potential flow).
  EXPECT_NEAR(virtual_mass_coefficient(0.0, 3.0, r), 1.0, 1e-14);
  // a = 0: A_c -> infinity, C_vm -> 2.1.
  EXPECT_NEAR(virtual_mass_coefficient(0.5, 0.0, r), 2.1, 1e-14);
  // u = a = 0: the value of the u = 0 line.
  EXPECT_NEAR(virtual_mass_coefficient(0.0, 0.0, r), 1.0, 1e-14);
  // A_c = |u|^2 / (|a| 2 r) = 1 with |u| = 0.2, |a| = 10, 2 r = 4e-3: 2.1 - 0.132 / 1.12.
  EXPECT_NEAR(virtual_mass_coefficient(0.2, 10.0, r), 2.1 - 0.132 / 1.12, 1e-14);
  // Large A_c approaches 2.1 from below as 0.132 / A_c.
  const double Ac = 1e6;
  const double u = std::sqrt(Ac * 1.0 * 2 * r);
  EXPECT_NEAR(virtual_mass_coefficient(u, 1.0, r), 2.1 - 0.132 / (0.12 + Ac), 1e-14);
}

TEST(CouplingLaws, VirtualMassForceIsTheAddedMassOfASphere) {
  // A sphere accelerating from rest (u = 0) in fluid at rest: C_vm = 1, F = -rho V a / 2, the
  // classical added mass of a sphere (half the displaced mass), against the acceleration.
  const double rho = 1000.0, r = 1e-3, V = 4.0 / 3.0 * M_PI * r * r * r;
  const Vec3 a{2.0, 0.0, -1.0};
  const Vec3 f = virtual_mass_force(Vec3{0, 0, 0}, Vec3{0, 0, 0}, a, Vec3{0, 0, 0}, rho, V, r);
  EXPECT_NEAR(norm(f + (0.5 * rho * V) * a), 0.0, 1e-14 * rho * V * norm(a));
  // It depends on the relative acceleration only: the same fluid acceleration gives no force.
  const Vec3 g = virtual_mass_force(Vec3{0.1, 0, 0}, Vec3{0, 0, 0}, a, a, rho, V, r);
  EXPECT_EQ(norm(g), 0.0);
  // Hand value at A_c = 1 (|u| = 0.2, |a| = 10, 2 r = 4e-3): |F| = C_vm rho V |a| / 2.
  const Vec3 ap{0.0, 10.0, 0.0};
  const Vec3 h = virtual_mass_force(Vec3{0.2, 0, 0}, Vec3{0, 0, 0}, ap, Vec3{0, 0, 0}, rho,
                                    4.0 / 3.0 * M_PI * 8e-9, 2e-3);
  const double ref = (2.1 - 0.132 / 1.12) * rho * (4.0 / 3.0 * M_PI * 8e-9) * 10.0 / 2.0;
  EXPECT_NEAR(h.y, -ref, 1e-14 * ref);
}

TEST(CouplingLaws, ViscousForceAndSlurryViscosity) {
  const Vec3 div_tau{100.0, -20.0, 3.0};
  const double V = 1e-6;
  const Vec3 f = viscous_force(div_tau, V);
  EXPECT_NEAR(norm(f + V * div_tau), 0.0, 1e-18);
  // Shear rate |u| / (2 r).
  EXPECT_NEAR(grain_shear_rate(0.1, 4e-3), 12.5, 1e-13);
  // The drag's shear rate: the grain's own, the cell's, or both in quadrature (12.5, 30 -> 32.5).
  EXPECT_NEAR(drag_shear_rate(DragShearRate::slip, 0.1, 4e-3, 30.0), 12.5, 1e-13);
  EXPECT_EQ(drag_shear_rate(DragShearRate::cell, 0.1, 4e-3, 30.0), 30.0);
  EXPECT_NEAR(drag_shear_rate(DragShearRate::combined, 0.1, 4e-3, 30.0), 32.5, 1e-12);
  EXPECT_NEAR(drag_shear_rate(DragShearRate::combined, 0.1, 4e-3, 0.0), 12.5, 1e-13);  // resting fluid
  // The fluid solver's capped Herschel–Bulkley law, SPEC §3 values: at 10 1/s
  // mu = (180 + 90 * 10^0.34) / 10 (far above the cap's shear rate 0.011 1/s).
  cfd::HerschelBulkley hb;
  EXPECT_NEAR(slurry_viscosity(hb, 10.0), (180.0 + 90.0 * std::pow(10.0, 0.34)) / 10.0, 1e-12);
  EXPECT_EQ(slurry_viscosity(hb, 1e-5), hb.mu_max);  // below the cap: rho nu0
  hb.reg = cfd::Regularization::papanastasiou;
  for (double g : {1e-4, 0.1, 10.0}) EXPECT_EQ(slurry_viscosity(hb, g), cfd::apparent_viscosity(hb, g));
}
