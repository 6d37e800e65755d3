// The grain importer's entry points: ImportError, the format detection, the dispatch to the
// reader of each format (grain_reader_*.cpp), the summary for the run log, and the scene's
// spellings of formats and type maps. The tokenizer, the per-grain validation, the column names
// of dumps and CSV, and the writer have files of their own (grain_tokenizer, grain_validation,
// grain_columns, grain_writer).
#include "src/io/grain_import.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include "src/io/grain_readers.hpp"
#include "src/io/grain_tokenizer.hpp"

namespace hdz::io {

namespace {

std::string format_what(const std::string& file, int line, int column, const std::string& message,
                        const std::string& text) {
  std::ostringstream s;
  s << file;
  if (line > 0) s << ':' << line;
  if (line > 0 && column > 0) s << ':' << column;
  s << ": " << message;
  if (!text.empty()) s << " (at '" << text << "')";
  return s.str();
}

}  // namespace

ImportError::ImportError(const std::string& file, int line, int column, const std::string& message,
                         const std::string& text)
    : std::runtime_error(format_what(file, line, column, message, text)),
      file_(file),
      line_(line),
      column_(column),
      message_(message),
      text_(text) {}

const char* to_string(GrainFileFormat f) {
  switch (f) {
    case GrainFileFormat::automatic:
      return "automatic";
    case GrainFileFormat::lammps_data:
      return "LAMMPS/LIGGGHTS data file (atom_style granular)";
    case GrainFileFormat::lammps_dump:
      return "LAMMPS/LIGGGHTS text dump";
    case GrainFileFormat::csv:
      return "CSV";
  }
  return "unknown";
}

namespace detail {

std::string make_log(const ImportedGrains& g, const GrainImportOptions& opt) {
  std::ostringstream s;
  s << "imported " << g.size() << " grains from '" << g.source << "' (" << to_string(g.format);
  if (g.format == GrainFileFormat::lammps_dump) s << ", timestep " << g.timestep;
  s << "), read as SI units (m, kg, s)";
  if (g.size() > 0) {
    double rmin = *std::min_element(g.radius.begin(), g.radius.end());
    double rmax = *std::max_element(g.radius.begin(), g.radius.end());
    double mtot = std::accumulate(g.mass.begin(), g.mass.end(), 0.0);
    s << "; radius " << fmt(rmin) << " to " << fmt(rmax) << " m, total mass " << fmt(mtot) << " kg";
  }
  std::map<int, std::pair<int, int>> per_type;  // type -> (material, count)
  for (int k = 0; k < g.size(); ++k) {
    auto& e = per_type[g.type[k]];
    e.first = g.material[k];
    ++e.second;
  }
  if (opt.walls.empty() && opt.blocks.empty())
    s << "; no walls checked";
  else
    s << "; largest wall overlap " << fmt(g.max_wall_overlap) << " of a radius (allowed "
      << fmt(opt.max_wall_overlap_fraction) << ")";
  s << "; largest grain-grain overlap " << fmt(g.max_grain_overlap) << " of the smaller radius";
  if (opt.max_grain_overlap_fraction) s << " (allowed " << fmt(*opt.max_grain_overlap_fraction) << ")";
  s << "; atom type -> material:";
  for (const auto& [t, e] : per_type) s << ' ' << t << "->" << e.first << " (" << e.second << " grains)";
  s << "; velocities " << (g.has_velocities ? "from the file" : "zero (none in the file)");
  s << ", angular velocities " << (g.has_angular_velocities ? "from the file" : "zero (none in the file)");
  s << ". Contact history starts empty for imported grains: tangential springs and rolling "
       "history are zero, so contacts present in the file restart as fresh contacts.";
  return s.str();
}

}  // namespace detail

GrainFileFormat detect_grain_file_format(std::istream& in) {
  const auto pos = in.tellg();
  std::string line;
  GrainFileFormat f = GrainFileFormat::lammps_data;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::string t = detail::trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (t.rfind("ITEM:", 0) == 0)
      f = GrainFileFormat::lammps_dump;
    else if (detail::looks_like_csv_header(t))
      f = GrainFileFormat::csv;
    break;  // a data file's first line is a free title
  }
  in.clear();
  in.seekg(pos);
  return f;
}

ImportedGrains import_grains(std::istream& in, const std::string& name, const GrainImportOptions& options) {
  ImportedGrains out;
  out.source = name;
  out.format = options.format == GrainFileFormat::automatic ? detect_grain_file_format(in) : options.format;
  detail::LineReader rd(in, name);
  switch (out.format) {
    case GrainFileFormat::lammps_data:
      detail::read_data(rd, options, out);
      break;
    case GrainFileFormat::lammps_dump:
      detail::read_dump(rd, options, out);
      break;
    case GrainFileFormat::csv:
      detail::read_csv(rd, options, out);
      break;
    case GrainFileFormat::automatic:
      break;
  }
  out.log = detail::make_log(out, options);
  return out;
}

ImportedGrains import_grains(const std::string& path, const GrainImportOptions& options) {
  std::ifstream in(path, std::ios::binary);  // binary: tellg/seekg positions are byte offsets
  if (!in) throw ImportError(path, 0, 0, "cannot open the grain file", "");
  return import_grains(in, path, options);
}

GrainFileFormat grain_file_format_from_string(const std::string& s) {
  if (s == "auto") return GrainFileFormat::automatic;
  if (s == "data") return GrainFileFormat::lammps_data;
  if (s == "dump") return GrainFileFormat::lammps_dump;
  if (s == "csv") return GrainFileFormat::csv;
  throw std::invalid_argument("grain file format '" + s + "' is not one of auto, data, dump, csv");
}

std::map<int, int> type_materials_from_array(const std::vector<double>& materials) {
  std::map<int, int> m;
  for (std::size_t k = 0; k < materials.size(); ++k) {
    const double v = materials[k];
    if (!(v >= 0) || v != std::floor(v) || v > 1e9)
      throw std::invalid_argument("type_materials entry " + std::to_string(k + 1) + " (" + detail::fmt(v) +
                                  ") is not a material index");
    m[static_cast<int>(k) + 1] = static_cast<int>(v);
  }
  return m;
}

}  // namespace hdz::io
