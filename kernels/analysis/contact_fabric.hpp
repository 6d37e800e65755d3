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

}  // namespace hdz::analysis
