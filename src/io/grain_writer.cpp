// Writer of LIGGGHTS/LAMMPS data files, see grain_writer.hpp.
#include "src/io/grain_writer.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "src/io/grain_validation.hpp"  // kPi: the readers' sphere volume, so masses read back

namespace hdz::io {

void write_lammps_data(std::ostream& out, const ImportedGrains& g, const AxisBox& box, int n_atom_types,
                       const std::string& title) {
  if (title.find('\n') != std::string::npos) throw std::invalid_argument("data-file title must be one line");
  for (int k = 0; k < g.size(); ++k) {
    if (g.type[k] < 1 || g.type[k] > n_atom_types)
      throw std::invalid_argument("grain " + std::to_string(g.id[k]) + " has type " +
                                  std::to_string(g.type[k]) + " outside 1.." + std::to_string(n_atom_types));
    if (g.id[k] <= 0)
      throw std::invalid_argument("atom ids must be positive (LAMMPS), got " + std::to_string(g.id[k]));
  }
  // %.17g round-trips every double exactly.
  char buf[512];
  auto line = [&](const char* f, auto... a) {
    std::snprintf(buf, sizeof buf, f, a...);
    out << buf;
  };
  out << title << ", units = si\n\n";
  line("%d atoms\n%d atom types\n\n", g.size(), n_atom_types);
  static const char* kw[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};
  for (int d = 0; d < 3; ++d) line("%.17g %.17g %s\n", box.lo[d], box.hi[d], kw[d]);
  // Bare section keywords followed by exactly one blank line: LIGGGHTS' read_data takes the whole
  // keyword line as the keyword (a "# granular" comment there is an unknown section) and skips
  // one line after it.
  out << "\nAtoms\n\n";
  for (int k = 0; k < g.size(); ++k) {
    const double r = g.radius[k];
    const double rho = g.mass[k] / (4.0 * detail::kPi / 3.0 * r * r * r);
    line("%lld %d %.17g %.17g %.17g %.17g %.17g 0 0 0\n", static_cast<long long>(g.id[k]), g.type[k], 2 * r,
         rho, g.x[k][0], g.x[k][1], g.x[k][2]);
  }
  out << "\nVelocities\n\n";
  for (int k = 0; k < g.size(); ++k)
    line("%lld %.17g %.17g %.17g %.17g %.17g %.17g\n", static_cast<long long>(g.id[k]), g.v[k][0], g.v[k][1],
         g.v[k][2], g.w[k][0], g.w[k][1], g.w[k][2]);
  if (!out) throw std::runtime_error("writing the data file failed");
}

void write_lammps_data(const std::string& path, const ImportedGrains& g, const AxisBox& box, int n_atom_types,
                       const std::string& title) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  write_lammps_data(out, g, box, n_atom_types, title);
  out.close();
  if (!out) throw std::runtime_error(path + ": writing failed");
}

}  // namespace hdz::io
