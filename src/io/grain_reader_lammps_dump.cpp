// Reader of LAMMPS/LIGGGHTS text dumps: every snapshot's header checked in a first pass, the
// chosen snapshot's atom lines (columns named by ITEM: ATOMS) parsed in a second.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "src/io/grain_columns.hpp"
#include "src/io/grain_readers.hpp"
#include "src/io/grain_validation.hpp"

namespace hdz::io::detail {

struct Snapshot {
  std::int64_t timestep = 0;
  std::int64_t natoms = 0;
  AxisBox box;
  int atoms_line = 0;             ///< line of "ITEM: ATOMS ..."
  std::string atoms_header;       ///< that line
  std::streampos first_atom_pos;  ///< stream position just after it
};

void read_dump(LineReader& rd, const GrainImportOptions& opt, ImportedGrains& out) {
  // Pass 1: structure of every snapshot (headers checked, atom lines counted but not parsed).
  std::vector<Snapshot> snaps;
  std::string line;
  bool have_line = rd.next(line);
  while (have_line && is_blank(line)) have_line = rd.next(line);
  if (!have_line) rd.fail_eof("empty dump file");
  // ITEM: UNITS (dump_modify units yes: anything but SI is refused, not converted) and ITEM: TIME
  // (dump_modify time yes) come before ITEM: TIMESTEP in what LAMMPS writes.
  auto read_units_or_time = [&](const std::string& item) {
    if (!rd.next(line)) rd.fail_eof("missing value after '" + item + "'");
    auto t = split_ws(line, false);
    if (item == "ITEM: UNITS" && (t.size() != 1 || lower(t[0].text) != "si"))
      rd.fail(rd.lineno(), t.empty() ? 1 : t[0].col,
              "dump written in units '" + trim(line) + "'; hdz reads SI only", trim(line));
    if (item == "ITEM: TIME") {
      if (t.size() != 1) fail_column_count(rd, rd.lineno(), line, t, 1, "ITEM: TIME");
      parse_double(rd, rd.lineno(), t[0], "time");
    }
  };
  while (have_line) {
    while (trim(line) == "ITEM: UNITS" || trim(line) == "ITEM: TIME") {
      read_units_or_time(trim(line));
      if (!rd.next(line)) rd.fail_eof("expected 'ITEM: TIMESTEP' after '" + trim(line) + "'");
    }
    if (trim(line) != "ITEM: TIMESTEP")
      rd.fail(rd.lineno(), 1, "expected 'ITEM: TIMESTEP' (start of a dump snapshot)", trim(line));
    Snapshot s;
    const int ts_item_line = rd.lineno();
    if (!rd.next(line)) rd.fail_eof("missing timestep value after 'ITEM: TIMESTEP'");
    {
      auto t = split_ws(line, false);
      if (t.size() != 1) fail_column_count(rd, rd.lineno(), line, t, 1, "ITEM: TIMESTEP");
      s.timestep = parse_int(rd, rd.lineno(), t[0], "timestep");
    }
    bool have_n = false, have_box = false, have_atoms = false;
    while (!have_atoms) {
      if (!rd.next(line))
        rd.fail_eof("snapshot of timestep " + std::to_string(s.timestep) + " (line " +
                    std::to_string(ts_item_line) + ") has no 'ITEM: ATOMS' section");
      const std::string item = trim(line);
      if (item == "ITEM: NUMBER OF ATOMS") {
        if (!rd.next(line)) rd.fail_eof("missing count after 'ITEM: NUMBER OF ATOMS'");
        auto t = split_ws(line, false);
        if (t.size() != 1) fail_column_count(rd, rd.lineno(), line, t, 1, "ITEM: NUMBER OF ATOMS");
        s.natoms = parse_int(rd, rd.lineno(), t[0], "number of atoms");
        if (s.natoms <= 0) rd.fail(rd.lineno(), t[0], "the snapshot has no atoms");
        have_n = true;
      } else if (item.rfind("ITEM: BOX BOUNDS", 0) == 0) {
        // Orthogonal: "lo hi" per line; triclinic (xy xz yz in the item): "lo hi tilt".
        const bool tri = item.find("xy") != std::string::npos;
        for (int d = 0; d < 3; ++d) {
          if (!rd.next(line)) rd.fail_eof("box bounds need three lines");
          auto t = split_ws(line, false);
          if (t.size() != (tri ? 3u : 2u))
            fail_column_count(rd, rd.lineno(), line, t, tri ? 3 : 2, "ITEM: BOX BOUNDS");
          read_box_edge(rd, rd.lineno(), t[0], t[1], d, s.box, opt.limits);
        }
        if (tri) rd.fail(rd.lineno() - 3, 1, "triclinic dump boxes are not supported", item);
        have_box = true;
      } else if (item == "ITEM: UNITS" || item == "ITEM: TIME") {
        read_units_or_time(item);
      } else if (item.rfind("ITEM: ATOMS", 0) == 0) {
        if (!have_n) rd.fail(rd.lineno(), 1, "missing 'ITEM: NUMBER OF ATOMS' before 'ITEM: ATOMS'", item);
        if (!have_box) rd.fail(rd.lineno(), 1, "missing 'ITEM: BOX BOUNDS' before 'ITEM: ATOMS'", item);
        s.atoms_line = rd.lineno();
        s.atoms_header = line;
        s.first_atom_pos = rd.stream().tellg();
        for (std::int64_t k = 0; k < s.natoms; ++k) {
          if (!rd.next(line) || line.rfind("ITEM:", 0) == 0)
            rd.fail(rd.lineno() + (rd.stream() ? 0 : 1), 1,
                    "ITEM: ATOMS of timestep " + std::to_string(s.timestep) + " ends after " +
                        std::to_string(k) + " of " + std::to_string(s.natoms) +
                        " lines (ITEM: NUMBER OF ATOMS)",
                    rd.stream() ? trim(line) : std::string("end of file"));
        }
        have_atoms = true;
      } else {
        rd.fail(rd.lineno(), 1, "unexpected line in the dump header", item);
      }
    }
    snaps.push_back(s);
    have_line = rd.next(line);
    while (have_line && is_blank(line)) have_line = rd.next(line);
  }

  // Choose the snapshot: the requested timestep, or the last.
  std::size_t pick = snaps.size() - 1;
  if (opt.dump_timestep) {
    auto it = std::find_if(snaps.begin(), snaps.end(),
                           [&](const Snapshot& s) { return s.timestep == *opt.dump_timestep; });
    if (it == snaps.end())
      throw ImportError(rd.name(), 0, 0,
                        "no snapshot with timestep " + std::to_string(*opt.dump_timestep) +
                            " (the file has " + std::to_string(snaps.size()) + ", timesteps " +
                            std::to_string(snaps.front().timestep) + " to " +
                            std::to_string(snaps.back().timestep) + ")",
                        "");
    pick = static_cast<std::size_t>(it - snaps.begin());
  }
  const Snapshot& s = snaps[pick];

  // Pass 2: parse the chosen snapshot's atom lines.
  auto header = split_ws(s.atoms_header, false);  // "ITEM:" "ATOMS" names...
  std::vector<Tok> names(header.begin() + 2, header.end());
  if (names.empty()) rd.fail(s.atoms_line, 1, "'ITEM: ATOMS' names no columns", trim(s.atoms_header));
  Columns c = map_columns(rd, s.atoms_line, names);
  require_columns(rd, s.atoms_line, header[0], c, out.has_velocities, out.has_angular_velocities);

  Collector col(rd, opt);
  out.file_box = s.box;
  col.file_box = s.box;
  col.reserve(static_cast<std::size_t>(s.natoms));
  rd.seek(s.first_atom_pos, s.atoms_line);
  for (std::int64_t k = 0; k < s.natoms; ++k) {
    rd.next(line);  // present: counted in pass 1
    auto t = split_ws(line, false);
    if (t.size() != c.count)
      fail_column_count(rd, rd.lineno(), line, t, c.count,
                        "ITEM: ATOMS line " + std::to_string(s.atoms_line));
    check_repeats(rd, rd.lineno(), c, t, names);
    col.add(rd.lineno(), fields_of(c, t));
  }
  out.timestep = s.timestep;
  col.finish(out);
}

}  // namespace hdz::io::detail
