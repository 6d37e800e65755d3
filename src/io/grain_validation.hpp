// The checks every grain passes whatever its file format (SI plausibility, type -> material,
// the file's own box, the domain, wall planes and blocks, duplicate ids, grain-grain overlaps)
// and the collection of the checked grains into the sorted ImportedGrains. Internal to
// src/io/grain_*.cpp.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "src/io/grain_import.hpp"
#include "src/io/grain_tokenizer.hpp"

namespace hdz::io::detail {

/// For the sphere volume 4 pi / 3 r^3 that turns density into mass (and back, in the writer).
constexpr double kPi = 3.14159265358979323846;

/// The tokens that make up one grain in any format; null where the file has no such column.
struct GrainFields {
  const Tok* id = nullptr;
  const Tok* type = nullptr;
  const Tok* x[3] = {nullptr, nullptr, nullptr};
  bool x_scaled[3] = {false, false, false};  ///< dump xs/ys/zs: fraction of the box
  const Tok* v[3] = {nullptr, nullptr, nullptr};
  const Tok* w[3] = {nullptr, nullptr, nullptr};
  const Tok* radius = nullptr;
  const Tok* diameter = nullptr;
  const Tok* mass = nullptr;
  const Tok* density = nullptr;
};

struct RawGrain {
  std::int64_t id;
  int type;
  int material;
  std::array<double, 3> x, v, w;
  double radius, mass;
};

/// Collects grains in file order and applies the checks that do not depend on the format.
class Collector {
 public:
  Collector(const LineReader& rd, const GrainImportOptions& opt);

  double max_wall_overlap = 0;      ///< largest overlap / radius seen so far
  int max_type = 0;                 ///< data files: "atom types" from the header (0: unknown)
  std::optional<AxisBox> file_box;  ///< grains must lie in the file's own box (if it has one)

  void reserve(std::size_t n) {
    grains_.reserve(n);
    index_.reserve(n);
  }

  /// Parse, check and store one grain from line `line`; velocities may be absent.
  void add(int line, const GrainFields& f);

  /// Data files: the Velocities line for an id read earlier from Atoms.
  void set_velocity(int line, const Tok& id_tok, const Tok* v[3], const Tok* w[3]);

  std::size_t size() const { return grains_.size(); }

  /// Largest grain-grain overlap delta / min(r_i, r_j); throws for the pair found first in
  /// file order if it exceeds the caller's limit. Cell list of edge >= 2 r_max, so every
  /// overlapping pair shares a cell or is in a neighbouring one. Needs Kokkos initialised.
  double check_grain_overlaps() const;

  /// Sorted by id, moved into the result.
  void finish(ImportedGrains& out);

 private:
  const LineReader& rd_;
  const GrainImportOptions& opt_;
  std::vector<std::array<double, 3>> unit_normals_;
  std::vector<RawGrain> grains_;
  std::vector<int> lines_;     ///< line of each grain, for duplicate-id messages
  std::vector<int> xcols_;     ///< column of each grain's x field, for overlap messages
  std::vector<int> vel_line_;  ///< line of each grain's Velocities entry (0: none yet)
  std::unordered_map<std::int64_t, int> index_;
};

/// Box edge [lo, hi] from two tokens, checked for order and SI plausibility.
void read_box_edge(const LineReader& rd, int line, const Tok& lo, const Tok& hi, int d, AxisBox& box,
                   const SiLimits& L);

}  // namespace hdz::io::detail
