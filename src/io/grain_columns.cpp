// Column names shared by LAMMPS dumps and CSV, see grain_columns.hpp.
#include "src/io/grain_columns.hpp"

namespace hdz::io::detail {

Columns map_columns(const LineReader& rd, int line, const std::vector<Tok>& names) {
  Columns c;
  c.count = names.size();
  std::vector<std::pair<std::string, int*>> table = {{"id", &c.id},         {"type", &c.type},
                                                     {"radius", &c.radius}, {"diameter", &c.diameter},
                                                     {"mass", &c.mass},     {"density", &c.density}};
  static const char* axis[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    table.push_back({axis[d], &c.x[d]});
    table.push_back({std::string(axis[d]) + "u", &c.xu[d]});
    table.push_back({std::string(axis[d]) + "s", &c.xs[d]});
    table.push_back({std::string("v") + axis[d], &c.v[d]});
    table.push_back({std::string("omega") + axis[d], &c.w[d]});
    table.push_back({std::string("w") + axis[d], &c.w[d]});
  }
  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::string n = lower(names[k].text);
    if (n.empty()) rd.fail(line, names[k].col, "empty column name", "");
    for (auto& [name, slot] : table)
      if (n == name) {
        // LIGGGHTS inputs often dump "id type type x y z ..." (the second type for a viewer): a
        // repeated quantity is accepted if every line repeats the same text (checked per line).
        if (*slot >= 0)
          c.repeats.push_back({*slot, static_cast<int>(k)});
        else
          *slot = static_cast<int>(k);
      }
  }
  return c;
}

void require_columns(const LineReader& rd, int line, const Tok& where, const Columns& c, bool& has_v,
                     bool& has_w) {
  auto missing = [&](const std::string& what) { rd.fail(line, where, "missing column: " + what); };
  if (c.id < 0) missing("id");
  if (c.type < 0) missing("type");
  static const char* axis[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d)
    if (c.x[d] < 0 && c.xu[d] < 0 && c.xs[d] < 0)
      missing(std::string(axis[d]) + " (or " + axis[d] + "u, " + axis[d] + "s)");
  if (c.radius < 0 && c.diameter < 0) missing("radius or diameter");
  if (c.mass < 0 && c.density < 0) missing("mass or density");
  int nv = 0, nw = 0;
  for (int d = 0; d < 3; ++d) {
    nv += c.v[d] >= 0;
    nw += c.w[d] >= 0;
  }
  if (nv != 0 && nv != 3) missing("velocity needs all of vx vy vz (or none, meaning zero)");
  if (nw != 0 && nw != 3)
    missing("angular velocity needs all of omegax omegay omegaz (or none, meaning zero)");
  has_v = nv == 3;
  has_w = nw == 3;
}

void check_repeats(const LineReader& rd, int line, const Columns& c, const std::vector<Tok>& t,
                   const std::vector<Tok>& names) {
  for (const auto& [a, b] : c.repeats)
    if (t[static_cast<std::size_t>(a)].text != t[static_cast<std::size_t>(b)].text)
      rd.fail(line, t[static_cast<std::size_t>(b)],
              "column " + std::to_string(b + 1) + " ('" + names[static_cast<std::size_t>(b)].text +
                  "') repeats column " + std::to_string(a + 1) + " ('" +
                  names[static_cast<std::size_t>(a)].text + "') with a different value '" +
                  t[static_cast<std::size_t>(a)].text + "'");
}

GrainFields fields_of(const Columns& c, const std::vector<Tok>& t) {
  GrainFields f;
  auto at = [&](int k) { return k >= 0 ? &t[static_cast<std::size_t>(k)] : nullptr; };
  f.id = at(c.id);
  f.type = at(c.type);
  for (int d = 0; d < 3; ++d) {
    // x wins over xu (unwrapped, equal for fixed boundaries) over xs (scaled by the box).
    int k = c.x[d] >= 0 ? c.x[d] : c.xu[d] >= 0 ? c.xu[d] : c.xs[d];
    f.x[d] = at(k);
    f.x_scaled[d] = c.x[d] < 0 && c.xu[d] < 0;
    f.v[d] = at(c.v[d]);
    f.w[d] = at(c.w[d]);
  }
  // radius wins over diameter, mass over density.
  f.radius = at(c.radius);
  f.diameter = c.radius >= 0 ? nullptr : at(c.diameter);
  f.mass = at(c.mass);
  f.density = c.mass >= 0 ? nullptr : at(c.density);
  return f;
}

[[noreturn]] void fail_column_count(const LineReader& rd, int line, const std::string& text,
                                    const std::vector<Tok>& t, std::size_t want, const std::string& what) {
  const int c = t.size() > want ? t[want].col : past_end(t);
  rd.fail(line, c,
          "line has " + std::to_string(t.size()) + " columns, the " + what + " names " + std::to_string(want),
          trim(text));
}

}  // namespace hdz::io::detail
