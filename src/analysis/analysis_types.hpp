// Inputs, parameters and the per-frame result of the in-situ HDZ analysis. The frame is plain
// host data: compute() (device kernels) fills its raw part, finalize() (host only) the rest.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Kokkos_Core.hpp>

#include "kernels/analysis/coarse_graining.hpp"
#include "kernels/analysis/contact_fabric.hpp"
#include "kernels/analysis/granular_temperature.hpp"
#include "src/core_base/types.hpp"

namespace hdz::analysis {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

/// Grain-grain contacts of one instant, on the device. pair(c, 0..1) index the grain snapshot
/// passed with it; a negative second index (a wall contact) is skipped by the fabric.
struct ContactSnapshot {
  Kokkos::View<int* [2], MemSpace> pair;
  Kokkos::View<double* [3], MemSpace> normal;  ///< unit contact normal
  /// Optional contact points; if empty, the point on the line of centres at r_i / (r_i + r_j).
  Kokkos::View<double* [3], MemSpace> point;
  int n = 0;
};

/// Scene geometry the analysis needs (SPEC.md section 1), in the channel frame.
struct AnalysisGeometry {
  double x_B = 1.6;         ///< barrier upstream face [m]
  double H_B = 0.12;        ///< barrier height [m]
  double W_B = 0.045;       ///< barrier streamwise thickness [m]
  double W = 0.1;           ///< channel width [m]
  double theta_deg = 18.0;  ///< slope [deg]
  double g = 9.81;          ///< |g| [m/s^2]
  double x_gauge = nan;     ///< flow gauge position [m]; NaN: x_B - 0.3 m
};

/// A fixed point of the map whose T_s(t) is recorded and fitted in time.
struct MonitoredWindow {
  double x_rel;  ///< (x - x_B) / H_B
  double z_rel;  ///< z / H_B
};

struct AnalysisParams {
  double window = 0.0;       ///< window side [m]; 0: max_i 2 r_i of the grains given at setup
  int cells_per_window = 2;  ///< window / stride (the moving-average refinement)
  Normalization normalization = Normalization::spec;
  double hdz_threshold = 1e-3;     ///< T^N below this is dead zone
  int min_grains = 3;              ///< windows with fewer grains are empty (no temperature)
  double map_upstream = 0.0;       ///< map extent upstream of x_B [m]; 0: 5 H_B
  double map_downstream = 0.0;     ///< map extent downstream of x_B [m]; 0: W_B + H_B
  double map_height = 0.0;         ///< map height [m]; 0: 2.5 H_B
  double bottom_layer_zrel = 0.1;  ///< z / H_B of the spatial sigmoid profile
  std::vector<MonitoredWindow> monitored = {{-1.0, 0.2}, {-1.5, 0.2}, {-2.0, 0.2}};
  double gauge_length = 0.0;        ///< streamwise length of the gauge strip [m]; 0: the window
  double gauge_height = 0.0;        ///< highest flow depth the gauge resolves [m]; 0: 4 H_B
  double gauge_phi_min = 0.1;       ///< a gauge bin with less solid fraction ends the flowing body
  double pre_impact_window = 0.05;  ///< pre-impact values: mean over this time before impact [s]
  double regime_level = 0.05;       ///< sub-regime limits where |dT_s/dx| = level * max
  double alpha_depth = 0.0;         ///< depth for alpha [m]; 0: the pre-impact (else current) h
  double arrest_fraction = 1e-3;    ///< the flow has stopped while E_kt < this fraction of its peak
  /// The headline (summary) zone, fit and fabric from the mean maps of consecutive blocks of
  /// frames this long [s] (docs/analysis.md, "Headline"); 0: from the last frame alone.
  double headline_window = 0.1;
  /// A block's T_s(x) transition counts as resolved when its sigmoid fit explains at least this
  /// share of the profile's variance (R^2), with its mid point inside the profile.
  double headline_min_R2 = 0.5;
  // Front of the flowing body (docs/analysis.md, "Incoming flow"): the point downstream of which
  // the channel holds the solid volume front_solid_area x W (from the solid depth in bins of
  // front_dx along the channel); its velocity a least-squares slope over a trailing window.
  double front_dx = 0.0;          ///< bin length along the channel [m]; 0: the window
  double front_solid_area = 0.0;  ///< solid volume per unit width ahead of the front [m^2]; 0: 4 window^2
  double front_window = 0.05;     ///< v_front(t): slope of the front position over this trailing time [s]
  double front_pre_window = 0.2;  ///< pre-impact v_front: slope over this time up to the impact [s]
};

/// A tracked group: global ids chosen by the run loop (e.g. select_in_box at t_sel).
struct TracerGroup {
  std::string name;
  std::vector<std::int64_t> gids;
};

/// Equivalent-grain (group-mean) quantities of a tracked group at one frame.
struct TracerSample {
  double n = 0;                              ///< grains of the group found in the snapshot
  double E_kt = nan, E_kr = nan, E_p = nan;  ///< per grain [J]; E_p = m g (z cos - x sin)
  double E_d = nan;                          ///< per-grain accumulated dissipation [J] if the DEM supplies it
  double F_fx = nan, F_fz = nan;             ///< per-grain fluid force [N]
  double z_rel = nan;                        ///< mean z / H_B
};

/// Energy terms that the analysis cannot compute from a snapshot: the DEM and the coupling
/// hand them over as cumulative numbers since t = 0.
struct EnergyInputs {
  double dissipated_normal = 0;              ///< normal damping [J]
  double dissipated_sliding = 0;             ///< Coulomb sliding [J]
  double dissipated_rolling = 0;             ///< rolling resistance [J]
  double dissipated_tangential_damping = 0;  ///< tangential damping [J]
  double elastic = 0;                        ///< elastic energy stored in the contacts now [J]
  double work_fluid = 0;                     ///< work done on the grains by fluid forces [J]
  double removed = 0;                        ///< mechanical energy carried out by removed grains [J]
  double total_dissipated() const {
    return dissipated_normal + dissipated_sliding + dissipated_rolling + dissipated_tangential_damping;
  }
};

/// Zonation of one temperature map.
struct Zone {
  std::vector<std::uint8_t> mask;              ///< 1 where the window belongs to the attached dead zone
  double L_d = 0;                              ///< [m]; 0 if no dead zone is attached
  double alpha_deg = nan;                      ///< [deg]; NaN with fewer than two boundary points
  std::vector<double> boundary_x, boundary_z;  ///< boundary points used for alpha
};

/// Least-squares Boltzmann sigmoid T(x) = T_HDZ + (T_DGI - T_HDZ) / (1 + exp(-(x - x_i) / d)).
struct SigmoidFit {
  bool ok = false;
  double T_HDZ = nan, T_DGI = nan, x_i = nan, d = nan;
  double se_T_HDZ = nan, se_T_DGI = nan, se_x_i = nan, se_d = nan;  ///< standard errors
  double R2 = nan;  ///< 1 - SS_res / SS_tot (SS_tot about the mean of the data)
  int n = 0, iterations = 0;
  double eval(double x) const;
  double slope(double x) const;  ///< dT/dx of the fitted curve
};

/// Transition metrics derived from a fit and the data (docs/analysis.md, "Transition profile").
struct TransitionMetrics {
  double x_DGI = nan, x_HDZ = nan, x_star = nan;            ///< regime limits and the mid point
  double max_grad = nan;                                    ///< max |dT/dx| of the fitted curve
  double delta = nan;                                       ///< (T_DGI - T_HDZ) / max |dT/dx|
  double I_minus = nan, I_plus = nan, Q = nan;              ///< from the data
  double I_minus_fit = nan, I_plus_fit = nan, Q_fit = nan;  ///< same integrals of the fit
  std::vector<int> regime;  ///< per data point: 0 DGI, 1 source, 2 sink, 3 HDZ
};

/// Fabric in the statistical zone.
struct FabricStats {
  std::array<double, fabric_bins> xi_c{};
  double n_contacts = 0;
  std::array<double, 3> dominant_deg{nan, nan, nan};  ///< bin centres of the 3 largest bins
  double principal_deg = nan;  ///< major principal direction of the xz fabric tensor [deg]
  double anisotropy = nan;     ///< 2 (l1 - l2) / (l1 + l2)
  double zone_x_min = nan;     ///< upstream edge of the zone used [m]
};

/// One analysis instant. "raw" members come from compute(); the rest from finalize().
struct AnalysisFrame {
  std::int64_t step = 0;
  double time = 0;
  Normalization normalization = Normalization::spec;
  WindowGrid grid;

  // raw: maps (nwx * nwz, x fastest); temperatures NaN in empty windows
  std::vector<double> count, T_s, T_t, T_r, phi, vx, vz;
  // raw: fabric per column upstream of x_B (column c: x_B - x in (c, c+1] * fabric_dx, the face in c=0)
  double fabric_dx = 0;
  int fabric_cols = 0;
  std::vector<double> fabric_hist;    ///< fabric_cols x 36
  std::vector<double> fabric_tensor;  ///< fabric_cols x 3: sum nx^2, nx nz, nz^2 (in-plane unit)
  // raw: gauge bins from the bed, each of height gauge_dz
  double gauge_dz = 0;
  std::vector<double> gauge_phi, gauge_mass, gauge_mvx, gauge_top;
  // raw: whole-system sums
  double E_kt = 0, E_kr = 0, E_p = 0, mass = 0, n_grains = 0;
  double x_front = nan;  ///< max_i (x_i + r_i) [m], the leading grain
  // raw: solid depth sum V / (front_dx W) per bin of front_dx along the channel from x = 0 [m]
  double front_dx = 0;
  std::vector<double> front_depth;
  std::vector<TracerSample> tracers;
  // given by the run loop before finalize
  EnergyInputs energy_in;

  // finalized
  bool finalized = false;
  std::vector<double> T_sN, T_tN, T_rN;
  Zone zone_s, zone_t, zone_r;
  FabricStats fabric;
  double h = nan, v = nan, N_Fr = nan, HB_over_h = nan;
  double x_front_body = nan;  ///< front of the flowing body (robust, not the leading grain) [m]
  double v_front = nan;       ///< its velocity: slope over the trailing front_window [m/s]
  double v_front_lead = nan;  ///< the leading grain's (x_front) slope over the same window [m/s]
  double N_Fr_front = nan;    ///< v_front / sqrt(g h cos theta), h at the gauge
  double Ts_max = nan, Tt_max = nan, Tr_max = nan, Ts_mean = nan, Tt_mean = nan, Tr_mean = nan;
  double Tr_share = nan;  ///< T_r^Avg / (T_t^Avg + T_r^Avg) over the dead zone region of interest
  std::vector<double> profile_x, profile_Ts;  ///< bottom-layer profile (non-empty windows)
  SigmoidFit fit_space;
  TransitionMetrics transition_space;
  std::vector<double> monitored_Ts;
  double E_total = nan, energy_closure = nan, energy_closure_rel = nan;
};

}  // namespace hdz::analysis
