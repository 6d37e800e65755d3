// Reader of grain tables in CSV with a header line naming the columns (the names of LAMMPS dumps).
#include <cctype>
#include <string>
#include <vector>

#include "src/io/grain_columns.hpp"
#include "src/io/grain_readers.hpp"
#include "src/io/grain_validation.hpp"

namespace hdz::io::detail {

void read_csv(LineReader& rd, const GrainImportOptions& opt, ImportedGrains& out) {
  std::string line;
  int header_line = 0;
  std::vector<Tok> names;
  // Header: the first line that is neither blank nor a '#' comment.
  while (rd.next(line)) {
    std::string tl = trim(line);
    if (tl.empty() || tl[0] == '#') continue;
    header_line = rd.lineno();
    names = split_csv(line);
    break;
  }
  if (header_line == 0) rd.fail_eof("empty CSV file: a header line naming the columns is needed");
  Columns c = map_columns(rd, header_line, names);
  require_columns(rd, header_line, names[0], c, out.has_velocities, out.has_angular_velocities);
  // Scaled coordinates (xs ys zs) are fractions of a box, which a CSV file does not state.
  for (int d = 0; d < 3; ++d)
    if (c.x[d] < 0 && c.xu[d] < 0)
      rd.fail(header_line, names[static_cast<std::size_t>(c.xs[d])],
              "scaled coordinates need the box of a dump; a CSV file gives x, y, z (or xu, yu, zu)");

  Collector col(rd, opt);
  while (rd.next(line)) {
    std::string tl = trim(line);
    if (tl.empty() || tl[0] == '#') continue;
    auto t = split_csv(line);
    if (t.size() != c.count) {
      const int cc = t.size() > c.count ? t[c.count].col : past_end(t);
      rd.fail(rd.lineno(), cc,
              "line has " + std::to_string(t.size()) + " columns, the header (line " +
                  std::to_string(header_line) + ") names " + std::to_string(c.count),
              tl);
    }
    check_repeats(rd, rd.lineno(), c, t, names);
    col.add(rd.lineno(), fields_of(c, t));
  }
  if (col.size() == 0) rd.fail_eof("CSV file has a header but no grains");
  col.finish(out);
}

bool looks_like_csv_header(const std::string& line) {
  if (line.find(',') == std::string::npos) return false;
  auto t = split_csv(line);
  bool has_id = false;
  for (const auto& f : t) {
    if (f.text.empty()) return false;
    for (char ch : f.text)
      if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '[' || ch == ']'))
        return false;
    has_id |= lower(f.text) == "id";
  }
  return has_id;
}

}  // namespace hdz::io::detail
