// FluidSolver::update_viscosity: the resolved shear rate of each cell and the mixture viscosity
// from the regularised Herschel-Bulkley law of the slurry (kernels/cfd/herschel_bulkley.hpp).
#include "src/cfd/fluid_solver.hpp"
#include "src/cfd/fluid_solver_detail.hpp"

namespace hdz::cfd {

using namespace detail;

void FluidSolver::update_viscosity() {
  Kokkos::Profiling::pushRegion("hdz::cfd::viscosity");
  const MacGrid g = g_;
  const FaceSet<> U = u_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const Field3<> a = alpha_, mu = mu_, gd = gdot_;
  const Flag3<> solid = solid_;
  const HerschelBulkley hb = prm_.slurry;
  const double mu_air = prm_.mu_air;
  for3(
      "hdz::cfd::viscosity", cell_policy(g), KOKKOS_LAMBDA(int i, int j, int k) {
        if (solid(i, j, k)) {
          mu(i, j, k) = 0.0;
          gd(i, j, k) = 0.0;
          return;
        }
        const int I[3] = {i, j, k};
        // gdot^2 = 2 D:D = 2 sum_d D_dd^2 + sum_{d<e} S_de^2, S_de = 2 D_de taken as the mean
        // of its square over the four edges around the cell.
        double g2 = 0.0;
        for (int d = 0; d < 3; ++d) {
          const double Ddd = face_gradient(g, U.c[d], M.c[d], d, d, i, j, k, 1.0);
          g2 += 2.0 * Ddd * Ddd;
        }
        for (int d = 0; d < 3; ++d)
          for (int e = d + 1; e < 3; ++e) {
            if (g.flat(d) && g.flat(e)) continue;
            double s2 = 0.0;
            for (int p = 0; p <= 1; ++p)
              for (int q = 0; q <= 1; ++q) {
                const double s = edge_shear(g, U, M, d, e, I, I[d] + p, I[e] + q, 1.0);
                s2 += s * s;
              }
            g2 += 0.25 * s2;
          }
        const double gdot = math::sqrt(g2);
        gd(i, j, k) = gdot;
        const double al = a(i, j, k);
        // Mixture viscosity: volume-fraction weighted, as interFoam's mixture.mu().
        mu(i, j, k) = al * apparent_viscosity(hb, gdot) + (1.0 - al) * mu_air;
      });
  visc_version_ = version_;
  ++mu_stamp_;
  Kokkos::Profiling::popRegion();
}

void FluidSolver::ensure_viscosity() {
  if (visc_version_ != version_) update_viscosity();
}

}  // namespace hdz::cfd
