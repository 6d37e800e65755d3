// The run loop, see simulation.hpp. Stages (in declaration order, each declaring what it reads
// and writes): dem.integrate_initial, dem.neighbour_update, dem.forces, dem.integrate_final,
// analysis (snapshot + device kernels; host post-processing and output asynchronous), thermo,
// checkpoint.
#include "src/run/simulation.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "hdz/config.hpp"
#include "src/analysis/in_situ_analysis.hpp"
#include "src/analysis/postprocess.hpp"
#include "src/cfd/fluid_output.hpp"
#include "src/coupling/coupled_fluid.hpp"
#include "src/dem/dem_solver.hpp"
#include "src/io/h5file.hpp"
#include "src/run/checkpoint.hpp"
#include "src/run/contact_snapshot.hpp"
#include "src/run/particle_output.hpp"
#include "src/run/sample.hpp"
#include "src/run/scene_setup.hpp"
#include "src/run/task_graph.hpp"

namespace hdz {

namespace {
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) {
  g_signal = sig;
  g_stop = true;
}
using clock_type = std::chrono::steady_clock;
double since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

std::string fmt_duration(double s) {
  char buf[64];
  if (!std::isfinite(s) || s < 0) return "--";
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.0fs", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%dh%02dm", int(s) / 3600, (int(s) % 3600) / 60);
  return buf;
}

// Write `text` to `path` atomically: a reader sees the old file or the new, never half of one.
void write_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
}  // namespace

void install_signal_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}
bool stop_requested() { return g_stop.load(); }
void request_stop() { g_stop = true; }
void clear_stop_request() {
  g_stop = false;
  g_signal = 0;
}

struct Simulation::Impl {
  Scene scene;
  RunOptions opt;
  SceneDerived d;
  std::string dir, name, out_path, chk_path, summary_path;
  std::unique_ptr<dem::DemSolver> dem;
  // the fluid of a wet scene and its exchange with the grains (every N_c steps)
  std::unique_ptr<coupling::CoupledFluid> cpl;
  long long coupling_interval = 0;
  std::vector<double> fluid_field_times;
  Vec3View<> fluid_force;  // the tracked grains' F^f in a wet run (coupling::DragState::total_fluid_force)
  size_t next_fluid_field = 0;
  double slurry_volume0 = 0;
  io::H5File out;
  std::mutex out_mutex;  // the output file is touched by the main thread and async stages
  TaskGraph graph;
  long long start_step = 0, n_steps = 0, thermo_interval = 1;
  clock_type::time_point t_start, t_last_chk, t_last_progress;
  double wall_before = 0;  // wall time of earlier segments (resumed runs)
  long long steps_this_segment = 0;
  bool progress = false;
  std::ostringstream log_text;

  // in-situ analysis: device phase (sync) and host phase (async)
  std::unique_ptr<analysis::InSituAnalysis> ana;
  std::unique_ptr<analysis::AnalysisPost> post;
  analysis::ContactSnapshot contacts;
  std::set<long long> field_steps;
  long long analysis_interval = 10;
  std::vector<char> resume_analysis_state;

  // tracked group: chosen at t_sel, its past recorded by replaying from a snapshot at t_sel - Δ
  bool tracer_enabled = false, tracer_selected = false;
  long long tracer_s0 = 0, tracer_ssel = 0;
  std::vector<std::int64_t> tracer_gids;
  std::string replay_path;

  // headline values shared with the progress line
  std::mutex head_mutex;
  std::map<std::string, double> headline;

  std::mutex say_mutex;  // say() is also called from the analysis worker thread
  void say(const std::string& line) {
    std::lock_guard<std::mutex> lock(say_mutex);
    if (progress) std::fputs("\r\033[K", stderr);
    std::fprintf(stdout, "%s\n", line.c_str());
    std::fflush(stdout);
    log_text << line << "\n";
  }

  void setup() {
    d = derive(scene);
    name = scene.string("scene.name");
    dir = opt.output_dir.empty() ? scene.string("run.output_dir") + "/" + name : opt.output_dir;
    std::filesystem::create_directories(dir);
    out_path = dir + "/" + name + ".h5";
    chk_path = dir + "/checkpoint.h5";
    summary_path = dir + "/summary.json";
    n_steps = d.n_steps;
    const double dt = scene.real("dem.timestep");
    thermo_interval = scene.is_set("run.thermo_interval") ? scene.integer("run.thermo_interval")
                                                          : std::max<long long>(1, std::llround(0.02 / dt));
    progress = opt.progress == 1 || (opt.progress == -1 && isatty(fileno(stderr)));
    for (auto& w : d.warnings) say("hdz: warning: " + w);

    auto params = make_dem_params(scene, d);
    // Only the analysis's energy budget reads the dissipation counters, and counting them costs a
    // per-grain force sum in the contact kernel: the DEM alone does without.
    params.track_dissipation = scene.boolean("analysis.enabled");
    const std::string dcount = scene.string("analysis.dissipation_count");
    params.exact_dissipation =
        dcount == "end_of_step" || (dcount == "auto" && scene.boolean("fluid.enabled"));
    if (opt.resume) {
      if (!std::filesystem::exists(chk_path))
        throw std::runtime_error("--resume: no checkpoint at " + chk_path);
      RunCheckpoint c = read_checkpoint(chk_path);
      if (c.scene_hash != scene.physics_hash())
        throw std::runtime_error("--resume: the checkpoint was written by a different scene (hash " +
                                 c.scene_hash + ", this scene " + scene.physics_hash() + ")");
      dem = std::make_unique<dem::DemSolver>(params, c.dem.grains);
      dem->restore(c.dem);
      if (scene.boolean("fluid.enabled")) {
        if (!c.fluid) throw std::runtime_error("--resume: the checkpoint holds no fluid state");
        setup_fluid(c.dem.grains);
        cpl->restore(*dem, *c.fluid);
        slurry_volume0 = c.slurry_volume0;
      }
      resume_analysis_state = c.analysis_state;
      tracer_selected = c.tracer_selected;
      tracer_gids = c.tracer_gids;
      start_step = c.dem.step;
      wall_before = c.wall_s;
      out = io::H5File(out_path, io::H5File::Mode::append);
      truncate_series(out, c.series_rows);
      skip_past_fluid_fields();
      say("hdz: resumed from " + chk_path + " at step " + std::to_string(start_step));
    } else {
      std::string sample_log;
      HostGrains g = make_sample(scene, d, sample_log);
      if (!sample_log.empty()) say(sample_log);
      dem = std::make_unique<dem::DemSolver>(params, g);
      out = io::H5File(out_path, io::H5File::Mode::create);
      write_header();
      if (scene.boolean("fluid.enabled")) {
        const double fill = setup_fluid(g);
        cfd::Box box;
        box.hi[0] = scene.real("geometry.sample_length");
        box.hi[1] = scene.real("geometry.width");
        box.hi[2] = fill;
        cpl->fluid().set_slurry_box(box);
        cpl->start(*dem);
        slurry_volume0 = cpl->fluid().slurry_volume();
        char buf[256];
        std::snprintf(buf, sizeof buf,
                      "hdz: slurry fills the sample box to z = %.4f m: %.5f m^3 in the pores", fill,
                      slurry_volume0);
        say(buf);
      }
    }
    setup_analysis();
    declare_stages();
    // Overlap the host parts on a worker thread only where a core is free for it (or the kernels
    // run on a GPU); HDZ_OVERLAP=0/1 overrides.
    const unsigned hw = std::thread::hardware_concurrency();
    bool overlap =
        std::string(HDZ_BACKEND) == "cuda" || hw > static_cast<unsigned>(ExecSpace().concurrency());
    if (const char* e = std::getenv("HDZ_OVERLAP")) overlap = std::string(e) != "0";
    graph.set_overlap(overlap);
    say(std::string("hdz: analysis output ") +
        (overlap ? "overlapped on a worker thread"
                 : "inline (no core free for a worker thread; HDZ_OVERLAP=1 forces it)"));
  }

  // The fluid grid and the exchange; returns the slurry fill height of a fresh start.
  double setup_fluid(const HostGrains& g) {
    FluidSetup fs = make_fluid_setup(scene, d, g);
    cpl = std::make_unique<coupling::CoupledFluid>(fs.fluid, fs.coupling);
    coupling_interval = fs.coupling.interval;
    const auto& gr = cpl->fluid().grid();
    char buf[400];
    std::snprintf(
        buf, sizeof buf,
        "hdz: fluid: %d x %d x %d cells of %.4g m (%.3f x %.3f x %.3f m), slurry %s tau0 = %g Pa, "
        "kappa = %g Pa s^n, n = %g; exchange every %lld DEM steps (%.3g s), smoothing bandwidth %.4g m",
        gr.n[0], gr.n[1], gr.n[2], gr.h[0], gr.n[0] * gr.h[0], gr.n[1] * gr.h[1], gr.n[2] * gr.h[2],
        scene.string("fluid.regularization").c_str(), fs.fluid.slurry.tau0, fs.fluid.slurry.kappa,
        fs.fluid.slurry.n, coupling_interval, coupling_interval * scene.real("dem.timestep"),
        fs.coupling.smoothing.bandwidth);
    say(buf);
    fluid_field_times = scene.reals("analysis.field_times");
    std::sort(fluid_field_times.begin(), fluid_field_times.end());
    return fs.fill_height;
  }

  /// Where the exchanges' time goes (the log's breakdown of coupling.exchange).
  struct ExchangeProfile {
    long long exchanges = 0, substeps = 0, viscous_it = 0, poisson_it = 0;
    double transfer = 0, stage[6] = {0, 0, 0, 0, 0, 0};
    void add(const coupling::ExchangeStats& st) {
      ++exchanges;
      substeps += st.substeps;
      viscous_it += st.last.viscous_iterations;
      poisson_it += st.last.poisson_iterations;
      transfer += st.seconds_transfer;
      for (int i = 0; i < 6; ++i) stage[i] += st.last.seconds[i];
    }
    std::string report() const {
      const double per = 1e3 / static_cast<double>(exchanges);
      char buf[600];
      std::snprintf(buf, sizeof buf,
                    "hdz: exchange timings (ms per exchange, %lld exchanges, %.2f fluid sub-steps each; the "
                    "stages of the last sub-step): grain<->grid transfers %.2f; fluid: viscosity %.2f, VOF "
                    "%.2f, predictor %.2f, viscous solve %.2f (%.1f CG iterations), projection %.2f (%.1f "
                    "MG-PCG iterations), correction %.2f",
                    exchanges, static_cast<double>(substeps) / exchanges, transfer * per, stage[0] * per,
                    stage[1] * per, stage[2] * per, stage[3] * per,
                    static_cast<double>(viscous_it) / exchanges, stage[4] * per,
                    static_cast<double>(poisson_it) / exchanges, stage[5] * per);
      return buf;
    }
  } exch_prof;

  void exchange(long long step) {
    const double T = coupling_interval * scene.real("dem.timestep");
    const auto st = cpl->exchange(*dem, T);
    exch_prof.add(st);
    auto& fl = cpl->fluid();
    const double t = dem->time();
    const double vol = fl.slurry_volume();
    std::lock_guard<std::mutex> lock(out_mutex);
    out.append("/fluid/series/time", t);
    out.append("/fluid/series/slurry_volume", vol);
    out.append("/fluid/series/drained", cpl->drained_volume());
    out.append("/fluid/series/substeps", st.substeps);
    out.append("/fluid/series/dt", st.dt_fluid);
    out.append("/fluid/series/viscous_iterations", st.last.viscous_iterations);
    out.append("/fluid/series/poisson_iterations", st.last.poisson_iterations);
    out.append("/fluid/series/clipped_cells", st.clipped_cells);
    out.append("/fluid/series/vof_clipped", st.last.vof_clipped);
    out.append("/fluid/series/front", fl.front_position());
    out.append("/fluid/series/seconds_fluid", st.seconds_fluid);
    out.append("/fluid/series/seconds_transfer", st.seconds_transfer);
    out.append("/fluid/series/vm_limited", st.vm_limited);
    out.append("/fluid/series/held_mass", st.held_mass);
    if (!std::isfinite(vol)) {
      char buf[300];
      std::snprintf(
          buf, sizeof buf,
          "the fluid diverged at t = %.6g s (exchange at step %lld): the slurry volume is not finite; "
          "/fluid/series of the .partial output shows the sub-steps growing before it",
          t, step);
      throw std::runtime_error(buf);
    }
    while (next_fluid_field < fluid_field_times.size() && t + 1e-12 >= fluid_field_times[next_fluid_field]) {
      char grp[64];
      std::snprintf(grp, sizeof grp, "/fluid/fields/%012lld", step);
      if (!out.exists(grp)) cfd::write_fields(out, fl, grp);
      ++next_fluid_field;
    }
  }

  /// After a restore (resume, tracer replay): the field times the restored fluid has passed were
  /// written before the checkpoint; the next field is the first after the fluid's last exchange.
  void skip_past_fluid_fields() {
    if (!cpl) return;
    const double tf = cpl->fluid().time();
    next_fluid_field = 0;
    while (next_fluid_field < fluid_field_times.size() && tf + 1e-12 >= fluid_field_times[next_fluid_field])
      ++next_fluid_field;
  }

  /// At the end of a completed run: the field times up to the end time that no exchange reached
  /// (the last exchange falls short of the end time unless the step count is a multiple of N_c),
  /// from the fluid of the last exchange.
  void write_final_fluid_fields(long long step) {
    if (!cpl) return;
    const double t_end = scene.real("run.end_time");
    bool due = false;
    while (next_fluid_field < fluid_field_times.size() &&
           fluid_field_times[next_fluid_field] <= t_end + 1e-12) {
      due = true;
      ++next_fluid_field;
    }
    if (!due) return;
    char grp[64];
    std::snprintf(grp, sizeof grp, "/fluid/fields/%012lld", step);
    std::lock_guard<std::mutex> lock(out_mutex);
    if (!out.exists(grp)) cfd::write_fields(out, cpl->fluid(), grp);
  }

  void setup_analysis() {
    if (!scene.boolean("analysis.enabled")) return;
    analysis::AnalysisGeometry geom;
    geom.x_B = scene.real("geometry.barrier_x");
    geom.H_B = scene.real("geometry.barrier_height");
    geom.W_B = scene.real("geometry.barrier_thickness");
    geom.W = scene.real("geometry.width");
    geom.theta_deg = scene.real("geometry.slope_deg");
    geom.g = scene.real("geometry.gravity");
    geom.x_gauge = d.gauge_x;
    analysis::AnalysisParams ap;
    ap.window = d.window;
    ap.cells_per_window = std::max(1, static_cast<int>(std::lround(d.window / d.stride)));
    ap.normalization = scene.string("analysis.normalization") == "per_mass"
                           ? analysis::Normalization::per_mass
                           : analysis::Normalization::spec;
    ap.hdz_threshold = scene.real("analysis.hdz_threshold");
    ap.min_grains = static_cast<int>(scene.integer("analysis.min_grains"));
    if (scene.is_set("analysis.map_upstream")) ap.map_upstream = scene.real("analysis.map_upstream");
    ap.arrest_fraction = scene.real("analysis.arrest_fraction");
    ana = std::make_unique<analysis::InSituAnalysis>(geom, ap, d.window);
    post = std::make_unique<analysis::AnalysisPost>(ana->geometry(), ana->params());
    analysis_interval = scene.integer("analysis.interval");
    const double dt = scene.real("dem.timestep");
    // The analysis frame nearest each field time; a field time at (or rounding past) the end
    // time takes the run's last frame (the end time is rarely a multiple of the interval).
    const long long last_frame =
        std::max(analysis_interval, (n_steps / analysis_interval) * analysis_interval);
    for (double t : scene.reals("analysis.field_times")) {
      long long st = std::llround(t / dt / analysis_interval) * analysis_interval;
      if (t <= scene.real("run.end_time") + 1e-12) st = std::min(st, last_frame);
      field_steps.insert(std::max(analysis_interval, st));
    }
    const auto& box = scene.reals("analysis.tracer_box");
    if (!box.empty()) {
      tracer_enabled = true;
      const double t_sel = scene.real("analysis.tracer_time");
      tracer_ssel = std::max<long long>(1, std::llround(t_sel / dt));
      tracer_s0 = std::max<long long>(0, std::llround((t_sel - scene.real("analysis.tracer_history")) / dt));
      replay_path = dir + "/replay.h5";
      post->set_tracer_names({"group"});
      if (tracer_selected) ana->set_tracer_groups({{"group", tracer_gids}});
    }
    if (opt.resume) {
      post->load_state(resume_analysis_state);
    } else {
      post->write_header(out);
      out.flush();
    }
  }

  // Device phase: contacts and window sums of the current state; host phase on the worker.
  void analysis_sync(long long step) {
    // The fabric reads the DEM's neighbour rows in place: no contact snapshot is gathered.
    if (cpl && cpl->drag()) {  // the tracked grains' F^f: held forces plus the drag
      cpl->drag()->total_fluid_force(dem->grains(), fluid_force);
      ana->set_fluid_force(fluid_force);
    }
    auto frame = std::make_shared<analysis::AnalysisFrame>(
        ana->compute(dem->grains(), dem->contacts(), dem->time(), step));
    auto diss = dem->dissipated();
    frame->energy_in.dissipated_normal = diss.normal;
    frame->energy_in.dissipated_sliding = diss.sliding;
    frame->energy_in.dissipated_rolling = diss.rolling;
    frame->energy_in.elastic = dem->elastic_energy().total();
    frame->energy_in.work_fluid = cpl ? cpl->fluid_work() : 0.0;
    const bool fields = field_steps.count(step) > 0;
    std::shared_ptr<HostGrains> particles;
    if (fields) {
      particles = std::make_shared<HostGrains>();
      deep_copy_grains(*particles, dem->grains());
    }
    pending_frame = frame;
    pending_particles = particles;
    pending_fields = fields;
  }
  void analysis_async(long long step) {
    auto frame = pending_frame;
    auto particles = pending_particles;
    const bool fields = pending_fields;
    const bool edge_before = post->L_d_at_map_edge();
    post->finalize(*frame);
    if (!edge_before && post->L_d_at_map_edge()) {
      char w[320];
      std::snprintf(
          w, sizeof w,
          "hdz: warning: at t = %.3f s the dead zone reaches the upstream edge of the analysis maps "
          "(%.3f m upstream of the barrier): from now on L_d is a lower bound and alpha the edge's; "
          "set analysis.map_upstream larger to follow it",
          frame->time, post->map_upstream());
      say(w);
    }
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      post->write(*frame, out, fields);
      if (particles) write_particles(out, *particles, step, frame->time, out_path);
      // A reader of the growing file (hdz plot, a live view) sees it as of the last flush: once a
      // second is often enough, and a flush per frame (every 10 steps) was a measurable part of
      // the analysis's cost. Checkpoints and the end of the run flush too.
      if (fields || particles || since(t_last_flush) >= 1.0) {
        out.flush();
        t_last_flush = clock_type::now();
      }
    }
    std::lock_guard<std::mutex> lock(head_mutex);
    headline["L_d"] = frame->zone_s.L_d;
    headline["alpha"] = frame->zone_s.alpha_deg;
    headline["N_Fr"] = frame->N_Fr;
  }
  clock_type::time_point t_last_flush = clock_type::now();
  std::shared_ptr<analysis::AnalysisFrame> pending_frame;
  std::shared_ptr<HostGrains> pending_particles;
  bool pending_fields = false;

  void write_header() {
    out.write_string("/scene/source", scene.source());
    out.write_string("/scene/resolved", scene.resolved_toml());
    out.write_attr("/scene", "hash", scene.hash());
    out.write_attr("/scene", "file", scene.name());
    out.write_attr("/build", "version", std::string(HDZ_VERSION));
    out.write_attr("/build", "git", std::string(hdz::git_version()));
    out.write_attr("/build", "backend", std::string(HDZ_BACKEND));
    out.write_attr("/build", "compiler", std::string(HDZ_CXX_COMPILER));
    out.write_attr("/build", "threads", static_cast<std::int64_t>(ExecSpace().concurrency()));
    out.write_attr("/run", "timestep", scene.real("dem.timestep"));
    out.write_attr("/run", "n_grains", static_cast<std::int64_t>(d.n_grains));
    out.flush();
  }

  void declare_stages() {
    auto* s = dem.get();
    graph.add({"dem.integrate_initial",
               {"grains.f"},
               {"grains.x", "grains.v"},
               nullptr,
               [s](long long) { s->integrate_initial(); },
               nullptr,
               {},
               {}});
    graph.add({"dem.neighbour_update",
               {"grains.x"},
               {"neighbours", "grains.order"},
               nullptr,
               [s](long long) { s->neighbour_update(); },
               nullptr,
               {},
               {}});
    graph.add({"dem.forces",
               {"grains.x", "grains.v", "neighbours"},
               {"grains.f", "history"},
               nullptr,
               [s](long long) { s->compute_forces(); },
               nullptr,
               {},
               {}});
    graph.add({"dem.integrate_final",
               {"grains.f"},
               {"grains.v"},
               nullptr,
               [s](long long) { s->integrate_final(); },
               nullptr,
               {},
               {}});
    if (cpl) {
      const long long nc = coupling_interval;
      graph.add({"coupling.exchange",
                 {"grains.x", "grains.v", "grains.f", "fluid"},
                 {"grains.f", "fluid", "output"},
                 [nc](long long st) { return (st + 1) % nc == 0; },
                 [this](long long st) { exchange(st + 1); },
                 nullptr,
                 {},
                 {}});
    }
    if (ana) {
      // The frame handed from the sync part to the async part is copied into the closure
      // when the async part starts (pending_* are read by run_async before the next sync part).
      const long long na = analysis_interval;
      graph.add({"analysis",
                 {"grains.x", "grains.v", "neighbours"},
                 {"analysis.frame"},
                 [na](long long st) { return (st + 1) % na == 0; },
                 [this](long long st) { analysis_sync(st + 1); },
                 [this](long long st) { analysis_async(st + 1); },
                 {"analysis.frame"},
                 {"output", "analysis.state"}});
    }
    const long long ti = thermo_interval;
    graph.add({"thermo",
               {"grains.x", "grains.v"},
               {"output"},
               [ti](long long st) { return (st + 1) % ti == 0; },
               [this](long long st) { thermo(st + 1); },
               nullptr,
               {},
               {}});
    graph.add({"checkpoint",
               {"grains.x", "grains.v", "history", "output"},
               {"checkpoint"},
               [this](long long) { return checkpoint_due(); },
               [this](long long) { write_checkpoint(); },
               nullptr,
               {},
               {}});
  }

  bool checkpoint_due() const {
    const double every = scene.real("run.checkpoint_interval");
    return every > 0 && since(t_last_chk) > every;
  }

  void thermo(long long step) {
    auto e = dem->energies();
    const double ov = dem->max_overlap_ratio();
    const double wall = since(t_start);
    const double per_step = steps_this_segment > 0 ? wall / steps_this_segment : 0;
    const double gs = per_step > 0 ? dem->n_grains() / per_step : 0;
    const double t = dem->time();
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      out.append("/thermo/step", static_cast<double>(step));
      out.append("/thermo/time", t);
      out.append("/thermo/grains", dem->n_grains());
      out.append("/thermo/E_kt", e.kinetic_translational);
      out.append("/thermo/E_kr", e.kinetic_rotational);
      out.append("/thermo/max_overlap_ratio", ov);
      out.append("/thermo/wall_per_step", per_step);
      out.append("/thermo/grain_steps_per_s", gs);
      out.append("/thermo/grains_removed", static_cast<double>(dem->outflow().grains_removed));
      out.flush();
    }
    if (!opt.quiet) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "%10lld %10.5f %8d %12.5e %12.5e %9.2e %10.3e %9.3e %6lld", step, t,
                    dem->n_grains(), e.kinetic_translational, e.kinetic_rotational, ov, per_step, gs,
                    static_cast<long long>(dem->outflow().grains_removed));
      say(buf);
    }
  }

  void write_checkpoint() {
    write_checkpoint_file(chk_path, make_checkpoint());
    t_last_chk = clock_type::now();
  }

  RunCheckpoint make_checkpoint() {
    graph.drain();
    RunCheckpoint c;
    c.tracer_selected = tracer_selected;
    c.tracer_gids = tracer_gids;
    c.dem = dem->save();
    c.scene_hash = scene.physics_hash();
    if (post) c.analysis_state = post->save_state();
    if (cpl) {
      c.fluid = std::make_shared<coupling::CoupledState>(cpl->save());
      c.slurry_volume0 = slurry_volume0;
    }
    c.wall_s = wall_before + since(t_start);
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      out.flush();
      c.series_rows = series_rows(out);
    }
    return c;
  }

  // At t_sel: choose the group, go back to the snapshot at t_sel - Δ and replay (deterministic:
  // the same trajectory, now with the group's equivalent-grain history recorded).
  long long select_and_replay() {
    graph.drain();
    const auto& b = scene.reals("analysis.tracer_box");
    const auto& rr = scene.reals("analysis.tracer_radius");
    tracer_gids = analysis::select_in_box(dem->grains(), {b[0], b[1], b[2]}, {b[3], b[4], b[5]},
                                          rr.empty() ? 0.0 : rr[0], rr.empty() ? 1e30 : rr[1],
                                          static_cast<int>(scene.integer("analysis.tracer_count")));
    tracer_selected = true;
    const double t_sel = dem->time();
    RunCheckpoint c = read_checkpoint(replay_path);
    dem->restore(c.dem);
    if (cpl && c.fluid) cpl->restore(*dem, *c.fluid);
    skip_past_fluid_fields();
    post->load_state(c.analysis_state);
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      truncate_series(out, c.series_rows);
    }
    ana->set_tracer_groups({{"group", tracer_gids}});
    char buf[256];
    std::snprintf(
        buf, sizeof buf,
        "hdz: tracked group: %zu grains in the box at t_sel = %.4g s; replaying from t = %.4g s to record "
        "their past",
        tracer_gids.size(), t_sel, dem->time());
    say(buf);
    return c.dem.step;
  }

  void show_progress(long long step) {
    if (!progress || since(t_last_progress) < 0.5) return;
    t_last_progress = clock_type::now();
    const double wall = since(t_start);
    const double rate = steps_this_segment / std::max(wall, 1e-9);
    const double eta = (n_steps - step) / std::max(rate, 1e-9);
    char buf[256];
    std::snprintf(buf, sizeof buf, "\r\033[Kstep %lld/%lld (%.1f%%) t = %.4f s  %.2f M grain-steps/s  ETA %s",
                  step, n_steps, 100.0 * step / std::max<long long>(n_steps, 1), dem->time(),
                  rate * dem->n_grains() / 1e6, fmt_duration(eta).c_str());
    std::string line = buf;
    {
      std::lock_guard<std::mutex> lock(head_mutex);
      for (const char* k : {"L_d", "alpha", "N_Fr"}) {
        auto it = headline.find(k);
        if (it != headline.end() && std::isfinite(it->second)) {
          std::snprintf(buf, sizeof buf, "  %s = %.3g", k, it->second);
          line += buf;
        }
      }
    }
    std::fputs(line.c_str(), stderr);
    std::fflush(stderr);
  }

  RunResult run() {
    RunResult res;
    t_start = t_last_chk = t_last_progress = clock_type::now();
    say("hdz " + std::string(HDZ_VERSION) + " (" + hdz::git_version() + ", " + HDZ_BACKEND + ", " +
        std::to_string(ExecSpace().concurrency()) + " threads): scene " + scene.name() + " hash " +
        scene.hash());
    say("hdz: deterministic: the same scene, seed, build and thread count give the same answer (state hash "
        "at the end)");
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "hdz: %d grains, dt = %.3g s (%.3f of the Rayleigh time), %lld steps to t = %.4g s",
                  dem->n_grains(), scene.real("dem.timestep"), d.dt_fraction, n_steps,
                  n_steps * scene.real("dem.timestep"));
    say(buf);
    if (!opt.quiet)
      say("      step       time   grains         E_kt         E_kr  ovl/r_max   wall/step  grain-st/s   "
          "lost");
    long long step = start_step;
    for (; step < n_steps && !g_stop.load(); ++step) {
      if (opt.stop_after_steps > 0 && steps_this_segment >= opt.stop_after_steps) break;
      if (tracer_enabled && !tracer_selected && step == tracer_s0)
        write_checkpoint_file(replay_path, make_checkpoint());
      graph.execute(step);
      ++steps_this_segment;
      show_progress(step + 1);
      if (tracer_enabled && !tracer_selected && step + 1 == tracer_ssel) step = select_and_replay() - 1;
    }
    graph.drain();
    const bool interrupted = step < n_steps;
    if (!interrupted) write_final_fluid_fields(step);
    if (progress) std::fputs("\r\033[K", stderr);
    res.steps = step;
    res.simulated_s = dem->time();
    res.wall_s = wall_before + since(t_start);
    res.completed = !interrupted;
    res.state_hash = state_hash();
    if (post) {
      std::lock_guard<std::mutex> lock(out_mutex);
      post->write_run_end(out, tracer_selected ? scene.real("analysis.tracer_time") : analysis::nan);
      std::lock_guard<std::mutex> lock2(head_mutex);
      for (auto& [k, v] : post->summary()) headline[k] = v;
    }
    // Always leave a checkpoint: an interrupted run resumes from it, a finished one can be extended.
    write_checkpoint();
    say("hdz: checkpoint " + chk_path);
    say("hdz: stage timings\n" + graph.report());
    if (cpl && exch_prof.exchanges > 0) say(exch_prof.report());
    write_summary(res, interrupted);
    if (post) say(headline_text());
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      out.write_attr("/run", "completed", static_cast<std::int64_t>(!interrupted));
      out.write_attr("/run", "state_hash", res.state_hash);
      if (cpl) write_fluid_xdmf();
      if (interrupted)
        out.flush();  // stays NAME.partial: never mistaken for complete
      else
        out.close();
    }
    res.output_file = interrupted ? out_path + ".partial" : out_path;
    res.summary_file = summary_path;
    res.checkpoint_file = chk_path;
    if (interrupted) {
      say("hdz: interrupted at step " + std::to_string(step) +
          (g_signal ? " by signal " + std::to_string(g_signal.load()) : "") + "; resume with: " +
          (opt.resume_command.empty() ? "hdz run " + scene.name() + " --resume" : opt.resume_command));
      res.exit_code = 130;
    } else {
      say("hdz: finished: " + res.output_file);
    }
    std::snprintf(buf, sizeof buf,
                  "hdz: %lld steps, %.4g s simulated in %.1f s wall (%.3g grain-steps/s); state hash %s",
                  res.steps, res.simulated_s, res.wall_s,
                  steps_this_segment * double(dem->n_grains()) / std::max(since(t_start), 1e-9),
                  res.state_hash.c_str());
    say(buf);
    return res;
  }

  // ParaView index of the fluid snapshots (NAME_fluid.xmf next to NAME.h5).
  void write_fluid_xdmf() {
    std::vector<cfd::FieldSnapshot> snaps;
    out.flush();
    if (!out.exists("/fluid/fields")) return;
    for (auto& c : out.children("/fluid/fields"))
      snaps.push_back({"/fluid/fields/" + c, std::stoll(c) * scene.real("dem.timestep")});
    cfd::write_xdmf(dir + "/" + name + "_fluid.xmf", name + ".h5", cpl->fluid().grid(), snaps);
  }

  std::string headline_text() {
    std::lock_guard<std::mutex> lock(head_mutex);
    auto v = [&](const char* k) {
      auto it = headline.find(k);
      return it == headline.end() ? std::nan("") : it->second;
    };
    char note[160];
    std::string arrest, edge;
    if (std::isfinite(v("flow_t_arrest"))) {
      std::snprintf(note, sizeof note, " (the last frame while the flow moved; it stopped at t = %.4f s)",
                    v("flow_t_arrest"));
      arrest = note;
    }
    if (v("hdz_L_d_at_map_edge") > 0) {
      std::snprintf(note, sizeof note, "; at the map's upstream edge %.3f m from t = %.3f s: a lower bound",
                    v("hdz_map_upstream"), v("hdz_t_map_edge"));
      edge = note;
    }
    char buf[1024];
    std::snprintf(
        buf, sizeof buf,
        "hdz: HDZ headline figures\n"
        "  impact of the front at t = %.3f s; pre-impact flow: h = %.4f m, v = %.3f m/s, N_Fr = %.2f, "
        "H_B/h = %.2f\n"
        "  dead zone at t = %.4f s%s: L_d = %.3f m (largest while moving %.3f m%s), alpha = %.1f deg, "
        "rotational share %.3f\n"
        "  T_s(x) sigmoid on the bottom layer: x_i = %.3f m, d = %.3g m, R2 = %.3f, delta = %.3g m, Q = "
        "%.3g\n"
        "  fabric: principal direction %.1f deg, anisotropy %.3f; energy closure (largest, relative) %.3g",
        v("flow_t_impact"), v("flow_h_pre_impact"), v("flow_v_pre_impact"), v("flow_N_Fr_pre_impact"),
        v("flow_HB_over_h_pre_impact"), v("hdz_time"), arrest.c_str(), v("hdz_L_d"), v("hdz_L_d_max"),
        edge.c_str(), v("hdz_alpha_deg"), v("hdz_Tr_share"), v("fit_space_x_i"), v("fit_space_d"),
        v("fit_space_R2"), v("fit_space_delta"), v("fit_space_Q"), v("fabric_principal_deg"),
        v("fabric_anisotropy"), v("energy_closure_rel_max"));
    return buf;
  }

  std::string state_hash() const {
    auto h = dem->save().grains;
    std::uint64_t x = 1469598103934665603ull;
    auto mix = [&](const void* p, size_t n) {
      auto c = static_cast<const unsigned char*>(p);
      for (size_t i = 0; i < n; ++i) x = (x ^ c[i]) * 1099511628211ull;
    };
    for (int i = 0; i < h.n_owned; ++i) {
      mix(&h.gid(i), sizeof(std::int64_t));
      for (int k = 0; k < 3; ++k) {
        mix(&h.x(i, k), 8);
        mix(&h.v(i, k), 8);
        mix(&h.w(i, k), 8);
      }
    }
    char buf[20];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(x));
    return buf;
  }

  void write_summary(const RunResult& r, bool interrupted) {
    std::ostringstream js;
    const double gs = r.wall_s > 0 ? double(r.steps - 0) * dem->n_grains() / r.wall_s : 0;
    js << "{\n";
    js << "  \"scene\": \"" << scene.name() << "\",\n";
    js << "  \"scene_hash\": \"" << scene.hash() << "\",\n";
    js << "  \"status\": \"" << (interrupted ? "interrupted" : "completed") << "\",\n";
    js << "  \"version\": \"" << HDZ_VERSION << " " << hdz::git_version() << "\",\n";
    js << "  \"backend\": \"" << HDZ_BACKEND << "\",\n";
    js << "  \"threads\": " << ExecSpace().concurrency() << ",\n";
    js << "  \"steps\": " << r.steps << ",\n";
    js << "  \"simulated_s\": " << json_number(r.simulated_s) << ",\n";
    js << "  \"wall_s\": " << json_number(r.wall_s) << ",\n";
    js << "  \"grain_steps_per_s\": " << json_number(gs) << ",\n";
    js << "  \"n_grains\": " << dem->n_grains() << ",\n";
    js << "  \"grains_removed\": " << dem->outflow().grains_removed << ",\n";
    js << "  \"mass_removed_kg\": " << json_number(dem->outflow().mass_removed) << ",\n";
    if (cpl) {
      auto& fl = cpl->fluid();
      const double vol = fl.slurry_volume();
      js << "  \"fluid_cells\": " << fl.grid().n_cells() << ",\n";
      js << "  \"fluid_exchanges\": " << cpl->exchanges() << ",\n";
      js << "  \"fluid_slurry_volume_initial_m3\": " << json_number(slurry_volume0) << ",\n";
      js << "  \"fluid_slurry_volume_m3\": " << json_number(vol) << ",\n";
      js << "  \"fluid_slurry_drained_m3\": " << json_number(cpl->drained_volume()) << ",\n";
      js << "  \"fluid_slurry_volume_rel_change\": "
         << json_number((vol + cpl->drained_volume() - slurry_volume0) / slurry_volume0) << ",\n";
      js << "  \"fluid_front_m\": " << json_number(fl.front_position()) << ",\n";
      js << "  \"fluid_work_on_grains_J\": " << json_number(cpl->fluid_work()) << ",\n";
    }
    {
      std::lock_guard<std::mutex> lock(head_mutex);
      // The live values of the progress line (L_d, alpha, N_Fr of the latest frame) are not
      // summary figures: the hdz_* and flow_* keys are (after the arrest, of the last moving frame).
      for (auto& [k, v] : headline)
        if (k != "L_d" && k != "alpha" && k != "N_Fr") js << "  \"" << k << "\": " << json_number(v) << ",\n";
    }
    js << "  \"state_hash\": \"" << r.state_hash << "\"\n}\n";
    write_atomic(summary_path, js.str());
  }
};

Simulation::Simulation(Scene scene, RunOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->scene = std::move(scene);
  impl_->opt = std::move(options);
  impl_->setup();
}
Simulation::~Simulation() = default;
RunResult Simulation::run() { return impl_->run(); }

}  // namespace hdz
