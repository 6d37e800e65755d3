// Grain import: the same four polydisperse, moving, spinning grains written (by hand, in the
// layouts LIGGGHTS 3.8 writes; data/ holds no file written by LIGGGHTS itself) as a data file of
// write_data, a two-snapshot custom dump with shuffled columns, and a CSV must import to the same
// state; each malformed or implausible input must be refused with its file, line and column.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <sstream>

#include "src/dem/grains_from_import.hpp"
#include "src/io/grain_import.hpp"
#include "src/io/grain_writer.hpp"

namespace {

using hdz::io::GrainFileFormat;
using hdz::io::GrainImportOptions;
using hdz::io::ImportedGrains;
using hdz::io::ImportError;

const std::string kData = HDZ_IO_TEST_DATA;
constexpr double kPi = 3.14159265358979323846;

/// The channel of the scene: bed z = 0, side walls y = 0 and y = 0.1 m, back wall x = 0.
GrainImportOptions channel_options() {
  GrainImportOptions o;
  o.type_to_material = {{1, 0}, {2, 1}};
  o.domain = hdz::io::AxisBox{{0, 0, 0}, {1.6, 0.1, 0.6}};
  o.walls = {{"bed", {0, 0, 0}, {0, 0, 1}},
             {"side y=0", {0, 0, 0}, {0, 1, 0}},
             {"side y=W", {0, 0.1, 0}, {0, -1, 0}},
             {"back", {0, 0, 0}, {1, 0, 0}}};
  return o;
}

/// The known content of data/known.* (hand-written fixtures), sorted by id.
struct Known {
  std::int64_t id;
  int material;
  double x[3], v[3], w[3], r, rho;
};
const Known kKnown[4] = {
    {1, 0, {0.01, 0.02, 0.0041}, {0.5, -0.1, 0}, {0, 10, 0}, 0.004, 2650},
    {2, 0, {0.03, 0.05, 0.01}, {1.25, 0, -0.75}, {-3.5, 0, 2}, 0.006, 2650},
    {3, 1, {0.05, 0.08, 0.002}, {0, 0.3, 0.02}, {100, -50, 25}, 0.002, 2500},
    {4, 0, {0.07, 0.03, 0.2}, {-2, 0, 0}, {0, 0, 0}, 0.004, 2650},
};

void expect_known(const ImportedGrains& g) {
  ASSERT_EQ(g.size(), 4);
  for (int k = 0; k < 4; ++k) {
    const Known& e = kKnown[k];
    EXPECT_EQ(g.id[k], e.id);
    EXPECT_EQ(g.material[k], e.material) << "grain " << e.id;
    for (int d = 0; d < 3; ++d) {
      // Positions and velocities are the same decimal text in every file: parsed bit-identically.
      EXPECT_EQ(g.x[k][d], e.x[d]) << "grain " << e.id << " x" << d;
      EXPECT_EQ(g.v[k][d], e.v[d]) << "grain " << e.id << " v" << d;
      EXPECT_EQ(g.w[k][d], e.w[d]) << "grain " << e.id << " w" << d;
    }
    // Halving a diameter is exact in binary, so radius from diameter is bit-identical too.
    EXPECT_EQ(g.radius[k], e.r) << "grain " << e.id;
    // Mass is density * 4/3 pi r^3 (data file, CSV) or printed with 17 significant digits (dump):
    // they differ by rounding only, a few ulps; 1e-14 relative is 45 ulps and far below any error
    // of substance (a wrong radius or density changes the mass by percent).
    const double m = e.rho * 4.0 / 3.0 * kPi * e.r * e.r * e.r;
    EXPECT_NEAR(g.mass[k], m, 1e-14 * m) << "grain " << e.id;
  }
}

/// Import from text and expect an ImportError at (line, column) whose message contains `what`.
void expect_error(const std::string& text, const GrainImportOptions& o, int line, int column,
                  const std::string& what, const std::string& offending = "") {
  std::istringstream in(text);
  try {
    hdz::io::import_grains(in, "case.txt", o);
    ADD_FAILURE() << "no error; expected line " << line << " column " << column << ": " << what;
  } catch (const ImportError& e) {
    EXPECT_EQ(e.file(), "case.txt");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.column(), column) << e.what();
    EXPECT_NE(e.message().find(what), std::string::npos) << e.what();
    if (!offending.empty()) {
      EXPECT_EQ(e.text(), offending) << e.what();
    }
    // The printed form names all three places.
    const std::string where = "case.txt:" + std::to_string(line) + ":" + std::to_string(column) + ": ";
    EXPECT_EQ(std::string(e.what()).rfind(where, 0), 0u) << e.what();
  }
}

// --- the same state from all three formats ---------------------------------------------------

TEST(GrainImport, DataFileKnownState) {
  auto g = hdz::io::import_grains(kData + "/known.data", channel_options());
  EXPECT_EQ(g.format, GrainFileFormat::lammps_data);
  EXPECT_TRUE(g.has_velocities);
  EXPECT_TRUE(g.has_angular_velocities);
  ASSERT_TRUE(g.file_box.has_value());
  EXPECT_EQ(g.file_box->hi[0], 1.6);
  expect_known(g);
  EXPECT_NE(g.log.find("Contact history starts empty"), std::string::npos) << g.log;
  EXPECT_NE(g.log.find("SI units"), std::string::npos) << g.log;
}

TEST(GrainImport, DumpFileLastSnapshotShuffledColumns) {
  auto g = hdz::io::import_grains(kData + "/known.dump", channel_options());
  EXPECT_EQ(g.format, GrainFileFormat::lammps_dump);
  EXPECT_EQ(g.timestep, 1000);
  expect_known(g);
  EXPECT_NE(g.log.find("Contact history starts empty"), std::string::npos);
}

TEST(GrainImport, DumpFileChosenSnapshot) {
  auto o = channel_options();
  o.dump_timestep = 0;
  auto g = hdz::io::import_grains(kData + "/known.dump", o);
  EXPECT_EQ(g.timestep, 0);
  ASSERT_EQ(g.size(), 4);
  EXPECT_EQ(g.x[0][2], 0.1);  // the first snapshot's values, not the last one's
  EXPECT_EQ(g.v[0][0], 0.0);

  o.dump_timestep = 500;
  EXPECT_THROW(hdz::io::import_grains(kData + "/known.dump", o), ImportError);
}

TEST(GrainImport, CsvKnownState) {
  auto g = hdz::io::import_grains(kData + "/known.csv", channel_options());
  EXPECT_EQ(g.format, GrainFileFormat::csv);
  expect_known(g);
}

TEST(GrainImport, ToHostGrains) {
  auto g = hdz::io::import_grains(kData + "/known.data", channel_options());
  auto h = hdz::to_host_grains(g, 10);
  EXPECT_EQ(h.capacity(), 10);
  EXPECT_EQ(h.n_owned, 4);
  EXPECT_EQ(h.n_ghost, 0);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(h.gid(k), kKnown[k].id);
    EXPECT_EQ(h.mat(k), kKnown[k].material);
    EXPECT_EQ(h.r(k), kKnown[k].r);
    EXPECT_EQ(h.m(k), g.mass[k]);
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(h.x(k, d), kKnown[k].x[d]);
      EXPECT_EQ(h.v(k, d), kKnown[k].v[d]);
      EXPECT_EQ(h.w(k, d), kKnown[k].w[d]);
      EXPECT_EQ(h.f(k, d), 0.0);
      EXPECT_EQ(h.t(k, d), 0.0);
      EXPECT_EQ(h.f_fluid(k, d), 0.0);
    }
  }
}

// Writing a data file for LIGGGHTS and reading it back gives the same state (the comparison
// with LIGGGHTS starts both codes from such a file).
TEST(GrainImport, WriteDataFileRoundTrip) {
  auto g = hdz::io::import_grains(kData + "/known.csv", channel_options());
  std::stringstream file;
  hdz::io::write_lammps_data(file, g, hdz::io::AxisBox{{0, 0, 0}, {1.6, 0.1, 0.6}}, 2);
  auto back = hdz::io::import_grains(file, "written.data", channel_options());
  EXPECT_EQ(back.format, GrainFileFormat::lammps_data);
  expect_known(back);

  // From HostGrains (the solver's storage) through the material -> type map.
  auto host = hdz::to_host_grains(g);
  auto again = hdz::imported_from_host(host, {{0, 1}, {1, 2}});
  EXPECT_EQ(again.type, g.type);
  std::stringstream file2;
  hdz::io::write_lammps_data(file2, again, hdz::io::AxisBox{{0, 0, 0}, {1.6, 0.1, 0.6}}, 2);
  expect_known(hdz::io::import_grains(file2, "written.data", channel_options()));

  EXPECT_THROW(hdz::imported_from_host(host, {{0, 1}}), std::invalid_argument);  // material 1 unmapped
  std::stringstream file3;
  EXPECT_THROW(hdz::io::write_lammps_data(file3, g, hdz::io::AxisBox{}, 1),
               std::invalid_argument);  // type 2 > 1
}

TEST(GrainImport, FormatDetectionAndSceneHelpers) {
  std::istringstream data("LAMMPS data file, via write_data, id type x\n\n1 atoms\n");
  EXPECT_EQ(hdz::io::detect_grain_file_format(data), GrainFileFormat::lammps_data);
  std::istringstream dump("ITEM: TIMESTEP\n0\n");
  EXPECT_EQ(hdz::io::detect_grain_file_format(dump), GrainFileFormat::lammps_dump);
  std::istringstream csv("# comment\nid,type,x,y,z,radius,mass\n");
  EXPECT_EQ(hdz::io::detect_grain_file_format(csv), GrainFileFormat::csv);
  EXPECT_EQ(hdz::io::grain_file_format_from_string("dump"), GrainFileFormat::lammps_dump);
  EXPECT_THROW(hdz::io::grain_file_format_from_string("xyz"), std::invalid_argument);
  auto m = hdz::io::type_materials_from_array({0, 2});
  EXPECT_EQ(m.at(1), 0);
  EXPECT_EQ(m.at(2), 2);
  EXPECT_THROW(hdz::io::type_materials_from_array({0.5}), std::invalid_argument);
}

TEST(GrainImport, MissingVelocityColumnsMeanZero) {
  const std::string dump =
      "ITEM: TIMESTEP\n7\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1.6\n0 0.1\n0 0.6\n"
      "ITEM: ATOMS id type x y z diameter density\n"
      "5 1 0.2 0.05 0.1 0.008 2650\n";
  std::istringstream in(dump);
  auto g = hdz::io::import_grains(in, "case.txt", channel_options());
  ASSERT_EQ(g.size(), 1);
  EXPECT_FALSE(g.has_velocities);
  EXPECT_FALSE(g.has_angular_velocities);
  EXPECT_EQ(g.radius[0], 0.004);
  for (int d = 0; d < 3; ++d) {
    EXPECT_EQ(g.v[0][d], 0.0);
    EXPECT_EQ(g.w[0][d], 0.0);
  }
  EXPECT_NE(g.log.find("velocities zero"), std::string::npos) << g.log;
}

TEST(GrainImport, DumpWithUnitsAndTimeItems) {
  // As LAMMPS writes with dump_modify units yes time yes: UNITS once, TIME in every snapshot.
  const std::string snap =
      "ITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0.0000000000000000e+00 1.6000000000000001e+00\n"
      "0.0000000000000000e+00 1.0000000000000001e-01\n0.0000000000000000e+00 5.9999999999999998e-01\n"
      "ITEM: ATOMS id type x y z radius mass\n";
  const std::string dump = "ITEM: UNITS\nsi\nITEM: TIME\n0\nITEM: TIMESTEP\n0\n" + snap +
                           "5 1 0.2 0.05 0.1 0.004 0.0007\nITEM: TIME\n0.0005\nITEM: TIMESTEP\n1000\n" +
                           snap + "5 1 0.3 0.05 0.1 0.004 0.0007\n";
  std::istringstream in(dump);
  auto g = hdz::io::import_grains(in, "case.txt", channel_options());
  EXPECT_EQ(g.timestep, 1000);
  ASSERT_EQ(g.size(), 1);
  EXPECT_EQ(g.x[0][0], 0.3);
}

TEST(GrainImport, DumpRepeatedTypeColumn) {
  const std::string dump =
      "ITEM: TIMESTEP\n7\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1.6\n0 0.1\n0 0.6\n"
      "ITEM: ATOMS id type type x y z ix iy iz vx vy vz fx fy fz omegax omegay omegaz radius mass\n"
      "5 2 2 0.2 0.05 0.1 0 0 0 1 2 3 0 0 0 4 5 6 0.004 0.0007\n";
  std::istringstream in(dump);
  auto g = hdz::io::import_grains(in, "case.txt", channel_options());
  ASSERT_EQ(g.size(), 1);
  EXPECT_EQ(g.type[0], 2);
  EXPECT_EQ(g.material[0], 1);
  EXPECT_EQ(g.v[0][2], 3.0);
  EXPECT_EQ(g.w[0][0], 4.0);
}

TEST(GrainImport, DataFileWithoutVelocitiesAndImageFlags) {
  const std::string data =
      "title\n\n1 atoms\n1 atom types\n0 1.6 xlo xhi\n0 0.1 ylo yhi\n0 0.6 zlo zhi\n\nAtoms\n\n"
      "1 1 0.008 2650 0.2 0.05 0.1\n";
  std::istringstream in(data);
  auto g = hdz::io::import_grains(in, "case.txt", channel_options());
  ASSERT_EQ(g.size(), 1);
  EXPECT_FALSE(g.has_velocities);
  EXPECT_EQ(g.x[0][0], 0.2);
}

// A random polydisperse packing of 2000 moving, spinning grains, written with 17 significant
// digits in all three formats (ids shuffled in the dump, as a parallel LIGGGHTS run writes them),
// must import to bit-identical positions, velocities and radii, and masses within rounding.
TEST(GrainImport, RandomPackingRoundTrip) {
  const int n = 2000;
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0, 1);
  struct G {
    std::int64_t id;
    int type;
    double x[3], v[3], w[3], r, rho;
  };
  std::vector<G> gs(n);
  const double radii[3] = {0.002, 0.004, 0.006};
  for (int k = 0; k < n; ++k) {
    G& g = gs[k];
    g.id = 3 * k + 7;  // sparse ids, as after grains were removed
    g.type = 1 + static_cast<int>(u(rng) * 2);
    g.r = radii[static_cast<int>(u(rng) * 3)];
    g.rho = 2650;
    g.x[0] = g.r + u(rng) * (1.6 - 2 * g.r);
    g.x[1] = g.r + u(rng) * (0.1 - 2 * g.r);
    g.x[2] = g.r + u(rng) * (0.6 - 2 * g.r);
    for (int d = 0; d < 3; ++d) {
      g.v[d] = 2 * u(rng) - 1;
      g.w[d] = 200 * u(rng) - 100;
    }
  }
  auto p17 = [](double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  std::string data =
      "random packing, units = si\n\n" + std::to_string(n) +
      " atoms\n2 atom types\n0 1.6 xlo xhi\n0 0.1 ylo yhi\n0 0.6 zlo zhi\n\nAtoms # granular\n\n";
  std::string dump = "ITEM: TIMESTEP\n8000\nITEM: NUMBER OF ATOMS\n" + std::to_string(n) +
                     "\nITEM: BOX BOUNDS ff ff ff\n0 1.6\n0 0.1\n0 0.6\nITEM: ATOMS id type x y z vx vy vz "
                     "omegax omegay omegaz radius mass\n";
  std::string csv = "id,type,x,y,z,vx,vy,vz,omegax,omegay,omegaz,diameter,density\n";
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  for (int k = 0; k < n; ++k) {
    const G& g = gs[k];
    data += std::to_string(g.id) + " " + std::to_string(g.type) + " " + p17(2 * g.r) + " " + p17(g.rho);
    for (double c : g.x) data += " " + p17(c);
    data += " 0 0 0\n";
    const G& h = gs[order[k]];
    dump += std::to_string(h.id) + " " + std::to_string(h.type);
    for (double c : h.x) dump += " " + p17(c);
    for (double c : h.v) dump += " " + p17(c);
    for (double c : h.w) dump += " " + p17(c);
    dump += " " + p17(h.r) + " " + p17(h.rho * 4.0 / 3.0 * kPi * h.r * h.r * h.r) + "\n";
    csv += std::to_string(g.id) + "," + std::to_string(g.type);
    for (double c : g.x) csv += "," + p17(c);
    for (double c : g.v) csv += "," + p17(c);
    for (double c : g.w) csv += "," + p17(c);
    csv += "," + p17(2 * g.r) + "," + p17(g.rho) + "\n";
  }
  data += "\nVelocities\n\n";
  for (int k = n - 1; k >= 0; --k) {  // any order
    const G& g = gs[k];
    data += std::to_string(g.id);
    for (double c : g.v) data += " " + p17(c);
    for (double c : g.w) data += " " + p17(c);
    data += "\n";
  }
  auto o = channel_options();
  o.max_wall_overlap_fraction = 0;  // generated clear of the walls
  std::istringstream a(data), b(dump), c(csv);
  auto ga = hdz::io::import_grains(a, "random.data", o);
  auto gb = hdz::io::import_grains(b, "random.dump", o);
  auto gc = hdz::io::import_grains(c, "random.csv", o);
  ASSERT_EQ(ga.size(), n);
  ASSERT_EQ(gb.size(), n);
  ASSERT_EQ(gc.size(), n);
  for (int k = 0; k < n; ++k) {
    const G& g = gs[k];  // generated in increasing id order, which is the import order
    for (const ImportedGrains* i : {&ga, &gb, &gc}) {
      ASSERT_EQ(i->id[k], g.id);
      ASSERT_EQ(i->material[k], g.type - 1);
      ASSERT_EQ(i->radius[k], g.r);
      for (int d = 0; d < 3; ++d) {
        ASSERT_EQ(i->x[k][d], g.x[d]);
        ASSERT_EQ(i->v[k][d], g.v[d]);
        ASSERT_EQ(i->w[k][d], g.w[d]);
      }
      const double m = g.rho * 4.0 / 3.0 * kPi * g.r * g.r * g.r;
      ASSERT_NEAR(i->mass[k], m, 1e-14 * m);  // rounding only (see expect_known)
    }
  }
  // The cell-list search for the largest grain-grain overlap against all pairs (same formula,
  // so equal to a few ulps); random placement overlaps many pairs, so the value is not trivial.
  double worst = 0;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const double dx = gs[i].x[0] - gs[j].x[0], dy = gs[i].x[1] - gs[j].x[1], dz = gs[i].x[2] - gs[j].x[2];
      const double delta = gs[i].r + gs[j].r - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (delta > 0) worst = std::max(worst, delta / std::min(gs[i].r, gs[j].r));
    }
  EXPECT_GT(worst, 0.1);
  for (const ImportedGrains* i : {&ga, &gb, &gc}) EXPECT_DOUBLE_EQ(i->max_grain_overlap, worst);
}

TEST(GrainImport, GrainGrainOverlap) {
  const std::string csv =
      "id,type,x,y,z,radius,density\n"
      "1,1,0.1,0.05,0.1,0.004,2650\n"
      "2,1,0.1079,0.05,0.1,0.004,2650\n"   // overlaps 1 by 0.1 mm = 2.5 % of r
      "3,1,0.1,0.05,0.1076,0.004,2650\n";  // overlaps 1 by 0.4 mm = 10 %
  auto o = channel_options();
  std::istringstream in(csv);
  auto g = hdz::io::import_grains(in, "case.txt", o);  // not enforced by default
  EXPECT_NEAR(g.max_grain_overlap, 0.1, 1e-9);         // decimal inputs: rounding of 1e-13 m
  EXPECT_NE(g.log.find("largest grain-grain overlap 0.1 of the smaller radius"), std::string::npos) << g.log;
  o.max_grain_overlap_fraction = 0.05;
  expect_error(csv, o, 4, 5, "grain 3 overlaps grain 1 (line 2) by 0.0004 m = 0.1 of the smaller radius");
  o.max_grain_overlap_fraction = 0.2;
  std::istringstream in2(csv);
  EXPECT_NO_THROW(hdz::io::import_grains(in2, "case.txt", o));
}

// --- wall overlap: the threshold is the stated fraction of the radius ------------------------

TEST(GrainImport, WallOverlapThreshold) {
  auto csv = [](double z) {
    std::ostringstream s;
    s << "id,type,x,y,z,radius,density\n1,1,0.2,0.05," << z << ",0.004,2650\n";
    return s.str();
  };
  auto o = channel_options();
  // r = 4 mm: z = 3.9 mm overlaps the bed by 2.5% of r (accepted at 5%), z = 3.7 mm by 7.5%.
  std::istringstream ok(csv(0.0039));
  auto g = hdz::io::import_grains(ok, "case.txt", o);
  EXPECT_NEAR(g.max_wall_overlap, 0.025, 1e-12);  // (r - z) / r with 1e-3 m values: rounding only
  EXPECT_NE(g.log.find("largest wall overlap 0.025 of a radius (allowed 0.05)"), std::string::npos) << g.log;
  expect_error(csv(0.0037), o, 2, 5, "overlaps wall 'bed'", "0.2 0.05 0.0037");
  o.max_wall_overlap_fraction = 0.1;  // the caller may allow more
  std::istringstream ok2(csv(0.0037));
  EXPECT_NO_THROW(hdz::io::import_grains(ok2, "case.txt", o));
}

// The barrier as a solid block: face at x = 1.6 - 0.3 - 0.045 = 1.255 m, 0.12 m high.
TEST(GrainImport, BarrierBlockOverlap) {
  auto o = channel_options();
  o.blocks = {{"barrier", hdz::io::AxisBox{{1.255, 0, 0}, {1.3, 0.1, 0.12}}}};
  auto csv = [](double x, double z) {
    std::ostringstream s;
    s << "id,type,x,y,z,radius,density\n1,1," << x << ",0.05," << z << ",0.004,2650\n";
    return s.str();
  };
  // Against the upstream face: 2.5 % of r overlap accepted, 7.5 % refused.
  std::istringstream ok(csv(1.2511, 0.06));
  auto g = hdz::io::import_grains(ok, "case.txt", o);
  EXPECT_NEAR(g.max_wall_overlap, 0.025, 1e-9);  // 1.2511 is not exact in binary: 1e-9 covers it
  expect_error(csv(1.2513, 0.06), o, 2, 5, "overlaps block 'barrier' by 0.0003 m");
  // Above the crest: distance to the top face; on the corner edge: the Euclidean distance.
  std::istringstream ok2(csv(1.27, 0.1239));
  EXPECT_NO_THROW(hdz::io::import_grains(ok2, "case.txt", o));
  expect_error(csv(1.27, 0.1237), o, 2, 5, "overlaps block 'barrier'");
  // Corner (x, z) = (1.255, 0.12): centre 3 mm before and 3 mm above it is 4.24 mm away: free;
  // 2 mm and 2 mm is 2.83 mm away: refused.
  std::istringstream ok3(csv(1.252, 0.123));
  EXPECT_NO_THROW(hdz::io::import_grains(ok3, "case.txt", o));
  expect_error(csv(1.253, 0.122), o, 2, 5, "overlaps block 'barrier'");
  // Centre inside the block.
  expect_error(csv(1.27, 0.06), o, 2, 5, "lies inside block 'barrier'");
}

// --- malformed data files --------------------------------------------------------------------

const std::string kHeader =
    "title line\n"       // 1
    "\n"                 // 2
    "2 atoms\n"          // 3
    "2 atom types\n"     // 4
    "0.0 1.6 xlo xhi\n"  // 5
    "0.0 0.1 ylo yhi\n"  // 6
    "0.0 0.6 zlo zhi\n"  // 7
    "\n";                // 8
const std::string kAtoms =
    "Atoms # granular\n"              // 9
    "\n"                              // 10
    "1 1 0.008 2650 0.1 0.05 0.1\n"   // 11
    "2 2 0.004 2500 0.2 0.05 0.1\n";  // 12

TEST(GrainImportErrors, DataMissingAtomsSection) {
  expect_error(kHeader, channel_options(), 9, 1, "missing Atoms section", "end of file");
  expect_error(kHeader + "Velocities\n\n1 0 0 0 0 0 0\n2 0 0 0 0 0 0\n", channel_options(), 9, 1,
               "Velocities section before the Atoms section");
}

TEST(GrainImportErrors, DataWrongColumnCount) {
  std::string t = kHeader + "Atoms\n\n1 1 0.008 2650 0.1 0.05\n";
  expect_error(t, channel_options(), 11, 24, "Atoms line has 6 columns");  // column after the line's end
  t = kHeader + "Atoms\n\n1 1 0.008 2650 0.1 0.05   # z forgotten\n";
  expect_error(t, channel_options(), 11, 24, "Atoms line has 6 columns");  // just past the last field
  t = kHeader + "Atoms\n\n1 1 0.008 2650 0.1 0.05 0.1 0 0 0 7\n";
  expect_error(t, channel_options(), 11, 35, "Atoms line has 11 columns");  // the first extra column
}

TEST(GrainImportErrors, DataNonNumeric) {
  std::string t = kHeader + "Atoms\n\n1 1 0.008 2650 0.1 0.05a 0.1\n";
  expect_error(t, channel_options(), 11, 20, "non-numeric value for coordinate y", "0.05a");
  t = kHeader + "Atoms\n\n1 x 0.008 2650 0.1 0.05 0.1\n";
  expect_error(t, channel_options(), 11, 3, "non-integer value for type", "x");
}

TEST(GrainImportErrors, DataDuplicateId) {
  std::string t = kHeader + "Atoms\n\n1 1 0.008 2650 0.1 0.05 0.1\n1 1 0.008 2650 0.2 0.05 0.1\n";
  expect_error(t, channel_options(), 12, 1, "duplicate id 1 (first on line 11)", "1");
  t = kHeader + kAtoms + "\nVelocities\n\n2 0 0 0 0 0 0\n2 0 0 0 0 0 0\n";
  expect_error(t, channel_options(), 17, 1, "duplicate id 2 in Velocities (first on line 16)");
}

TEST(GrainImportErrors, DataCountsDisagree) {
  // Header says 2 atoms, the section has 1 before Velocities starts.
  std::string t = kHeader + "Atoms\n\n1 1 0.008 2650 0.1 0.05 0.1\n\nVelocities\n";
  expect_error(t, channel_options(), 12, 1, "Atoms section ends after 1 of 2 lines", "blank line");
  // ... or the file ends.
  t = kHeader + "Atoms\n\n1 1 0.008 2650 0.1 0.05 0.1\n";
  expect_error(t, channel_options(), 12, 1, "Atoms section ends after 1 of 2 lines");
  // More lines than declared.
  t = kHeader + kAtoms + "3 1 0.008 2650 0.3 0.05 0.1\n";
  expect_error(t, channel_options(), 13, 1, "unexpected line after the Atoms # granular section");
  // A Velocities id that is not an atom.
  t = kHeader + kAtoms + "\nVelocities\n\n1 0 0 0 0 0 0\n9 0 0 0 0 0 0\n";
  expect_error(t, channel_options(), 17, 1, "Velocities line for id 9 that is not in Atoms");
}

TEST(GrainImportErrors, DataOtherAtomStyle) {
  std::string t = kHeader + "Atoms # full\n\n1 1 1 0 0.1 0.05 0.1\n";
  expect_error(t, channel_options(), 9, 9, "atom_style 'full'", "full");
  t = kHeader + "Bonds\n\n1 1 1 2\n";
  expect_error(t, channel_options(), 9, 1, "section 'Bonds' is not supported");
}

TEST(GrainImportErrors, DataTypeNotMapped) {
  auto o = channel_options();
  o.type_to_material = {{1, 0}};
  expect_error(kHeader + kAtoms, o, 12, 3, "atom type 2 has no hdz material (the scene maps 1->0)", "2");
  std::string t = kHeader + "Atoms\n\n1 3 0.008 2650 0.1 0.05 0.1\n";
  expect_error(t, channel_options(), 11, 3, "atom type 3 outside 1..2");
}

TEST(GrainImportErrors, DataNotSi) {
  // A title line from write_data that names another unit system.
  expect_error("LAMMPS data file via write_data, version 2 Aug 2023, timestep = 0, units = cgs\n",
               channel_options(), 1, 76, "data file written in units 'cgs'; hdz reads SI only", "cgs");
  // A box in millimetres.
  std::string t = "title\n\n2 atoms\n2 atom types\n0 1600 xlo xhi\n";
  expect_error(t, channel_options(), 5, 3, "implausible in SI units", "1600");
  // Diameter in millimetres inside an SI box.
  t = kHeader + "Atoms\n\n1 1 8 2650 0.1 0.05 0.1\n";
  expect_error(t, channel_options(), 11, 5, "radius 4 m outside [1e-06, 1] m", "8");
  // Density in g/cm^3 ... is 2.65 kg/m^3 and plausible by the limits; in g/mm^3 it is not.
  t = kHeader + "Atoms\n\n1 1 0.008 0.00265 0.1 0.05 0.1\n";
  expect_error(t, channel_options(), 11, 11, "density 0.00265 kg/m^3, outside [1, 100000]", "0.00265");
}

TEST(GrainImportErrors, DataOutsideDomainAndOwnBox) {
  auto o = channel_options();
  o.domain = hdz::io::AxisBox{{0, 0, 0}, {0.15, 0.1, 0.6}};
  expect_error(kHeader + kAtoms, o, 12, 16, "grain 2 centre outside the domain in x", "0.2 0.05 0.1");
  std::string t = kHeader + "Atoms\n\n1 1 0.008 2650 0.1 0.05 0.7\n";
  expect_error(t, channel_options(), 11, 16, "outside the file's own box in z");
}

// --- malformed dumps ---------------------------------------------------------------------------

const std::string kDumpHead =
    "ITEM: TIMESTEP\n"             // 1
    "100\n"                        // 2
    "ITEM: NUMBER OF ATOMS\n"      // 3
    "2\n"                          // 4
    "ITEM: BOX BOUNDS ff ff ff\n"  // 5
    "0 1.6\n0 0.1\n0 0.6\n";       // 6-8

TEST(GrainImportErrors, DumpMissingSection) {
  std::string t = "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n2\nITEM: ATOMS id type x y z radius mass\n";
  expect_error(t, channel_options(), 5, 1, "missing 'ITEM: BOX BOUNDS' before 'ITEM: ATOMS'");
  expect_error(kDumpHead, channel_options(), 9, 1, "has no 'ITEM: ATOMS' section", "end of file");
  expect_error("ITEM: NUMBER OF ATOMS\n2\n", channel_options(), 1, 1, "expected 'ITEM: TIMESTEP'");
}

TEST(GrainImportErrors, DumpMissingColumns) {
  // The columns are checked on the header line, before any atom line is parsed.
  const std::string two = "1 1 0.1 0.05 0.1 0 0 0 0.004\n2 1 0.2 0.05 0.1 0 0 0 0.004\n";
  std::string t = kDumpHead + "ITEM: ATOMS id type x y z vx vy vz radius\n" + two;
  expect_error(t, channel_options(), 9, 1, "missing column: mass or density");
  t = kDumpHead + "ITEM: ATOMS id type x y z vx vy vz mass\n" + two;
  expect_error(t, channel_options(), 9, 1, "missing column: radius or diameter");
  t = kDumpHead + "ITEM: ATOMS id type x y z vx vz radius mass\n" + two;
  expect_error(t, channel_options(), 9, 1, "velocity needs all of vx vy vz");
  // A repeated column ("id type type x y z ...", common in LIGGGHTS inputs) must repeat the value.
  t = kDumpHead + "ITEM: ATOMS id type x y z x radius mass\n" +
      "1 1 0.1 0.05 0.1 0.1 0.004 0.0007\n2 1 0.2 0.05 0.1 0.25 0.004 0.0007\n";
  expect_error(t, channel_options(), 11, 18,
               "column 6 ('x') repeats column 3 ('x') with a different value '0.2'", "0.25");
  t = kDumpHead + "ITEM: ATOMS type x y z vx vy vz radius mass\n" + two;
  expect_error(t, channel_options(), 9, 1, "missing column: id");
}

TEST(GrainImportErrors, DumpWrongColumnCountAndNonNumeric) {
  const std::string h = kDumpHead + "ITEM: ATOMS id type x y z radius mass\n";
  expect_error(h + "1 1 0.1 0.05 0.1 0.004\n2 1 0.2 0.05 0.1 0.004 0.0007\n", channel_options(), 10, 23,
               "line has 6 columns, the ITEM: ATOMS line 9 names 7");
  expect_error(h + "1 1 0.1 0.05 0.1 0.004 0.0007\n2 1 0.2 0.05 nan 0.004 0.0007\n", channel_options(), 11,
               14, "coordinate z", "nan");
  expect_error(h + "1 1 0.1 0.05 0.1 0.004 0.0007\n2 1 0.2 0.05 0.1 0.004 7e-4kg\n", channel_options(), 11,
               24, "non-numeric value for mass", "7e-4kg");
}

TEST(GrainImportErrors, DumpTruncatedAndUnits) {
  const std::string h = kDumpHead + "ITEM: ATOMS id type x y z radius mass\n";
  expect_error(h + "1 1 0.1 0.05 0.1 0.004 0.0007\n", channel_options(), 11, 1, "ends after 1 of 2 lines");
  // LAMMPS writes ITEM: UNITS (first snapshot) and ITEM: TIME before ITEM: TIMESTEP.
  expect_error("ITEM: UNITS\nlj\n" + kDumpHead, channel_options(), 2, 1,
               "dump written in units 'lj'; hdz reads SI only", "lj");
  expect_error("ITEM: UNITS\nsi\nITEM: TIME\n0.5s\n" + kDumpHead, channel_options(), 4, 1,
               "non-numeric value for time", "0.5s");
  expect_error("ITEM: UNITS\nsi\nITEM: NUMBER OF ATOMS\n2\n", channel_options(), 3, 1,
               "expected 'ITEM: TIMESTEP'");
  std::string u = "ITEM: TIMESTEP\n100\nITEM: UNITS\nlj\n";
  expect_error(u, channel_options(), 4, 1, "dump written in units 'lj'; hdz reads SI only", "lj");
  // Mass in grams with an SI radius: density 2650e3 kg/m^3.
  expect_error(h + "1 1 0.1 0.05 0.1 0.004 0.71\n2 1 0.2 0.05 0.1 0.004 0.71\n", channel_options(), 10, 24,
               "gives density");
}

// --- malformed CSV -----------------------------------------------------------------------------

TEST(GrainImportErrors, Csv) {
  const std::string h = "id,type,x,y,z,radius,density\n";
  expect_error(h + "1,1,0.1,0.05,0.1,0.004\n", channel_options(), 2, 23,
               "line has 6 columns, the header (line 1)");
  expect_error(h + "1,1,0.1,0.05,0.1,0.004,2650,9\n", channel_options(), 2, 29, "line has 8 columns");
  expect_error(h + "1,1,0.1,,0.1,0.004,2650\n", channel_options(), 2, 9, "missing value for coordinate y",
               "");
  expect_error(h + "1,1,0.1,0.05,0.1,four,2650\n", channel_options(), 2, 18, "non-numeric value for radius",
               "four");
  expect_error(h + "1,1,0.1,0.05,0.1,4,2650\n", channel_options(), 2, 18, "radius 4 m outside");
  expect_error(h + "1,1,0.1,0.05,0.1,0.004,2650\n1,1,0.2,0.05,0.1,0.004,2650\n", channel_options(), 3, 1,
               "duplicate id 1 (first on line 2)");
  expect_error("id,type,x,y,z,density\n1,1,0.1,0.05,0.1,2650\n", channel_options(), 1, 1,
               "missing column: radius or diameter");
  expect_error(h, channel_options(), 2, 1, "header but no grains");
  expect_error(h + "1,1,-0.001,0.05,0.1,0.004,2650\n", channel_options(), 2, 5,
               "centre outside the domain in x");
  expect_error(h + "1,1,150,0.05,0.1,0.004,2650\n", channel_options(), 2, 5, "implausible in SI units");
}

TEST(GrainImportErrors, CannotOpen) {
  try {
    hdz::io::import_grains(kData + "/does_not_exist.data", channel_options());
    ADD_FAILURE() << "no error";
  } catch (const ImportError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

}  // namespace
