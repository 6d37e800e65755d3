// Grain-to-grid and grid-to-grain transfers of the unresolved coupling (SPEC §4) on the cell
// centres of the fluid's grid, with the smoothing kernel of kernels/coupling/smoothing_kernel.hpp:
// deposit of grain volume (-> void fraction eps_f) and of a per-grain vector (the fluid force's
// reaction), and interpolation of cell fields back to the grains with the same weights.
#pragma once

#include <Kokkos_Core.hpp>

#include "kernels/cfd/mac_grid.hpp"
#include "kernels/coupling/kernel_window.hpp"
#include "src/core_base/types.hpp"

namespace hdz {
namespace coupling {

template <class MS = MemSpace>
using CellVec3 = Kokkos::View<double*** [3], MS>;  // a cell-centred vector, as the fluid's f_p

struct SmoothingParams {
  double bandwidth = 0.01;  // b [m]: Gaussian exp(-d^2/b^2), independent of the cell size
  double support = 3.0;     // truncation radius R = support b (the tail beyond holds erfc(3) = 2e-5)
  double eps_min = 0.2;     // lower clip of eps_f: below any packing of spheres (random close 0.36)
};

/// Solid cells of the fluid's grid (a barrier) that the kernel must not reach: with `on`, every
/// transfer below uses the weights w_ic (1 - solid_c) / W_i, W_i = sum_c w_ic (1 - solid_c), so a
/// grain next to the barrier puts all its volume and force into the fluid cells (the sums stay
/// exact) and reads only fluid cells. inv_w holds 1 / W_i (fluid_weights). Off: plain weights.
struct CellMask {
  bool on = false;
  cfd::Flag3<> solid;
  ScalarView<> inv_w;
};

/// The kernel weights of grains [0, n) at their current positions, each axis' cells folded onto
/// the grid (walls, periodic wrap) and merged where the fold maps two onto one: computed once by
/// build_kernel_table and read by every transfer until the grains move. The weights and the folds
/// cost more than the sums they feed (an exchange makes about fifteen transfers at the same
/// positions), and on a narrow axis (5 cells across the channel, a window of 7 to 16) the merge
/// removes up to two thirds of the products.
struct KernelTable {
  cfd::MacGrid grid;
  int n = 0;
  int width[3] = {0, 0, 0};                ///< most cells one axis' window may hold (columns reserved)
  int offset[3] = {0, 0, 0};               ///< first column of each axis in cell and w
  Kokkos::View<int**, MemSpace> cell;      ///< (grain, offset[e] + a): the folded cell index
  Kokkos::View<double**, MemSpace> w;      ///< (grain, offset[e] + a): its weight
  Kokkos::View<int* [3], MemSpace> count;  ///< (grain, e): distinct cells in the window of axis e

  /// The table as the transfers' kernels read it (walk_kernel_window).
  KernelWindows windows() const { return {cell, w, count, offset[0], offset[1], offset[2]}; }
};

/// Columns axis e of a table needs: the window of axis_weights (kernels/coupling/smoothing_kernel.hpp)
/// holds at most floor(2R/h) + 1 cells; one more absorbs the rounding of the window's ends.
int kernel_axis_width(const cfd::MacGrid& g, const SmoothingParams& sp, int e);

/// Fill t for the grains [0, n) at x (reallocates only when n or the widths grow).
void build_kernel_table(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n,
                        KernelTable& t);

/// inv_w(i) = 1 / sum_c w_ic (1 - solid_c) for the grains [0, n) (0 where no fluid cell is in
/// reach); returns a mask that is on only if the grid has solid cells in reach of some grain.
CellMask fluid_weights(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n,
                       const cfd::Flag3<>& solid, ScalarView<>& inv_w);
CellMask fluid_weights(const KernelTable& t, const cfd::Flag3<>& solid, ScalarView<>& inv_w);

/// Throws std::invalid_argument if the kernel's window does not fit max_kernel_cells per axis or
/// b is not positive.
void check_smoothing(const cfd::MacGrid& g, const SmoothingParams& sp);

/// Solid volume per cell [m^3] of grains [0, n) with centres x and radii r: each grain's volume
/// (4/3 pi r^3) spread by the kernel; the sum over cells is sum V_i to round-off. Overwrites out.
void deposit_volume(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x,
                    const ScalarView<>& r, int n, const cfd::Field3<>& out, const CellMask& mask = {});

/// Per-cell sum of scale * v_i spread by the kernel [unit of v]. With v the fluid forces on the
/// grains and scale = -1 it is the force the grains exert on the fluid in each cell (divide by the
/// cell volume for a density). Overwrites out.
void deposit_vector(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x,
                    const Vec3View<>& v, int n, double scale, const CellVec3<>& out,
                    const CellMask& mask = {});

/// The same transfers with the weights of a table (the grains [0, t.n)).
void deposit_volume(const KernelTable& t, const ScalarView<>& r, const cfd::Field3<>& out,
                    const CellMask& mask = {});
void deposit_vector(const KernelTable& t, const Vec3View<>& v, double scale, const CellVec3<>& out,
                    const CellMask& mask = {});
/// Per-cell sum of scale * s_i spread by the kernel (the first component of deposit_vector, with
/// the same arithmetic). Overwrites out.
void deposit_scalar(const KernelTable& t, const ScalarView<>& s, double scale, const cfd::Field3<>& out,
                    const CellMask& mask = {});

/// eps_f = 1 - solid / V_cell, clipped below at sp.eps_min; returns the number of cells clipped.
int void_fraction(const cfd::MacGrid& g, const SmoothingParams& sp, const cfd::Field3<>& solid,
                  const cfd::Field3<>& eps);

/// A cell field read at the grains with the same kernel weights (walls: the mirror cell's value,
/// i.e. zero normal gradient). out(i) for i in [0, n).
void interpolate_scalar(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n,
                        const cfd::Field3<>& f, const ScalarView<>& out, const CellMask& mask = {});
void interpolate_vector(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n,
                        const CellVec3<>& f, const Vec3View<>& out, const CellMask& mask = {});

void interpolate_scalar(const KernelTable& t, const cfd::Field3<>& f, const ScalarView<>& out,
                        const CellMask& mask = {});
void interpolate_vector(const KernelTable& t, const CellVec3<>& f, const Vec3View<>& out,
                        const CellMask& mask = {});

/// Up to two vector and three scalar cell fields read at the grains in one pass over the table
/// (each the same sum, bit for bit, as its own interpolate_vector / interpolate_scalar); a field
/// whose View is empty (default-constructed) is skipped, and its output is not written.
struct GrainReads {
  CellVec3<> vec_in[2];
  Vec3View<> vec_out[2];
  cfd::Field3<> sca_in[3];
  ScalarView<> sca_out[3];
};
void interpolate_many(const KernelTable& t, const GrainReads& r, const CellMask& mask = {});

/// Sum of a cell field (parallel_reduce).
double field_sum(const cfd::Field3<>& f);
/// Sum of one component of a cell vector field (parallel_reduce).
double field_sum(const CellVec3<>& f, int d);

}  // namespace coupling
}  // namespace hdz
