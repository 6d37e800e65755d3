// Output: the fixed dataset names of /timeseries, /fields/<step>, /fits and /tracers, each series
// and map holding the values of the frames it was written from, and scripts/hdz_plot.py on the
// file both while it is still being written and once complete (skipped, with the reason, where
// no python3 with h5py, matplotlib and numpy is installed).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>

#include <unistd.h>

#include "tests/analysis/synthetic.hpp"

using namespace hdz;
using namespace hdz::analysis;
using namespace hdz::analysis::test;

namespace {

std::vector<HostGrain> bed(double t, Rng& rng) {
  // A moving layer over a static block against the face (x_B = 1.0) and a tracked group.
  std::vector<HostGrain> hg;
  for (int i = 0; i < 120; ++i)
    for (int j = 0; j < 10; ++j)
      for (int l = 0; l < 3; ++l) {
        HostGrain h;
        h.r = 0.002;
        h.x = {0.52 + 0.004 * i, 0.002 + 0.004 * l, 0.002 + 0.004 * j};
        h.gid = (i * 10 + j) * 3 + l;
        if (h.x.z > 0.6 * (h.x.x - 0.85)) {
          const double speed = (1.0 - t) * rng.uniform(0.5, 1.5);
          h.v = speed * rng.direction();
          h.w = rng.uniform(0, 50) * rng.direction();
        }
        hg.push_back(h);
      }
  return hg;
}

// A Python with h5py, matplotlib and numpy: the one on PATH, else Debian's own (the packages the
// README installs live there even when another python3 comes first on PATH). Empty if none.
std::string plotting_python() {
  for (const char* py : {"python3", "/usr/bin/python3"}) {
    const std::string probe = std::string(py) + " -c 'import h5py, matplotlib, numpy' >/dev/null 2>&1";
    if (std::system(probe.c_str()) == 0) return py;
  }
  return "";
}

}  // namespace

TEST(AnalysisOutput, FixedNamesAndPlotScript) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("hdz_analysis_output_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "run.h5").string();
  const std::string python = plotting_python();

  AnalysisGeometry geom;
  geom.x_B = 1.0;
  geom.W = 0.012;
  geom.x_gauge = 0.6;
  AnalysisParams p;
  p.window = 0.008;
  InSituAnalysis an(geom, p, 0.0);
  an.set_tracer_groups({{"crest", {10, 11, 12, 400, 401}}});
  AnalysisPost post(an.geometry(), an.params());
  post.set_tracer_names({"crest"});
  const int n_frames = 6;
  std::int64_t last_step = 0;
  std::vector<AnalysisFrame> frames;
  {
    io::H5File file(path, io::H5File::Mode::create);
    post.write_header(file);
    Rng rng(8);
    for (int f = 0; f < n_frames; ++f) {
      const double t = 0.1 * f;
      auto frame = an.compute(make_grains(bed(t, rng)), ContactSnapshot{}, t, 10 * f);
      frame.energy_in.dissipated_normal = 0.01 * f;
      post.finalize(frame);
      post.write(frame, file, f == 0 || f == n_frames - 1);
      last_step = frame.step;
      frames.push_back(frame);
    }
    file.flush();
    // The run is still writing: the plot script must read the .partial file.
    if (!python.empty()) {
      const std::string cmd = python + " " HDZ_SOURCE_DIR "/scripts/hdz_plot.py --figures timeseries " +
                              path + ".partial --out " + (dir / "live").string() + " >/dev/null 2>&1";
      EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
      EXPECT_TRUE(fs::exists(dir / "live" / "timeseries_Ld_alpha.png"));
    }
    post.write_run_end(file);
    file.close();
  }

  io::H5File in(path, io::H5File::Mode::read);
  for (const char* name : {"time", "L_d", "alpha", "h", "v", "N_Fr", "Ts_max", "Tt_mean", "Tr_mean",
                           "Tr_share", "E_kt", "E_kr", "E_p", "E_dissipated", "energy_closure"}) {
    const std::string ds = std::string("/timeseries/") + name;
    ASSERT_TRUE(in.exists(ds)) << ds;
    EXPECT_EQ(in.rows(ds), static_cast<std::uint64_t>(n_frames)) << ds;
  }
  EXPECT_EQ(in.dims("/timeseries/xi_c"), (std::vector<std::uint64_t>{n_frames, 36}));
  // Each series holds the frames' values, in frame order, bit for bit (NaN where the frame has
  // NaN: alpha and the fits of frames without a dead zone).
  using Get = std::function<double(const AnalysisFrame&)>;
  const std::vector<std::pair<const char*, Get>> series = {
      {"time", [](const AnalysisFrame& f) { return f.time; }},
      {"step", [](const AnalysisFrame& f) { return double(f.step); }},
      {"L_d", [](const AnalysisFrame& f) { return f.zone_s.L_d; }},
      {"alpha", [](const AnalysisFrame& f) { return f.zone_s.alpha_deg; }},
      {"h", [](const AnalysisFrame& f) { return f.h; }},
      {"v", [](const AnalysisFrame& f) { return f.v; }},
      {"N_Fr", [](const AnalysisFrame& f) { return f.N_Fr; }},
      {"Ts_max", [](const AnalysisFrame& f) { return f.Ts_max; }},
      {"Tt_mean", [](const AnalysisFrame& f) { return f.Tt_mean; }},
      {"Tr_mean", [](const AnalysisFrame& f) { return f.Tr_mean; }},
      {"Tr_share", [](const AnalysisFrame& f) { return f.Tr_share; }},
      {"E_kt", [](const AnalysisFrame& f) { return f.E_kt; }},
      {"E_kr", [](const AnalysisFrame& f) { return f.E_kr; }},
      {"E_p", [](const AnalysisFrame& f) { return f.E_p; }},
      {"E_dissipated", [](const AnalysisFrame& f) { return f.energy_in.total_dissipated(); }},
      {"energy_closure", [](const AnalysisFrame& f) { return f.energy_closure; }},
  };
  auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
  int nonzero = 0;
  for (const auto& [name, get] : series) {
    const auto v = in.read_doubles(std::string("/timeseries/") + name);
    ASSERT_EQ(v.size(), frames.size()) << name;
    for (std::size_t k = 0; k < v.size(); ++k) {
      EXPECT_TRUE(same(v[k], get(frames[k])))
          << name << "[" << k << "] = " << v[k] << ", frame " << get(frames[k]);
      nonzero += std::isfinite(v[k]) && v[k] != 0.0;
    }
  }
  EXPECT_GT(nonzero, 40) << "the frames' series are mostly nonzero, so equality says something";
  {
    const auto xi = in.read_doubles("/timeseries/xi_c");
    ASSERT_EQ(xi.size(), frames.size() * 36);
    for (std::size_t k = 0; k < frames.size(); ++k)
      for (int b = 0; b < 36; ++b)
        EXPECT_TRUE(same(xi[36 * k + b], frames[k].fabric.xi_c[b])) << k << "," << b;
  }
  const WindowGrid& g = an.grid();
  const std::string fd = "/fields/" + std::to_string(last_step) + "/";
  for (const char* name : {"T_s", "T_t", "T_r", "T_sN", "T_tN", "T_rN", "count", "phi", "vx", "vz", "hdz_s"})
    EXPECT_EQ(in.dims(fd + name), (std::vector<std::uint64_t>{static_cast<std::uint64_t>(g.nwz()),
                                                              static_cast<std::uint64_t>(g.nwx())}))
        << name;
  // The maps of the first and last frames, row-major (z rows, x fastest) as the frames hold them.
  for (const AnalysisFrame* f : {&frames.front(), &frames.back()}) {
    const std::string d = "/fields/" + std::to_string(f->step) + "/";
    const std::vector<std::pair<const char*, const std::vector<double>*>> maps = {
        {"T_s", &f->T_s},   {"T_t", &f->T_t},     {"T_r", &f->T_r}, {"T_sN", &f->T_sN}, {"T_tN", &f->T_tN},
        {"T_rN", &f->T_rN}, {"count", &f->count}, {"phi", &f->phi}, {"vx", &f->vx},     {"vz", &f->vz}};
    for (const auto& [name, ref] : maps) {
      const auto v = in.read_doubles(d + name);
      ASSERT_EQ(v.size(), ref->size()) << d << name;
      int diff = 0;
      for (std::size_t q = 0; q < v.size(); ++q) diff += !same(v[q], (*ref)[q]);
      EXPECT_EQ(diff, 0) << d << name;
    }
  }
  EXPECT_FALSE(in.exists("/fields/10/T_s"));  // maps only where asked
  // The headline block (0.1 s blocks of the frames every 0.1 s: two frames each) and its mean maps.
  ASSERT_TRUE(post.has_headline());
  {
    const AnalysisFrame h = post.headline_frame();
    for (const auto& [name, ref] : std::vector<std::pair<const char*, const std::vector<double>*>>{
             {"T_s", &h.T_s}, {"T_sN", &h.T_sN}, {"T_r", &h.T_r}, {"count", &h.count}}) {
      const auto v = in.read_doubles(std::string("/headline/") + name);
      ASSERT_EQ(v.size(), ref->size()) << name;
      int diff = 0;
      for (std::size_t q = 0; q < v.size(); ++q) diff += !same(v[q], (*ref)[q]);
      EXPECT_EQ(diff, 0) << "/headline/" << name;
    }
    EXPECT_FALSE(in.exists("/headline/phi"));  // the block keeps no solid fraction
    const auto s = post.summary();
    EXPECT_EQ(in.read_doubles("/headline/L_d_alpha")[0], s.at("hdz_L_d"));
    EXPECT_EQ(s.at("hdz_window_frames"), 2.0);
  }
  EXPECT_EQ(in.read_attr_string("/fields/0", "normalization"), "spec");
  EXPECT_EQ(in.dims("/fits/space/params"), (std::vector<std::uint64_t>{n_frames, 4}));
  EXPECT_TRUE(in.exists("/fits/time/0/params"));
  EXPECT_EQ(in.rows("/tracers/crest/E_kt"), static_cast<std::uint64_t>(n_frames));
  const auto dEp = in.read_doubles("/tracers/crest/dE_p");
  ASSERT_EQ(dEp.size(), static_cast<std::size_t>(n_frames));
  EXPECT_EQ(dEp.back(), 0.0);  // relative to t_sel = the last frame
  const auto Ed = in.read_doubles("/timeseries/E_dissipated");
  EXPECT_NEAR(Ed.back(), 0.05, 1e-15);
  EXPECT_EQ(in.read_attr_string("/analysis", "temperature_normalization"), "spec: 1/(D N_r sum m)");

  if (python.empty()) {
    fs::remove_all(dir);
    GTEST_SKIP() << "the file's names and values were checked; scripts/hdz_plot.py was not run: no "
                    "python3 with h5py, matplotlib and numpy (python3-h5py python3-matplotlib)";
  }
  {
    const std::string cmd = python + " " HDZ_SOURCE_DIR "/scripts/hdz_plot.py " + path + " --out " +
                            (dir / "final").string() + " >/dev/null 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    for (const char* png : {"timeseries_Ld_alpha.png", "energy_budget.png", "tracers.png", "Ts_monitored.png",
                            "headline_maps.png", "headline_profile.png"})
      EXPECT_TRUE(fs::exists(dir / "final" / png)) << png;
    EXPECT_TRUE(fs::exists(dir / "final" / ("maps_" + std::to_string(last_step) + ".png")));
    EXPECT_TRUE(fs::exists(dir / "final" / ("profile_" + std::to_string(last_step) + ".png")));
  }
  if (std::getenv("HDZ_TEST_KEEP_OUTPUT"))
    std::printf("kept %s\n", dir.string().c_str());  // to look at the figures
  else
    fs::remove_all(dir);
}
