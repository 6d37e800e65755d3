// The run's health check: finds a blow-up (a state that is no longer physics) so that the run
// stops with one message naming what, where, which grains or cells and the step, instead of
// carrying NaNs into the output and over the last good checkpoint (docs/run_loop.md, "Blow-ups").
//
// Two phases, each a list of named checks:
//  - grains: at the health cadence (every run.thermo_interval steps, before the thermo row) and
//    before every checkpoint. The built-in check is one parallel_reduce over the grains of one
//    number, the worst of: the largest overlap / radius of each grain's contacts and walls, and
//    +inf for a grain whose position, velocity, spin, force or torque is not finite. Only when it
//    exceeds the bound does a second, host-side pass name the grains (the cost of a blow-up does
//    not matter; the cost of a healthy check does).
//  - exchange: after every fluid exchange of a wet run. The built-in check looks for a non-finite
//    velocity, pressure or volume fraction in any cell, and for a CFL breach that the sub-stepping
//    cannot absorb: the next exchange would need more than the coupling's max_substeps.
//
// Another check is added with add(), e.g. a coupling-specific one (the drag stiffness
// K = beta T / m of each grain, from the coupling's per-grain drag state): it reads what it
// needs through the HealthContext and appends a HealthFinding with the grains (global ids) and
// the cells it names; the run does the rest (the message, the exit status, the checkpoint kept).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "src/core_base/rank_reduction.hpp"
#include "src/coupling/coupled_fluid.hpp"
#include "src/dem/dem_solver.hpp"

namespace hdz {

/// Bounds of the built-in checks.
struct HealthLimits {
  /// Largest overlap of a contact, as a fraction of the smaller radius (of the grain's radius
  /// against a wall), above which the state is a blow-up (run.blowup_overlap). A wall contact
  /// deeper than the radius (the centre behind the wall) is reported as a grain through the wall.
  double overlap_fraction = 0.3;
  /// At most this many grains or cells are named per finding (the count says how many there are).
  int max_named = 5;
};

/// One thing found wrong.
struct HealthFinding {
  std::string check;    ///< the check's name: "grains.finite", "grains.overlap", "grains.walls", ...
  std::string what;     ///< one clause: what is wrong and where, with the value and its bound
  long long count = 0;  ///< how many grains (contacts, cells) are affected in all
  std::vector<std::int64_t> grains;       ///< global ids of the grains named (at most max_named)
  std::vector<std::array<int, 3>> cells;  ///< fluid cells (i, j, k) named (at most max_named)
  double value = 0, bound = 0;            ///< the worst value found and its bound
};

/// The findings of one check of the state at `step`.
struct HealthReport {
  long long step = 0;
  double time = 0;
  std::vector<HealthFinding> findings;
  bool ok() const { return findings.empty(); }
  /// One line: "blow-up at step N (t = ... s): <finding>; <finding>".
  std::string message() const;
};

/// What a check may read. fluid is null in a dry run (and in the grains phase of a wet run it is
/// the fluid as of the last exchange).
struct HealthContext {
  const dem::DemSolver& dem;
  const coupling::CoupledFluid* fluid;
  double exchange_duration;  ///< T = N_c dt of the exchange [s] (0 in a dry run)
  const HealthLimits& limits;
};

/// The fluid cell that holds position x (clamped to the grid), for a check that names cells.
std::array<int, 3> cell_of(const cfd::MacGrid& g, Vec3 x);
/// "(x, y, z) m" with 4 significant digits, for the findings' text.
std::string where(Vec3 x);

/// Thrown by the run's stages when a check fails; the run ends by it (Simulation, run()).
class BlowUp : public std::runtime_error {
 public:
  explicit BlowUp(HealthReport r) : std::runtime_error(r.message()), report(std::move(r)) {}
  HealthReport report;
};

class HealthCheck {
 public:
  enum class Phase { grains, exchange };
  using Check = std::function<void(const HealthContext&, std::vector<HealthFinding>&)>;

  /// The built-in checks: grains.state (non-finite, overlap, through a wall) in the grains phase,
  /// fluid.state (non-finite, CFL) in the exchange phase.
  explicit HealthCheck(HealthLimits limits);

  /// The extension point: a check run in `phase` after the built-in ones. `check` appends a
  /// finding for each thing it finds wrong; it should cost one reduction when all is well.
  void add(Phase phase, std::string name, Check check);

  /// Run the checks of `phase` on the state at `step`.
  HealthReport run(Phase phase, const dem::DemSolver& dem, const coupling::CoupledFluid* fluid,
                   double exchange_duration, long long step) const;
  /// As run(); throws BlowUp unless the state is healthy. On a decomposed run every rank calls
  /// it at the same point and every rank throws when one finds its grains unhealthy (a rank whose
  /// own grains are healthy throws a report whose finding "ranks" names the ranks that found one).
  void require(Phase phase, const dem::DemSolver& dem, const coupling::CoupledFluid* fluid,
               double exchange_duration, long long step) const;

  const HealthLimits& limits() const { return limits_; }
  /// The ranks of a decomposed run, over which require() agrees (null: one rank).
  void set_ranks(const RankReduction* r, int rank) {
    ranks_ = r;
    rank_ = rank;
  }
  /// The names of the checks of a phase, in the order they run.
  std::vector<std::string> names(Phase phase) const;

 private:
  struct Named {
    Phase phase;
    std::string name;
    Check check;
  };
  HealthLimits limits_;
  std::vector<Named> checks_;
  const RankReduction* ranks_ = nullptr;
  int rank_ = 0;
};

/// The built-in checks, callable alone (tests).
void check_grains(const HealthContext& c, std::vector<HealthFinding>& out);
void check_fluid(const HealthContext& c, std::vector<HealthFinding>& out);

}  // namespace hdz
