// Column names shared by the two formats with a header (LAMMPS dumps, CSV): the header's names
// mapped to the quantities a grain needs, the checks that they are all there, and the tokens of
// one line picked out as GrainFields. Internal to src/io/grain_*.cpp.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "src/io/grain_tokenizer.hpp"
#include "src/io/grain_validation.hpp"

namespace hdz::io::detail {

struct Columns {
  int id = -1, type = -1, radius = -1, diameter = -1, mass = -1, density = -1;
  int x[3] = {-1, -1, -1}, xu[3] = {-1, -1, -1}, xs[3] = {-1, -1, -1};
  int v[3] = {-1, -1, -1}, w[3] = {-1, -1, -1};
  std::size_t count = 0;
  std::vector<std::pair<int, int>> repeats;  ///< (first, repeated) columns of one quantity
};

/// Map header names (case-insensitive) to column indices; unknown names are ignored (forces,
/// computes), a known quantity twice must carry the same text in every line (check_repeats).
Columns map_columns(const LineReader& rd, int line, const std::vector<Tok>& names);

/// Check the columns a grain needs; `names_tok` locates the error (the header's first name).
void require_columns(const LineReader& rd, int line, const Tok& where, const Columns& c, bool& has_v,
                     bool& has_w);

/// A repeated quantity must carry the same text in each of its columns of the line's tokens t.
void check_repeats(const LineReader& rd, int line, const Columns& c, const std::vector<Tok>& t,
                   const std::vector<Tok>& names);

/// The tokens t of one line as a grain's fields (x over xu over xs, radius over diameter, mass
/// over density).
GrainFields fields_of(const Columns& c, const std::vector<Tok>& t);

/// Throws for line `text`, split into t, where `what` names `want` columns.
[[noreturn]] void fail_column_count(const LineReader& rd, int line, const std::string& text,
                                    const std::vector<Tok>& t, std::size_t want, const std::string& what);

}  // namespace hdz::io::detail
