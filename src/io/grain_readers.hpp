// The three grain-file readers, one file each: grain_reader_lammps_data.cpp (LIGGGHTS/LAMMPS
// data file, atom_style granular), grain_reader_lammps_dump.cpp (text dump with named columns),
// grain_reader_csv.cpp (CSV with a header). Each fills `out` through a Collector
// (grain_validation.hpp) and throws ImportError on any problem. Internal to src/io/grain_*.cpp.
#pragma once

#include <string>

#include "src/io/grain_import.hpp"
#include "src/io/grain_tokenizer.hpp"

namespace hdz::io::detail {

void read_data(LineReader& rd, const GrainImportOptions& opt, ImportedGrains& out);
void read_dump(LineReader& rd, const GrainImportOptions& opt, ImportedGrains& out);
void read_csv(LineReader& rd, const GrainImportOptions& opt, ImportedGrains& out);

/// A comma-separated line of plain names among which "id" (what the format detection takes for
/// a CSV header).
bool looks_like_csv_header(const std::string& line);

}  // namespace hdz::io::detail
