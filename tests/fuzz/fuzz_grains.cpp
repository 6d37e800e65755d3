// libFuzzer entry for the three grain-file readers (tests/fuzz/CMakeLists.txt, HDZ_FUZZ=ON). The
// first byte picks the format (automatic detection, data, dump, CSV), the rest is the file. Any
// input must be accepted or refused with an ImportError that starts with "grains:LINE:COLUMN: ";
// anything else is a finding. Kokkos is brought up once: the overlap check uses the cell list.
#include <Kokkos_Core.hpp>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "src/io/grain_import.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // Not libFuzzer's arguments: Kokkos would read them as its own. Threads: OMP_NUM_THREADS.
  static char name[] = "hdz_fuzz_grains";
  static char* argv[] = {name, nullptr};
  int argc = 1;
  Kokkos::initialize(argc, argv);
  std::atexit([] { Kokkos::finalize(); });
  return 0;
}

namespace {
bool has_place_prefix(const std::string& what) {
  const std::string name = "grains:";
  if (what.compare(0, name.size(), name) != 0) return false;
  std::size_t p = name.size();
  for (int field = 0; field < 2; ++field) {
    const std::size_t start = p;
    while (p < what.size() && what[p] >= '0' && what[p] <= '9') ++p;
    if (p == start || p >= what.size() || what[p] != ':') return false;
    ++p;
  }
  return p < what.size() && what[p] == ' ';
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const hdz::io::GrainFileFormat formats[4] = {
      hdz::io::GrainFileFormat::automatic, hdz::io::GrainFileFormat::lammps_data,
      hdz::io::GrainFileFormat::lammps_dump, hdz::io::GrainFileFormat::csv};
  hdz::io::GrainImportOptions opt;
  opt.format = formats[data[0] % 4];
  opt.type_to_material = {{1, 0}, {2, 1}, {3, 0}};
  std::istringstream in(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  try {
    (void)hdz::io::import_grains(in, "grains", opt);
  } catch (const hdz::io::ImportError& e) {
    if (!has_place_prefix(e.what())) {
      std::fprintf(stderr, "finding: error without file:line:column: %s\n", e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "finding: not an ImportError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
