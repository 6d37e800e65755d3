// The hdz driver: a thin main() over the library. "hdz run [SCENE]" and "hdz check SCENE".
// Exit status on an error: 2 for bad input (a scene or a grain file, one "file:line: ..." line),
// 1 for any other failure; a run's own status otherwise (0 finished, 130 interrupted, 3 stopped
// by a blow-up: hdz::kExitBlowUp, docs/run_loop.md).
#include <CLI/CLI.hpp>
#include <Kokkos_Core.hpp>
#include <cstdio>
#include <exception>

#include "hdz/config.hpp"
#include "src/dem/deposition.hpp"
#include "src/io/grain_import.hpp"
#include "src/io/scene.hpp"
#include "src/run/params.hpp"
#include "src/run/simulation.hpp"
#if HDZ_ENABLE_MPI
#include <mpi.h>

#include "src/parallel/mpi_decomposition.hpp"
#endif
#if defined(HDZ_SANITIZE_address)
#include <sanitizer/lsan_interface.h>
#endif

namespace {

hdz::Scene load(const std::string& path, const std::vector<std::string>& sets) {
  hdz::Scene s = path.empty() ? hdz::Scene::from_string(hdz::default_scene_text(),
                                                        "default scene (inputs/demo_dry.toml)")
                              : hdz::Scene::from_file(path);
  for (const auto& kv : sets) {
    auto eq = kv.find('=');
    if (eq == std::string::npos) throw hdz::SceneError("--set " + kv + ": expected KEY=VALUE");
    s.set(kv.substr(0, eq), kv.substr(eq + 1));
  }
  return s;
}

int run_main(int argc, char** argv) {
  CLI::App app{"hdz: coupled CFD-DEM debris flows against a barrier, with in-situ dead-zone analysis"};
  app.require_subcommand(1);
  std::string scene_path;
  std::vector<std::string> sets;
  hdz::RunOptions opt;
  bool no_progress = false;

  auto* run = app.add_subcommand("run", "run a scene (no argument: the embedded default scene)");
  run->add_option("scene", scene_path, "scene file (TOML)");
  run->add_option("--set", sets, "override a scene key, e.g. --set run.end_time=0.5");
  run->add_option("--out", opt.output_dir, "output directory (default: run.output_dir/scene.name)");
  run->add_flag("--resume", opt.resume, "continue from the run's checkpoint");
  run->add_flag("--no-progress", no_progress, "no progress line");
  run->add_flag("--quiet", opt.quiet, "no thermo lines");
  run->add_option("--stop-after", opt.stop_after_steps,
                  "stop after N steps with a checkpoint (batch segments)");

  auto* check = app.add_subcommand("check", "validate a scene and print it resolved, with derived values");
  check->add_option("scene", scene_path, "scene file (TOML); none: the default scene");
  check->add_option("--set", sets, "override a scene key");

  auto* schema =
      app.add_subcommand("schema", "print every scene key (type, default, range, unit) as Markdown");

  CLI11_PARSE(app, argc, argv);
  if (*schema) {
    std::fputs(hdz::schema_markdown().c_str(), stdout);
    return 0;
  }

  int rank = 0, size = 1;
#if HDZ_ENABLE_MPI
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
#endif
  try {
    hdz::Scene scene = load(scene_path, sets);
    // The one resolution of the scene into typed parameters; rejects before any work starts.
    hdz::RunParams params = hdz::resolve(scene);
    if (*check) {
      if (rank == 0) std::fputs(hdz::describe(scene, params).c_str(), stdout);
      return 0;
    }
#if HDZ_ENABLE_MPI
    // mpirun -np N hdz run: the DEM's domain in N slabs along x (docs/parallel.md, "hdz run on
    // ranks"); every rank runs the same Simulation, rank 0 writes the output.
    std::shared_ptr<hdz::parallel::MpiDecomposition> decomposition;
    if (size > 1) {
      decomposition = std::make_shared<hdz::parallel::MpiDecomposition>(MPI_COMM_WORLD);
      opt.decomposition = decomposition;
      opt.ranks = decomposition.get();
      if (rank != 0) no_progress = true;
    }
#endif
    opt.progress = no_progress ? 0 : -1;
    // The same command with --resume (and without --stop-after): the scene overrides and the
    // output folder must be given again for the checkpoint's scene hash to match.
    opt.resume_command = size > 1 ? "mpirun -np " + std::to_string(size) + " hdz run" : "hdz run";
    if (!scene_path.empty()) opt.resume_command += " " + scene_path;
    for (const auto& kv : sets) opt.resume_command += " --set " + kv;
    if (!opt.output_dir.empty()) opt.resume_command += " --out " + opt.output_dir;
    opt.resume_command += " --resume";
    hdz::install_signal_handlers();
    hdz::Simulation sim(std::move(params), std::move(scene), opt);
    auto res = sim.run();
    return res.exit_code;
  } catch (const hdz::SceneError& e) {
    // Bad input is found by every rank alike (the scene is read before any exchange): said once.
    if (rank == 0) std::fprintf(stderr, "hdz: error: %s\n", e.what());
    return 2;
  } catch (const hdz::io::ImportError& e) {
    // A bad grain file is bad input like a bad scene: the same status, 2 (1 is for failures
    // of the run itself).
    if (rank == 0) std::fprintf(stderr, "hdz: error: %s\n", e.what());
    return 2;
  } catch (const hdz::dem::DepositionCancelled&) {
    std::fprintf(stderr, "hdz: interrupted while generating the sample; nothing was written\n");
    return 130;
  } catch (const std::exception& e) {
    if (size > 1) {
      // One rank's failure: the others wait in the next exchange; end them all.
      std::fprintf(stderr, "hdz: error: rank %d of %d: %s\n", rank, size, e.what());
#if HDZ_ENABLE_MPI
      MPI_Abort(MPI_COMM_WORLD, 1);
#endif
    } else {
      std::fprintf(stderr, "hdz: error: %s\n", e.what());
    }
    return 1;
  }
}

// The sanitizer build (docs/sanitizers.md): Open MPI keeps what MPI_Init allocates to the end of
// the process, and LeakSanitizer cannot match those blocks to a suppression (its fast unwinder
// stops at the first frame of a library built without frame pointers), so what MPI's start-up
// and shut-down allocate on this thread is left out of the leak check; all else stays in it.
#if HDZ_ENABLE_MPI
void leak_check(bool on) {
#if defined(HDZ_SANITIZE_address)
  if (on)
    __lsan_enable();
  else
    __lsan_disable();
#else
  (void)on;
#endif
}
#endif

}  // namespace

int main(int argc, char** argv) {
#if HDZ_ENABLE_MPI
  leak_check(false);
  MPI_Init(&argc, &argv);
  leak_check(true);
#endif
  int rc;
  {
    Kokkos::ScopeGuard kokkos(argc, argv);
    rc = run_main(argc, argv);
  }
#if HDZ_ENABLE_MPI
  leak_check(false);
  MPI_Finalize();
  leak_check(true);
#endif
  return rc;
}
