// Mass properties of a solid sphere, shared by the DEM and the analysis.
#pragma once

#include <Kokkos_Core.hpp>

namespace hdz {
namespace dem {

/// Moment of inertia of a solid sphere, I = 2 m r^2 / 5, evaluated as (0.4 m) r r.
KOKKOS_INLINE_FUNCTION double sphere_inertia(double m, double r) { return 0.4 * m * r * r; }

/// The same I evaluated as (0.4 r) r m: the product the velocity Verlet's rotational kick and its
/// dissipation count divide by (dem_solver.cpp), whose trajectory and state hashes are fixed by
/// it. The two orders differ in the last bit for 46 % of radii (10^6 random r in [1, 10] mm at
/// rho = 2650), so one of them cannot replace the other without changing answers.
KOKKOS_INLINE_FUNCTION double sphere_inertia_kick_order(double m, double r) { return 0.4 * r * r * m; }

}  // namespace dem
}  // namespace hdz
