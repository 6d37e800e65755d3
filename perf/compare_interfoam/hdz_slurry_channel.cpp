// The slurry-only control of the wet scenes: a scene's channel (grid, barrier, slope, slurry, air,
// outflow drain) with its sample box filled with slurry and no grains, run by the fluid solver
// alone. A wet scene with no grains is refused by the scene resolver (a run needs a sample), so
// this program takes the fluid's parameters from the resolved scene and runs the fluid itself.
// The slurry fills [0, L_p] x [0, W] x [0, fill], fill = fluid.fill_height if the scene sets it,
// else the sample box's height H_p (there are no grains to take a top from). The step is the
// coupled run's: the exchange interval N_c dt, split into as many sub-steps as the fluid's
// stability limit asks (or --dt). Prints the front on the bed, the column at the back wall, the
// kinetic energy of the slurry, the largest speed and the slurry volume every --every seconds, and
// where the kinetic energy has fallen below --ke-frac of its peak.
//   hdz_slurry_channel [SCENE.toml (default: the embedded demo)] [--end 3] [--every 0.05]
//                      [--dt S] [--set key=value ...] [--ke-frac 1e-3]
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "src/cfd/fluid_solver.hpp"
#include "src/io/scene.hpp"
#include "src/run/params.hpp"

namespace {

// Kinetic energy of the slurry, sum over cells of alpha rho |u|^2 / 2 V (cell-centred velocity),
// and the largest speed of a slurry cell (alpha >= 0.5; the air above moves faster).
void slurry_motion(const hdz::cfd::FluidSolver& s, double& ke, double& umax) {
  const auto a = s.host_cell_field(s.alpha());
  const auto ux = s.host_cell_velocity(0), uy = s.host_cell_velocity(1), uz = s.host_cell_velocity(2);
  const double V = s.grid().cell_volume(), rho = s.params().rho_slurry;
  ke = umax = 0.0;
  for (std::size_t c = 0; c < a.size(); ++c) {
    const double u2 = ux[c] * ux[c] + uy[c] * uy[c] + uz[c] * uz[c];
    ke += 0.5 * rho * a[c] * u2 * V;
    if (a[c] >= 0.5) umax = std::max(umax, std::sqrt(u2));
  }
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::string path;
  double end = 3.0, every = 0.05, dt_user = 0.0, ke_frac = 1e-3;
  std::vector<std::string> sets;
  for (int a = 1; a < argc; ++a) {
    const std::string k = argv[a];
    const bool has = a + 1 < argc;
    if (k == "--end" && has)
      end = std::atof(argv[++a]);
    else if (k == "--every" && has)
      every = std::atof(argv[++a]);
    else if (k == "--dt" && has)
      dt_user = std::atof(argv[++a]);
    else if (k == "--ke-frac" && has)
      ke_frac = std::atof(argv[++a]);
    else if (k == "--set" && has)
      sets.push_back(argv[++a]);
    else
      path = k;
  }
  hdz::Scene scene = path.empty() ? hdz::Scene::from_string(hdz::wet_demo_scene_text(), "demo.toml")
                                  : hdz::Scene::from_file(path);
  for (const auto& kv : sets) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) {
      std::fprintf(stderr, "--set wants key=value, got '%s'\n", kv.c_str());
      return 2;
    }
    scene.set(kv.substr(0, eq), kv.substr(eq + 1));
  }
  const hdz::RunParams prm = hdz::resolve(scene);
  const hdz::GeometryParams& geo = prm.geometry;
  const double fill = prm.fluid.fill_height ? *prm.fluid.fill_height : geo.sample_height;
  hdz::cfd::FluidSolver s(prm.fluid.params);
  hdz::cfd::Box box;
  box.hi[0] = geo.sample_length;
  box.hi[1] = geo.width;
  box.hi[2] = fill;
  s.set_slurry_box(box);
  const auto& g = s.grid();
  const double T = dt_user > 0 ? dt_user : prm.coupling.exchange_duration;
  std::printf(
      "slurry channel: %d x %d x %d cells of %.4g m, slurry tau0 %g Pa kappa %g n %g, cap %g Pa s (%s), "
      "box %.3f x %.3f x %.4f m, barrier at %.3f m (height %.3f), drain at %.3f m, step %.3g s\n",
      g.n[0], g.n[1], g.n[2], g.h[0], prm.fluid.params.slurry.tau0, prm.fluid.params.slurry.kappa,
      prm.fluid.params.slurry.n, prm.fluid.params.slurry.mu_max, prm.fluid.regularization.c_str(),
      geo.sample_length, geo.width, fill, geo.barrier_x, geo.barrier_height, geo.x_end, T);
  const double v0 = s.slurry_volume();
  double drained = 0.0, ke_peak = 0.0, t_arrest = -1.0, next = 0.0;
  long steps = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::printf(
      "# t[s] front[m] column[m] ke[J] ke/peak slurry_max_speed[m/s] volume_rel_change drained[m^3]\n");
  while (s.time() < end - 1e-12) {
    const int nsub = std::max(1, static_cast<int>(std::ceil(T / s.stable_dt() - 1e-9)));
    for (int q = 0; q < nsub; ++q, ++steps) s.step(T / nsub);
    drained += s.drain_beyond(prm.coupling.params.drain_x);
    double ke = 0.0, umax = 0.0;
    slurry_motion(s, ke, umax);
    ke_peak = std::max(ke_peak, ke);
    if (t_arrest < 0 && s.time() > 0.1 && ke < ke_frac * ke_peak) t_arrest = s.time();
    if (s.time() >= next - 1e-9) {
      std::printf("%.4f %.4f %.4f %.4e %.3e %.4f %.2e %.3e\n", s.time(), s.front_position(),
                  s.column_height(), ke, ke_peak > 0 ? ke / ke_peak : 0.0, umax,
                  (s.slurry_volume() + drained - v0) / v0, drained);
      std::fflush(stdout);
      next += every;
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("steps %ld wall %.1f s\n", steps, wall);
  if (t_arrest > 0)
    std::printf("arrest: kinetic energy below %.1e of its peak at t = %.3f s\n", ke_frac, t_arrest);
  else
    std::printf("arrest: kinetic energy not below %.1e of its peak by t = %.3f s\n", ke_frac, s.time());
  std::printf("front %.6f\ncolumn_height %.4f\n", s.front_position(), s.column_height());
  return 0;
}
