// Copies between HostGrains and the io layer's grain table, see grains_from_import.hpp.
#include "src/dem/grains_from_import.hpp"

#include <algorithm>
#include <stdexcept>

namespace hdz {

HostGrains to_host_grains(const io::ImportedGrains& g, int capacity, const std::string& prefix) {
  const int n = g.size();
  HostGrains h(std::max(capacity, n), prefix);  // Views are zero-initialised: f, t, f_fluid = 0
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      h.x(i, d) = g.x[i][d];
      h.v(i, d) = g.v[i][d];
      h.w(i, d) = g.w[i][d];
    }
    h.r(i) = g.radius[i];
    h.m(i) = g.mass[i];
    h.mat(i) = g.material[i];
    h.gid(i) = g.id[i];
  }
  h.n_owned = n;
  h.n_ghost = 0;
  return h;
}

io::ImportedGrains imported_from_host(const HostGrains& h, const std::map<int, int>& material_to_type) {
  io::ImportedGrains g;
  const int n = h.n_owned;
  g.source = "hdz grains";
  g.has_velocities = g.has_angular_velocities = true;
  g.id.resize(n);
  g.type.resize(n);
  g.material.resize(n);
  g.x.resize(n);
  g.v.resize(n);
  g.w.resize(n);
  g.radius.resize(n);
  g.mass.resize(n);
  for (int i = 0; i < n; ++i) {
    auto t = material_to_type.find(h.mat(i));
    if (t == material_to_type.end())
      throw std::invalid_argument("material " + std::to_string(h.mat(i)) + " of grain " +
                                  std::to_string(h.gid(i)) + " has no atom type");
    g.id[i] = h.gid(i);
    g.type[i] = t->second;
    g.material[i] = h.mat(i);
    for (int d = 0; d < 3; ++d) {
      g.x[i][d] = h.x(i, d);
      g.v[i][d] = h.v(i, d);
      g.w[i][d] = h.w(i, d);
    }
    g.radius[i] = h.r(i);
    g.mass[i] = h.m(i);
  }
  return g;
}

}  // namespace hdz
