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
  // The shear rate of every edge once (the interior ones by the plain difference, which is what
  // edge_shear gives there), then each cell the mean square of its four per family: the same
  // doubles as calling edge_shear from every cell, which formed each edge four times.
  std::vector<Field3<>> written;  // their halos, exchanged together
  for (int f = 0; f < 3; ++f) {
    int d, e, t;
    edge_axes(f, d, e, t);
    if (g.flat(d) && g.flat(e)) continue;
    const Field3<> se = shear_edge_[f];
    written.push_back(se);
    const Flag3<> inner = edge_inner_[f];
    const Field3<> qd = U.c[d], qe = U.c[e];
    const double ihd = 1.0 / g.h[d], ihe = 1.0 / g.h[e];
    const int dx = d == 0, dy = d == 1, dz = d == 2, ex = e == 0, ey = e == 1, ez = e == 2;
    for3(
        "hdz::cfd::viscosity_edge_shear", edge_policy(g, f), KOKKOS_LAMBDA(int i, int j, int k) {
          if (inner(i, j, k)) {
            se(i, j, k) = (qd(i, j, k) - qd(i - ex, j - ey, k - ez)) * ihe +
                          (qe(i, j, k) - qe(i - dx, j - dy, k - dz)) * ihd;
          } else {
            const int J[3] = {i, j, k};
            se(i, j, k) = edge_shear(g, U, M, d, e, J, J[d], J[e], 1.0);
          }
        });
  }
  halos(written);
  const Field3<> se0 = shear_edge_[0], se1 = shear_edge_[1], se2 = shear_edge_[2];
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
            const Field3<>& se = d == 0 ? (e == 1 ? se0 : se1) : se2;
            double s2 = 0.0;
            for (int p = 0; p <= 1; ++p)
              for (int q = 0; q <= 1; ++q) {
                int K[3] = {i, j, k};
                K[d] += p;
                K[e] += q;
                if (g.periodic[d] && K[d] >= g.n[d]) K[d] -= g.n[d];
                if (g.periodic[e] && K[e] >= g.n[e]) K[e] -= g.n[e];
                const double s = se(K[0], K[1], K[2]);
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
  halos({mu_, gdot_});
  visc_version_ = version_;
  ++mu_stamp_;
  Kokkos::Profiling::popRegion();
}

void FluidSolver::ensure_viscosity() {
  if (visc_version_ != version_) update_viscosity();
}

}  // namespace hdz::cfd
