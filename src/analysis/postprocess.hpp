// The host phase of the in-situ HDZ analysis: each frame finalized with the statistics of
// src/analysis/statistics.hpp (normalization, zonation, fabric, incoming flow) and its pre-impact
// values, rotational share, sigmoid fits and transition metrics, tracked-group histories, the
// energy budget; the summary and the checkpoint state (postprocess.cpp) and the HDF5 output
// (postprocess_hdf5.cpp). No Kokkos calls: finalize() and write() may run on a background thread
// while the DEM steps.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "src/analysis/analysis_types.hpp"
#include "src/analysis/sigmoid_fit.hpp"
#include "src/analysis/statistics.hpp"
#include "src/io/h5file.hpp"

namespace hdz::analysis {

class AnalysisPost {
 public:
  /// Same geometry and parameters as the InSituAnalysis that makes the frames (its geometry()
  /// and params() after defaults were resolved).
  AnalysisPost(const AnalysisGeometry& geometry, const AnalysisParams& params);

  /// Names of the tracked groups, in the order of AnalysisFrame::tracers.
  void set_tracer_names(const std::vector<std::string>& names) { tracer_names_ = names; }

  /// Fills the derived part of `frame` and appends to the run histories. Frames must be
  /// finalized one at a time, in time order.
  void finalize(AnalysisFrame& frame);

  /// Static description of the analysis (attributes of /analysis); once per file.
  void write_header(io::H5File& file) const;
  /// Appends the frame to /timeseries, /fits/space and /tracers; maps under /fields/<step>/
  /// when `fields` is true.
  void write(const AnalysisFrame& frame, io::H5File& file, bool fields) const;
  /// End of run: fits in time at the monitored windows (/fits/time), pre-impact values, tracer
  /// dE_p relative to t_sel (NaN: the last frame) and regimes.
  void write_run_end(io::H5File& file, double t_sel = nan) const;

  /// Headline figures for summary.json.
  std::map<std::string, double> summary() const;
  /// One line for the progress display: L_d, alpha, N_Fr, h and the relative energy closure.
  static std::string progress(const AnalysisFrame& frame);

  /// The mean frame of the kept headline block, derived; has_headline() is false while no block
  /// has completed with the flow moving throughout.
  AnalysisFrame headline_frame() const;
  bool has_headline() const { return headline_.valid; }

  /// Fit of T_s(t) at monitored window k over the frames so far.
  SigmoidFit fit_monitored(int k) const;

  /// The run state (histories, pre-impact detection, energy reference, last values) as bytes,
  /// for checkpoints: a resumed run continues the analysis exactly where it stopped.
  std::vector<char> save_state() const;
  void load_state(const std::vector<char>& bytes);

  // Run state (read-only views for tests and the run loop).
  double impact_time() const { return t_impact_; }
  double pre_impact_h() const { return pre_h_; }
  double pre_impact_v() const { return pre_v_; }
  double pre_impact_N_Fr() const { return pre_fr_; }
  /// Front velocity before impact: the slope of the body front over front_pre_window up to the
  /// impact frame, and N_Fr from it with the pre-impact h; the leading grain's slope beside it.
  double pre_impact_v_front() const { return pre_v_front_; }
  double pre_impact_N_Fr_front() const { return pre_fr_front_; }
  double pre_impact_v_front_lead() const { return pre_v_lead_; }
  const std::vector<double>& times() const { return times_; }
  /// The flow stopped (E_kt below arrest_fraction of its peak) at this time; NaN while it moves.
  double arrest_time() const { return t_arrest_; }
  /// The dead zone reached the maps' upstream edge while the flow moved (L_d a lower bound).
  bool L_d_at_map_edge() const { return L_d_at_map_edge_; }
  double map_upstream() const { return params_.map_upstream; }

 private:
  template <class IO, class Self>
  static void state_io(IO& io, Self& p, std::uint64_t version);  // one member list for save and load
  /// The scalars of a frame (its maps and profiles dropped), as kept for the summary.
  static AnalysisFrame scalars_of(const AnalysisFrame& f);
  /// The part of a frame derived from its maps alone: normalized maps, the three zonations with
  /// boundary points within `depth` of the bed, the fabric in the zone, the map means and
  /// maxima, the rotational share, the bottom-layer profile and its sigmoid fit. finalize() calls
  /// it on each frame, the headline on the mean frame of a block.
  void derive_from_maps(AnalysisFrame& f, double depth) const;
  /// Adds a finalized frame to the current headline block; at the block's end, if the flow moved
  /// throughout, derives its mean frame and keeps it as the headline unless the kept one ranks
  /// higher (a zone inside the maps; and its T_s(x) transition resolved).
  void add_to_headline_block(const AnalysisFrame& f, bool moving, double depth);

  AnalysisGeometry geom_;
  AnalysisParams params_;
  std::vector<std::string> tracer_names_;
  double cos_t_ = 1;

  // histories
  std::vector<double> times_;
  std::vector<std::vector<double>> monitored_;  // [k][frame]
  std::vector<std::vector<TracerSample>> tracer_hist_;
  std::vector<double> tracer_times_;
  // pre-impact state
  struct GaugeSample {
    double t, h, v;
  };
  std::vector<GaugeSample> recent_;
  double t_impact_ = nan, pre_h_ = nan, pre_v_ = nan, pre_fr_ = nan;
  // front history over the longer of front_window and front_pre_window: time, body front, leading grain
  std::vector<double> front_t_, front_x_, front_lead_;
  double pre_v_front_ = nan, pre_fr_front_ = nan, pre_v_lead_ = nan;
  // energy reference
  bool have_ref_ = false;
  double ref_budget_ = 0, energy_scale_ = 0, max_closure_rel_ = 0;
  // last values, for the summary
  AnalysisFrame last_;  // only the scalars are kept (maps cleared)
  double L_d_max_ = 0;  // largest L_d over the frames while the flow moves
  // Arrest: once E_kt < arrest_fraction of its peak every temperature is round-off, T / max T is
  // noise and so is the zone; the summary then reports the last frame while the flow moved.
  AnalysisFrame last_moving_;
  bool have_moving_ = false;
  double E_kt_peak_ = 0, t_arrest_ = nan;
  bool L_d_at_map_edge_ = false;  // the zone reached the map's upstream edge while moving
  double t_map_edge_ = nan;
  // Headline: the frames since the current block began, summed window by window (the finite
  // temperatures and their counts, the grain counts, the fabric of the columns).
  struct MapBlock {
    double t_first = nan, t_last = nan;
    std::int64_t frames = 0;
    bool all_moving = true;
    std::vector<double> sum_s, sum_t, sum_r, n_s, n_t, n_r, sum_count, fabric_hist, fabric_tensor;
  };
  MapBlock block_;
  // A block's result: the scalars of its mean frame, the block's time span and frame count, the
  // depth its alpha used, and its mean maps (for the output).
  struct Headline {
    AnalysisFrame z;  // scalars only
    double t_first = nan, t_last = nan, depth = nan;
    std::int64_t frames = 0;
    bool valid = false, zone_inside = false, transition_resolved = false;  // the last two: the rank
    /// The block's raw mean frame: grid, time, normalization, T_s, T_t, T_r, count and the fabric
    /// sums (the rest is derived from them by headline_frame_of).
    AnalysisFrame maps;
  };
  Headline headline_;  // the last block while moving of the highest rank so far
  AnalysisFrame headline_frame_of(const Headline& h) const;
  static int rank_of(const Headline& h);
};

}  // namespace hdz::analysis
