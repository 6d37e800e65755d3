// libFuzzer entry for the scene parser and schema (tests/fuzz/CMakeLists.txt, HDZ_FUZZ=ON): any
// input must be accepted or refused with a SceneError that starts with "scene.toml:LINE: ";
// anything else (another exception, a crash, a sanitizer report) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "src/io/scene.hpp"

namespace {
bool has_line_prefix(const char* what, const char* name) {
  const std::size_t n = std::strlen(name);
  if (std::strncmp(what, name, n) != 0 || what[n] != ':') return false;
  const char* p = what + n + 1;
  if (*p < '0' || *p > '9') return false;
  while (*p >= '0' && *p <= '9') ++p;
  return p[0] == ':' && p[1] == ' ';
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    hdz::Scene s = hdz::Scene::from_string(text, "scene.toml");
    (void)s.hash();
  } catch (const hdz::SceneError& e) {
    if (!has_line_prefix(e.what(), "scene.toml")) {
      std::fprintf(stderr, "finding: error without file:line: %s\n", e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "finding: not a SceneError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
