// Reader of LAMMPS/LIGGGHTS data files for atom_style granular: the header (counts, box), the
// Atoms and Velocities sections, and the per-type sections that atom_style granular ignores.
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <limits>
#include <regex>
#include <string>
#include <vector>

#include "src/io/grain_readers.hpp"
#include "src/io/grain_validation.hpp"

namespace hdz::io::detail {

const std::vector<std::string>& data_sections() {
  // Section keywords LAMMPS' read_data knows; only some make sense for atom_style granular.
  static const std::vector<std::string> s = {"Atoms",
                                             "Velocities",
                                             "Masses",
                                             "Pair Coeffs",
                                             "PairIJ Coeffs",
                                             "Ellipsoids",
                                             "Lines",
                                             "Triangles",
                                             "Bodies",
                                             "Bonds",
                                             "Angles",
                                             "Dihedrals",
                                             "Impropers",
                                             "Bond Coeffs",
                                             "Angle Coeffs",
                                             "Dihedral Coeffs",
                                             "Improper Coeffs",
                                             "BondBond Coeffs",
                                             "BondAngle Coeffs",
                                             "MiddleBondTorsion Coeffs",
                                             "EndBondTorsion Coeffs",
                                             "AngleTorsion Coeffs",
                                             "AngleAngleTorsion Coeffs",
                                             "BondBond13 Coeffs",
                                             "AngleAngle Coeffs"};
  return s;
}

/// The section keyword of a line ("" if it is not one); `comment` gets the comment tokens.
std::string section_keyword(const std::string& line, std::vector<Tok>* comment = nullptr) {
  int ccol = 0;
  auto toks = split_ws(line, true, &ccol);
  std::string joined;
  for (const auto& t : toks) joined += (joined.empty() ? "" : " ") + t.text;
  for (const auto& s : data_sections())
    if (joined == s) {
      if (comment) {
        comment->clear();
        if (ccol > 0)
          for (auto t : split_ws(line.substr(static_cast<std::size_t>(ccol)), false)) {
            t.col += ccol;
            comment->push_back(t);
          }
      }
      return s;
    }
  return "";
}

namespace {
/// The shortest Atoms line: seven one-character fields, six blanks and the newline.
constexpr std::int64_t kMinAtomsLine = 14;
}  // namespace

void read_data(LineReader& rd, const GrainImportOptions& opt, ImportedGrains& out) {
  std::string line;
  if (!rd.next(line)) rd.fail_eof("empty file: a LAMMPS data file starts with a title line");
  // Line 1 is the title, skipped as read_data does, except that a "units = X" written there by
  // write_data (recent LAMMPS) must say si: other unit systems are refused, not converted.
  {
    static const std::regex units_re(R"(units\s*=\s*([A-Za-z_]+))");
    std::smatch m;
    if (std::regex_search(line, m, units_re) && lower(m[1].str()) != "si")
      rd.fail(1, static_cast<int>(m.position(1)) + 1,
              "data file written in units '" + m[1].str() + "'; hdz reads SI only", m[1].str());
  }

  std::int64_t natoms = -1;
  int ntypes = 0;
  AxisBox box;
  bool has_edge[3] = {false, false, false};
  int atoms_line = 0;
  std::string keyword;
  std::vector<Tok> comment;
  static const char* edge_kw[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};

  // Header: until the first section keyword.
  while (rd.next(line)) {
    keyword = section_keyword(line, &comment);
    if (!keyword.empty()) break;
    auto t = split_ws(line, true);
    if (t.empty()) continue;
    std::string words;
    std::size_t first_word = t.size();
    for (std::size_t k = 0; k < t.size(); ++k) {
      bool numeric = std::isdigit(static_cast<unsigned char>(t[k].text[0])) || t[k].text[0] == '-' ||
                     t[k].text[0] == '+' || t[k].text[0] == '.';
      if (!numeric && first_word == t.size()) first_word = k;
      if (k >= first_word) words += (words.empty() ? "" : " ") + t[k].text;
    }
    if (first_word == 0 || first_word == t.size())
      rd.fail(rd.lineno(), t[0],
              "unrecognised header line (expected 'N atoms', 'N atom types', 'lo hi xlo xhi', ...)");
    bool done = false;
    for (int d = 0; d < 3; ++d)
      if (words == edge_kw[d]) {
        if (first_word != 2)
          rd.fail(rd.lineno(), t[0], std::string("'") + edge_kw[d] + "' needs two numbers");
        read_box_edge(rd, rd.lineno(), t[0], t[1], d, box, opt.limits);
        has_edge[d] = true;
        done = true;
      }
    if (done) continue;
    if (words == "xy xz yz") continue;  // tilt factors: the positions are read as written
    if (first_word != 1) rd.fail(rd.lineno(), t[0], "unrecognised header line");
    std::int64_t n = parse_int(rd, rd.lineno(), t[0], "'" + words + "' count");
    if (words == "atoms") {
      natoms = n;
      atoms_line = rd.lineno();
      if (n <= 0) rd.fail(rd.lineno(), t[0], "the header declares no atoms");
      // Checked against what is left of the file before anything is reserved for them: a
      // mistyped count (10^12) would otherwise end in an allocation failure, not a message.
      const std::int64_t left = bytes_left(rd.stream());
      if (left >= 0 && n > left / kMinAtomsLine)
        rd.fail(rd.lineno(), t[0],
                "the header declares " + std::to_string(n) + " atoms, but the " + std::to_string(left) +
                    " bytes after this line hold at most " + std::to_string(left / kMinAtomsLine) +
                    " Atoms lines (" + std::to_string(kMinAtomsLine) + " bytes each at the least)");
    } else if (words == "atom types") {
      if (n <= 0) rd.fail(rd.lineno(), t[0], "'atom types' must be positive");
      if (n > std::numeric_limits<int>::max()) rd.fail(rd.lineno(), t[0], "'atom types' is too large");
      ntypes = static_cast<int>(n);
    } else if (n != 0) {
      rd.fail(rd.lineno(), t[0], "header '" + words + "' is not supported for atom_style granular");
    }
  }
  if (natoms < 0) {
    if (keyword.empty()) rd.fail_eof("missing 'atoms' header line and Atoms section");
    rd.fail(rd.lineno(), 1, "section '" + keyword + "' before the header declared 'N atoms'", trim(line));
  }
  if (has_edge[0] && has_edge[1] && has_edge[2]) out.file_box = box;

  Collector col(rd, opt);
  col.max_type = ntypes;
  col.file_box = out.file_box;
  // A stream that cannot tell its size (bytes_left -1) has its count checked line by line.
  col.reserve(static_cast<std::size_t>(std::min<std::int64_t>(natoms, 1 << 20)));
  bool have_atoms = false, have_vel = false;

  // Sections: a keyword line, blank lines, then exactly the declared number of lines.
  while (!keyword.empty()) {
    const int kw_line = rd.lineno();
    const std::string kw_text = trim(line);
    std::int64_t nlines = 0;
    if (keyword == "Atoms") {
      if (have_atoms) rd.fail(kw_line, 1, "second Atoms section", kw_text);
      // A style comment ("Atoms # granular") written by write_data must name granular/sphere.
      if (!comment.empty() && comment[0].text != "granular" && comment[0].text != "sphere")
        rd.fail(kw_line, comment[0],
                "Atoms section is for atom_style '" + comment[0].text +
                    "'; hdz reads atom_style granular (id type diameter density x y z)");
      nlines = natoms;
    } else if (keyword == "Velocities") {
      if (!have_atoms) rd.fail(kw_line, 1, "Velocities section before the Atoms section", kw_text);
      if (have_vel) rd.fail(kw_line, 1, "second Velocities section", kw_text);
      nlines = natoms;
    } else if (keyword == "Masses" || keyword == "Pair Coeffs") {
      if (ntypes <= 0)
        rd.fail(kw_line, 1, "'" + keyword + "' section needs 'N atom types' in the header", kw_text);
      nlines = ntypes;  // per-type data that atom_style granular does not use (mass is per atom)
    } else if (keyword == "PairIJ Coeffs") {
      if (ntypes <= 0)
        rd.fail(kw_line, 1, "'" + keyword + "' section needs 'N atom types' in the header", kw_text);
      nlines = static_cast<std::int64_t>(ntypes) * (ntypes + 1) / 2;
    } else {
      rd.fail(kw_line, 1, "section '" + keyword + "' is not supported for atom_style granular", kw_text);
    }

    std::int64_t k = 0;
    while (k < nlines) {
      if (!rd.next(line))
        rd.fail_eof(keyword + " section ends after " + std::to_string(k) + " of " + std::to_string(nlines) +
                    " lines (" +
                    (keyword == "Atoms" || keyword == "Velocities"
                         ? "header line " + std::to_string(atoms_line) + " declares " +
                               std::to_string(natoms) + " atoms)"
                         : std::string("one per atom type)")));
      auto t = split_ws(line, true);
      if (t.empty()) {
        if (k == 0) continue;  // blank lines between the keyword and the first entry
        rd.fail(
            rd.lineno(), 1,
            keyword + " section ends after " + std::to_string(k) + " of " + std::to_string(nlines) + " lines",
            "blank line");
      }
      if (!section_keyword(line).empty())
        rd.fail(rd.lineno(), t[0],
                keyword + " section ends after " + std::to_string(k) + " of " + std::to_string(nlines) +
                    " lines");
      ++k;
      const int ln = rd.lineno();
      if (keyword == "Atoms") {
        // id type diameter density x y z [ix iy iz]
        if (t.size() != 7 && t.size() != 10) {
          const int c = t.size() > 10 ? t[10].col : t.size() > 7 ? t[7].col : past_end(t);
          rd.fail(ln, c,
                  "Atoms line has " + std::to_string(t.size()) +
                      " columns; atom_style granular needs 7 (id type diameter density x y z) or 10 (with "
                      "image flags)",
                  trim(line));
        }
        GrainFields f;
        f.id = &t[0];
        f.type = &t[1];
        f.diameter = &t[2];
        f.density = &t[3];
        for (int d = 0; d < 3; ++d) f.x[d] = &t[4 + d];
        // Image flags must be integers; positions are used as written (wrapped into the box).
        if (t.size() == 10)
          for (int d = 0; d < 3; ++d) parse_int(rd, ln, t[7 + d], "image flag");
        col.add(ln, f);
      } else if (keyword == "Velocities") {
        // id vx vy vz wx wy wz
        if (t.size() != 7) {
          const int c = t.size() > 7 ? t[7].col : past_end(t);
          rd.fail(ln, c,
                  "Velocities line has " + std::to_string(t.size()) +
                      " columns; atom_style granular needs 7 (id vx vy vz wx wy wz)",
                  trim(line));
        }
        const Tok* v[3] = {&t[1], &t[2], &t[3]};
        const Tok* w[3] = {&t[4], &t[5], &t[6]};
        col.set_velocity(ln, t[0], v, w);
      }
    }
    if (keyword == "Atoms") have_atoms = true;
    if (keyword == "Velocities") have_vel = true;

    // Next keyword, or end of file; any other non-blank line means the count was wrong.
    keyword.clear();
    while (rd.next(line)) {
      auto t = split_ws(line, true);
      if (t.empty()) continue;
      keyword = section_keyword(line, &comment);
      if (keyword.empty())
        rd.fail(rd.lineno(), t[0],
                "unexpected line after the " + std::string(kw_text) + " section (its " +
                    std::to_string(nlines) + " lines are complete: more lines than the header declares?)");
      break;
    }
  }
  if (!have_atoms) rd.fail_eof("missing Atoms section");
  out.has_velocities = out.has_angular_velocities = have_vel;
  col.finish(out);
}

}  // namespace hdz::io::detail
