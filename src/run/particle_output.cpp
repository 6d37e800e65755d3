// Particle snapshots and XDMF, see particle_output.hpp.
#include "src/run/particle_output.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hdz {

void write_particles(io::H5File& out, const HostGrains& g, long long step, double time,
                     const std::string& h5_path) {
  const int n = g.n_owned;
  const std::string base = "/particles/" + std::to_string(step);
  for_each_grain_field([&](const GrainField& fd, auto field) {
    if (!(fd.use & GrainField::snapshot)) return;
    const auto& v = field(g);
    out.write_array(base + "/" + fd.label, grain_field_rows(v, n), grain_field_dims(v, n));
  });
  out.write_attr(base, "time", time);
  const std::filesystem::path p(h5_path);
  const std::string xmf = (p.parent_path() / p.stem()).string() + ".xmf";
  const std::string tmp = xmf + ".tmp";
  {
    std::ofstream f(tmp);
    f << particles_xdmf(out, p.filename().string());
  }
  std::filesystem::rename(tmp, xmf);
}

std::string particles_xdmf(const io::H5File& out, const std::string& h5_name) {
  std::vector<long long> steps;
  for (auto& c : out.children("/particles")) steps.push_back(std::stoll(c));
  std::sort(steps.begin(), steps.end());
  std::ostringstream os;
  os << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
     << "  <Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (long long st : steps) {
    const std::string base = "/particles/" + std::to_string(st);
    const auto n = out.dims(base + "/radius")[0];
    os << "   <Grid Name=\"step" << st << "\" GridType=\"Uniform\">\n"
       << "    <Time Value=\"" << out.read_attr_double(base, "time") << "\"/>\n"
       << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\"/>\n"
       << "    <Geometry GeometryType=\"XYZ\"><DataItem Dimensions=\"" << n
       << " 3\" NumberType=\"Float\" Precision=\"8\""
       << " Format=\"HDF\">" << h5_name << ":" << base << "/x</DataItem></Geometry>\n";
    auto attr = [&](const char* name, const char* type, const char* dims, const char* ds, const char* num) {
      os << "    <Attribute Name=\"" << name << "\" AttributeType=\"" << type
         << "\" Center=\"Node\"><DataItem Dimensions=\"" << n << dims << "\" NumberType=\"" << num
         << "\" Precision=\"8\" Format=\"HDF\">" << h5_name << ":" << base << "/" << ds
         << "</DataItem></Attribute>\n";
    };
    attr("radius", "Scalar", "", "radius", "Float");
    attr("velocity", "Vector", " 3", "v", "Float");
    attr("angular_velocity", "Vector", " 3", "w", "Float");
    attr("id", "Scalar", "", "id", "Int");
    os << "   </Grid>\n";
  }
  os << "  </Grid>\n </Domain>\n</Xdmf>\n";
  return os.str();
}

}  // namespace hdz
