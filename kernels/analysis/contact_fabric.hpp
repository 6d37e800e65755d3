// Contact fabric on the xz-plane (SPEC.md section 5): the angle of a contact normal projected on
// xz, measured from +x and folded into [0, 180 deg), and its 5-degree bin (36 bins).
#pragma once

#include <Kokkos_Core.hpp>

#include "src/core_base/types.hpp"

namespace hdz::analysis {

constexpr int fabric_bins = 36;
constexpr double fabric_bin_deg = 180.0 / fabric_bins;
/// An angle closer than this to a bin edge (in units of bins, i.e. 5e-10 deg) counts as on the
/// edge: atan2 of a normal built at exactly 5 deg returns 5 deg +- 1 ulp, and the bins are
/// half-open [g, g + 5 deg), so without snapping an exact edge would fall either way.
constexpr double fabric_edge_snap = 1e-10;

/// Folded angle in degrees, in [0, 180), of the projection (nx, nz); negative if the projection
/// vanishes (a normal along y has no direction in the plane).
KOKKOS_INLINE_FUNCTION double folded_contact_angle_deg(double nx, double nz) {
  if (nx * nx + nz * nz <= 1e-24) return -1.0;
  double a = math::atan2(nz, nx) * (180.0 / 3.14159265358979323846);  // (-180, 180]
  if (a < 0.0) a += 180.0;                                            // fold: n and -n are one line
  if (a >= 180.0 - 180.0 * fabric_edge_snap / fabric_bins) a = 0.0;   // 180 deg is 0 deg
  return a;
}

/// Bin index in [0, 36) of the folded angle, or -1 for a normal without in-plane direction.
KOKKOS_INLINE_FUNCTION int fabric_bin(double nx, double nz) {
  const double a = folded_contact_angle_deg(nx, nz);
  if (a < 0.0) return -1;
  double q = a / fabric_bin_deg;
  const double qr = static_cast<double>(static_cast<long>(q + 0.5));
  if (math::fabs(q - qr) < fabric_edge_snap) q = qr;
  int b = static_cast<int>(q);
  return b < fabric_bins ? (b < 0 ? 0 : b) : fabric_bins - 1;
}

/// Where one grain-grain contact counts in the fabric histograms (SPEC.md section 5, the
/// statistical zone): its point (px, pz) must lie in 0 <= z <= H_B and upstream of the barrier
/// face x_B, in one of `ncol` columns of width dx (column c holds x_B - x in (c, c+1] dx, the face
/// itself in column 0; a point within 1e-9 dx of a column edge is on the edge), and its normal
/// (nx, nz) must have an in-plane direction. Gives the column, the bin and the in-plane unit
/// normal (ux, uz) for the fabric tensor; false if the contact does not count. Shared by the
/// loop over a contact snapshot and the loop over the DEM's neighbour rows.
KOKKOS_INLINE_FUNCTION bool fabric_contact(double px, double pz, double nx, double nz, double x_B, double H_B,
                                           double dx, int ncol, int& col, int& bin, double& ux, double& uz) {
  if (!(pz >= 0.0 && pz <= H_B)) return false;
  double q = (x_B - px) / dx;
  const double qr = static_cast<double>(static_cast<long>(q + 0.5));
  if (math::fabs(q - qr) < 1e-9) q = qr;  // on a column edge
  if (q < 0.0) return false;              // downstream of the face
  col = static_cast<int>(q);
  if (static_cast<double>(col) == q) col -= 1;  // column c holds (c, c+1] * dx upstream
  if (col < 0) col = 0;                         // the face itself
  if (col >= ncol) return false;
  bin = fabric_bin(nx, nz);
  if (bin < 0) return false;
  const double l = math::sqrt(nx * nx + nz * nz);
  ux = nx / l;
  uz = nz / l;
  return true;
}

}  // namespace hdz::analysis
