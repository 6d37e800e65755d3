// A run's setup, see simulation_impl.hpp: the DEM, the fluid and the analysis from the resolved
// parameters, a fresh start's sample and slurry (a resumed run's state: simulation_replay.cpp).
#include "src/run/simulation_impl.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "hdz/config.hpp"
#include "src/run/sample.hpp"

namespace hdz {

void Simulation::Impl::setup() {
  name = prm.run.name;
  decomp = opt.decomposition;
  ranks = opt.ranks;
  if (decomp) {
    rank = decomp->rank();
    n_ranks = decomp->size();
  }
  if (n_ranks > 1) refuse_on_ranks();
  dir = opt.output_dir.empty() ? prm.run.output_dir + "/" + name : opt.output_dir;
  if (root()) std::filesystem::create_directories(dir);
  sum_ranks(1.0);  // the folder exists before any rank writes in it
  out_path = dir + "/" + name + ".h5";
  chk_path = n_ranks == 1
                 ? dir + "/checkpoint.h5"
                 : dir + "/checkpoint.rank" + std::to_string(rank) + "of" + std::to_string(n_ranks) + ".h5";
  summary_path = dir + "/summary.json";
  n_steps = prm.run.n_steps;
  thermo_interval = prm.run.thermo_interval;
  progress = opt.progress == 1 || (opt.progress == -1 && isatty(fileno(stderr)));
  for (auto& w : prm.warnings) say("hdz: warning: " + w);

  HealthLimits limits;
  limits.overlap_fraction = prm.run.blowup_overlap;
  health = std::make_unique<HealthCheck>(limits);
  if (n_ranks > 1) health->set_ranks(ranks, rank);
  const dem::DemParams& params = prm.dem.params;
  if (opt.resume)
    resume(params);
  else
    start_fresh(params);
  setup_analysis();
  declare_stages();
  // Overlap the host parts on a worker thread only where a core is free for it (or the kernels
  // run on a GPU); HDZ_OVERLAP=0/1 overrides.
  const unsigned hw = std::thread::hardware_concurrency();
  bool overlap = std::string(HDZ_BACKEND) == "cuda" || hw > static_cast<unsigned>(ExecSpace().concurrency());
  if (const char* e = std::getenv("HDZ_OVERLAP")) overlap = std::string(e) != "0";
  graph.set_overlap(overlap);
  say(std::string("hdz: analysis output ") +
      (overlap ? "overlapped on a worker thread"
               : "inline (no core free for a worker thread; HDZ_OVERLAP=1 forces it)"));
}

// What a decomposed run does not do yet: the cfdem scheme, the tracked group's replay.
void Simulation::Impl::refuse_on_ranks() const {
  const std::string on = "hdz run on " + std::to_string(n_ranks) + " MPI ranks: ";
  if (prm.fluid.enabled && prm.coupling.params.scheme == coupling::CouplingScheme::cfdem)
    throw SceneError(scene.name() + ": fluid.coupling_scheme = \"cfdem\": " + on +
                     "the cfdem scheme is not decomposed (docs/parallel.md); use the converged scheme or "
                     "run on one rank");
  if (prm.analysis.enabled && prm.analysis.tracer())
    throw SceneError(scene.name() + ": analysis.tracer_box is set: " + on +
                     "the tracked group's replay is not decomposed yet (docs/parallel.md); leave "
                     "analysis.tracer_box out or run on one rank");
}

// A fresh start: the sample, the output's header, the slurry filling the sample box.
void Simulation::Impl::start_fresh(const dem::DemParams& params) {
  std::string sample_log;
  HostGrains g = make_sample(prm, sample_log);
  if (!sample_log.empty()) say(sample_log);
  dem = std::make_unique<dem::DemSolver>(params, g);
  if (decomp) {
    dem->set_decomposition(decomp);  // every rank built the whole sample; each keeps its slab
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "hdz: %d ranks: the grains cut into slabs along x, rank 0 holds %d of %lld", n_ranks,
                  dem->n_grains(), total_grains());
    say(buf);
  }
  if (root()) {
    out = io::H5File(out_path, io::H5File::Mode::create);
    write_header();
  }
  if (prm.fluid.enabled) {
    const double fill = setup_fluid(g);
    cfd::Box box;
    box.hi[0] = prm.geometry.sample_length;
    box.hi[1] = prm.geometry.width;
    box.hi[2] = fill;
    cpl->fluid().set_slurry_box(box);
    cpl->start(*dem);
    slurry_volume0 = cpl->fluid().slurry_volume();
    char buf[256];
    std::snprintf(buf, sizeof buf, "hdz: slurry fills the sample box to z = %.4f m: %.5f m^3 in the pores",
                  fill, slurry_volume0);
    say(buf);
  }
}

// The fluid grid and the exchange; returns the slurry fill height of a fresh start.
double Simulation::Impl::setup_fluid(const HostGrains& g) {
  const cfd::FluidParams& fp = prm.fluid.params;
  const coupling::CouplingParams& cp = prm.coupling.params;
  cpl = std::make_unique<coupling::CoupledFluid>(fp, cp);
  // On ranks every rank holds the whole fluid and its grains' deposits are summed over the ranks.
  if (n_ranks > 1) cpl->set_rank_reduction(ranks);
  coupling_interval = cp.interval;
  const auto& gr = cpl->fluid().grid();
  char buf[400];
  std::snprintf(
      buf, sizeof buf,
      "hdz: fluid: %d x %d x %d cells of %.4g m (%.3f x %.3f x %.3f m), slurry %s tau0 = %g Pa, "
      "kappa = %g Pa s^n, n = %g; exchange every %lld DEM steps (%.3g s), smoothing bandwidth %.4g m",
      gr.n[0], gr.n[1], gr.n[2], gr.h[0], gr.n[0] * gr.h[0], gr.n[1] * gr.h[1], gr.n[2] * gr.h[2],
      prm.fluid.regularization.c_str(), fp.slurry.tau0, fp.slurry.kappa, fp.slurry.n, coupling_interval,
      prm.coupling.exchange_duration, cp.smoothing.bandwidth);
  say(buf);
  fluid_field_times = prm.fluid.field_times;
  return fill_height_of(prm, g);
}

void Simulation::Impl::setup_analysis() {
  const AnalysisSetup& a = prm.analysis;
  if (!a.enabled) return;
  ana = std::make_unique<analysis::InSituAnalysis>(a.geometry, a.params, a.window);
  if (n_ranks > 1) ana->set_rank_reduction(ranks);  // each rank's sums, reduced: the whole frame
  analysis_interval = a.interval;
  field_steps = a.field_steps;
  if (!root()) return;  // the host part (fits, series, output) on rank 0 alone
  post = std::make_unique<analysis::AnalysisPost>(ana->geometry(), ana->params());
  if (a.tracer()) {
    tracer_enabled = true;
    tracer_ssel = a.tracer_select_step;
    tracer_s0 = a.tracer_snapshot_step;
    replay_path = dir + "/replay.h5";
    post->set_tracer_names({"group"});
    if (tracer_selected) ana->set_tracer_groups({{"group", tracer_gids}});
  }
  if (opt.resume) {
    if (rebuilt_output) post->write_header(out);
    post->load_state(resume_analysis_state);
  } else {
    post->write_header(out);
    out.flush();
  }
}

}  // namespace hdz
