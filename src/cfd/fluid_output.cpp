// HDF5 fields, XDMF sidecar and checkpoints of the fluid solver (see header).
#include "src/cfd/fluid_output.hpp"

#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace hdz::cfd {

namespace {

// Row-major (x slowest, z fastest) -> x fastest, dims {nz, ny, nx}.
std::vector<double> to_x_fastest(const std::vector<double>& v, const MacGrid& g) {
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  std::vector<double> out(v.size());
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k)
        out[(std::size_t(k) * ny + j) * nx + i] = v[(std::size_t(i) * ny + j) * nz + k];
  return out;
}

const char* field_names[] = {"alpha", "p", "mu", "u_x", "u_y", "u_z", "solid"};

}  // namespace

FieldSnapshot write_fields(io::H5File& file, FluidSolver& s, const std::string& group) {
  const MacGrid& g = s.grid();
  const std::vector<std::uint64_t> dims = {std::uint64_t(g.n[2]), std::uint64_t(g.n[1]),
                                           std::uint64_t(g.n[0])};
  std::vector<double> solid;
  {
    auto h = Kokkos::create_mirror_view(s.solid());
    Kokkos::deep_copy(h, s.solid());
    for (std::size_t i = 0; i < h.extent(0); ++i)
      for (std::size_t j = 0; j < h.extent(1); ++j)
        for (std::size_t k = 0; k < h.extent(2); ++k) solid.push_back(h(i, j, k));
  }
  const std::vector<double> f[7] = {s.host_cell_field(s.alpha()),
                                    s.host_cell_field(s.pressure()),
                                    s.host_cell_field(s.viscosity()),
                                    s.host_cell_velocity(0),
                                    s.host_cell_velocity(1),
                                    s.host_cell_velocity(2),
                                    solid};
  for (int q = 0; q < 7; ++q) file.write_array(group + "/" + field_names[q], to_x_fastest(f[q], g), dims);
  file.write_attr(group, "time", s.time());
  file.write_attr(group, "step", std::int64_t(s.step_count()));
  return {group, s.time()};
}

void write_xdmf(const std::string& xmf_path, const std::string& h5_name, const MacGrid& g,
                const std::vector<FieldSnapshot>& snaps) {
  std::ostringstream o;
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  o << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
    << "  <Grid Name=\"fluid\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& s : snaps) {
    o << "   <Grid Name=\"" << s.group << "\" GridType=\"Uniform\">\n"
      << "    <Time Value=\"" << s.time << "\"/>\n"
      << "    <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << nz + 1 << " " << ny + 1 << " "
      << nx + 1 << "\"/>\n"
      << "    <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
      << "     <DataItem Dimensions=\"3\" Format=\"XML\">0 0 0</DataItem>\n"
      << "     <DataItem Dimensions=\"3\" Format=\"XML\">" << g.h[2] << " " << g.h[1] << " " << g.h[0]
      << "</DataItem>\n    </Geometry>\n";
    for (const char* name : field_names) {
      o << "    <Attribute Name=\"" << name << "\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
        << "     <DataItem Dimensions=\"" << nz << " " << ny << " " << nx
        << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5_name << ":" << s.group << "/"
        << name << "</DataItem>\n    </Attribute>\n";
    }
    o << "   </Grid>\n";
  }
  o << "  </Grid>\n </Domain>\n</Xdmf>\n";
  std::ofstream f(xmf_path);
  if (!f) throw std::runtime_error("hdz::cfd::write_xdmf: cannot write " + xmf_path);
  f << o.str();
}

void save_checkpoint(io::H5File& file, const FluidSolver& s, const std::string& group) {
  const FluidState st = s.save_state();
  file.write_attr(group, "time", st.time);
  file.write_attr(group, "step", std::int64_t(st.step));
  file.write_array(group + "/alpha", st.alpha, {std::uint64_t(st.alpha.size())});
  file.write_array(group + "/p", st.p, {std::uint64_t(st.p.size())});
  const char* u[3] = {"/u_x", "/u_y", "/u_z"};
  for (int d = 0; d < 3; ++d) file.write_array(group + u[d], st.u[d], {std::uint64_t(st.u[d].size())});
  if (st.visc_inc_dt > 0.0) {  // the viscous solve's warm start: a resumed run repeats it exactly
    const char* v[3] = {"/viscous_increment_x", "/viscous_increment_y", "/viscous_increment_z"};
    for (int d = 0; d < 3; ++d)
      file.write_array(group + v[d], st.visc_inc[d], {std::uint64_t(st.visc_inc[d].size())});
    file.write_array(group + "/viscous_increment_dt", std::vector<double>{st.visc_inc_dt}, {1});
  }
  // Time and step also as datasets: doubles round-trip exactly through HDF5.
  file.write_array(group + "/time", std::vector<double>{st.time}, {1});
  file.write_array(group + "/step", std::vector<std::int64_t>{st.step}, {1});
}

void load_checkpoint(const io::H5File& file, FluidSolver& s, const std::string& group) {
  FluidState st;
  st.time = file.read_doubles(group + "/time").at(0);
  st.step = file.read_ints(group + "/step").at(0);
  st.alpha = file.read_doubles(group + "/alpha");
  st.p = file.read_doubles(group + "/p");
  const char* u[3] = {"/u_x", "/u_y", "/u_z"};
  for (int d = 0; d < 3; ++d) st.u[d] = file.read_doubles(group + u[d]);
  if (file.exists(group + "/viscous_increment_dt")) {
    const char* v[3] = {"/viscous_increment_x", "/viscous_increment_y", "/viscous_increment_z"};
    for (int d = 0; d < 3; ++d) st.visc_inc[d] = file.read_doubles(group + v[d]);
    st.visc_inc_dt = file.read_doubles(group + "/viscous_increment_dt").at(0);
  }
  s.restore_state(st);
}

}  // namespace hdz::cfd
