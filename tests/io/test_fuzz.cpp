// Seeded mutation fuzzing of every input hdz reads from a user: the scenes in inputs/ through the
// scene parser and schema, and the three grain-file formats (tests/io/data) through the readers.
// Each mutated input must be accepted or refused with the project's error type whose message
// starts with "file:line" (SceneError) or "file:line:column" (ImportError); any other exception
// fails the test. A grain reader is also bounded in the bytes it may pull from its input (a
// multiple of the input's size), which turns a reader that loops without consuming into a
// failure instead of a hang, without a wall-clock limit. The longer libFuzzer campaign over the
// same entry points is tests/fuzz/ (docs/import.md, "Robustness").
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <streambuf>
#include <string>
#include <vector>

#include "src/io/grain_import.hpp"
#include "src/io/scene.hpp"

namespace {

using hdz::io::GrainFileFormat;
using hdz::io::GrainImportOptions;
using hdz::io::ImportError;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << "cannot open " << path;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A read-only stream buffer over a string that hands out small chunks and counts every byte it
/// hands out (seeks included), so a reader that keeps re-reading is caught by a byte budget.
class CountingBuf : public std::streambuf {
 public:
  CountingBuf(const std::string& s, std::size_t budget) : s_(s), budget_(budget) {}
  bool over_budget() const { return over_; }

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    const std::size_t pos = base_ + static_cast<std::size_t>(egptr() - eback());
    return fill(pos);
  }
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    const std::size_t cur = base_ + static_cast<std::size_t>(gptr() - eback());
    const off_type at = dir == std::ios_base::beg   ? off
                        : dir == std::ios_base::cur ? static_cast<off_type>(cur) + off
                                                    : static_cast<off_type>(s_.size()) + off;
    return seekpos(at, std::ios_base::in);
  }
  pos_type seekpos(pos_type p, std::ios_base::openmode) override {
    const off_type at = p;
    if (at < 0 || static_cast<std::size_t>(at) > s_.size()) return pos_type(off_type(-1));
    base_ = static_cast<std::size_t>(at);
    char* b = const_cast<char*>(s_.data()) + base_;
    setg(b, b, b);  // empty: the next read refills (and counts) from here
    return p;
  }

 private:
  int_type fill(std::size_t pos) {
    if (pos >= s_.size()) return traits_type::eof();
    const std::size_t n = std::min<std::size_t>(kChunk, s_.size() - pos);
    delivered_ += n;
    if (delivered_ > budget_) {
      over_ = true;
      return traits_type::eof();
    }
    base_ = pos;
    char* b = const_cast<char*>(s_.data()) + pos;
    setg(b, b, b + n);
    return traits_type::to_int_type(*b);
  }
  static constexpr std::size_t kChunk = 64;
  const std::string& s_;
  std::size_t budget_;
  std::size_t base_ = 0, delivered_ = 0;
  bool over_ = false;
};

/// Numbers a mutation puts in place of a number: the extremes, signs and non-finite spellings.
const std::vector<std::string> kNumbers = {
    "1e308",      "-1e308", "1e-308", "nan",  "-nan",          "inf",   "-inf",
    "0",          "-0",     "-1",     "1e12", "1000000000000", "-1e12", "99999999999999999999",
    "2147483648", "0x10",   "1.5"};

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}

  /// One to three random edits of `s` (the kinds are those a user's editor or a truncated copy
  /// produces: stray bytes, lost or doubled text, numbers out of any range, misspelt names).
  std::string operator()(std::string s) {
    const int edits = 1 + pick(3);
    for (int e = 0; e < edits; ++e) {
      if (s.empty()) s = "x";
      switch (pick(7)) {
        case 0: {  // byte flip (any byte, NUL and high bytes included)
          s[pos(s)] = static_cast<char>(pick(256));
          break;
        }
        case 1: {  // deletion of a short range
          const std::size_t p = pos(s);
          s.erase(p, 1 + pick(40));
          break;
        }
        case 2: {  // duplication of a range (often whole lines)
          const std::size_t p = pos(s);
          const std::string piece = s.substr(p, 1 + pick(120));
          s.insert(pos(s), piece);
          break;
        }
        case 3:
        case 4: {  // a number swapped for an extreme or non-finite one
          auto spans = numbers(s);
          if (spans.empty()) break;
          const auto [a, n] = spans[pick(static_cast<int>(spans.size()))];
          s.replace(a, n, kNumbers[pick(static_cast<int>(kNumbers.size()))]);
          break;
        }
        case 5: {  // truncation
          s.resize(pos(s));
          break;
        }
        case 6: {  // a name (key, column, section word) renamed by one letter
          auto spans = words(s);
          if (spans.empty()) break;
          const auto [a, n] = spans[pick(static_cast<int>(spans.size()))];
          s[a + pick(static_cast<int>(n))] = static_cast<char>('a' + pick(26));
          break;
        }
      }
    }
    return s;
  }

 private:
  int pick(int n) { return static_cast<int>(rng_() % static_cast<std::uint64_t>(n)); }
  std::size_t pos(const std::string& s) { return static_cast<std::size_t>(rng_() % s.size()); }
  static bool digit(char c) { return c >= '0' && c <= '9'; }
  static bool alpha(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
  /// Spans of number-like text (digits with sign, point and exponent).
  static std::vector<std::pair<std::size_t, std::size_t>> numbers(const std::string& s) {
    std::vector<std::pair<std::size_t, std::size_t>> out;
    for (std::size_t i = 0; i < s.size();) {
      if (!digit(s[i]) || (i > 0 && alpha(s[i - 1]))) {
        ++i;
        continue;
      }
      std::size_t a = i > 0 && (s[i - 1] == '-' || s[i - 1] == '+' || s[i - 1] == '.') ? i - 1 : i, j = i;
      while (j < s.size() && (digit(s[j]) || s[j] == '.' || s[j] == 'e' || s[j] == 'E' ||
                              ((s[j] == '-' || s[j] == '+') && (s[j - 1] == 'e' || s[j - 1] == 'E'))))
        ++j;
      out.push_back({a, j - a});
      i = j;
    }
    return out;
  }
  static std::vector<std::pair<std::size_t, std::size_t>> words(const std::string& s) {
    std::vector<std::pair<std::size_t, std::size_t>> out;
    for (std::size_t i = 0; i < s.size();) {
      if (!alpha(s[i])) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < s.size() && (alpha(s[j]) || digit(s[j]))) ++j;
      out.push_back({i, j - i});
      i = j;
    }
    return out;
  }
  std::mt19937_64 rng_;
};

std::string escape_regex(const std::string& s) {
  static const std::regex special(R"([.^$|()\[\]{}*+?\\])");
  return std::regex_replace(s, special, R"(\$&)");
}

/// A short printable excerpt of a failing input, for the failure message.
std::string show(const std::string& s) {
  std::string o;
  for (char c : s.substr(0, 400)) o += (c == '\n' || (c >= 32 && c < 127)) ? c : '?';
  return o;
}

struct Outcome {
  int accepted = 0, refused = 0;
};

const char* kSceneFiles[] = {"B1.toml",         "B2.toml",         "DM.toml",        "DM_calibration.toml",
                             "M.toml",          "T.toml",          "demo.toml",      "demo_dry.toml",
                             "reduced/B1.toml", "reduced/B2.toml", "reduced/M.toml", "reduced/T.toml"};

TEST(Fuzz, MutatedScenesAreAcceptedOrRefusedWithFileAndLine) {
  constexpr int kPerScene = 160;
  Outcome out;
  for (const char* f : kSceneFiles) {
    const std::string name = std::string("inputs/") + f;
    const std::string original = slurp(std::string(HDZ_SOURCE_DIR) + "/" + name);
    ASSERT_FALSE(original.empty()) << name;
    // "name:LINE: " and, for a key, the key in quotes; a parse error names no key.
    const std::regex prefix("^" + escape_regex(name) + ":[0-9]+: ");
    Mutator mutate(0x5eed0000u + static_cast<std::uint64_t>(original.size()));
    for (int k = 0; k < kPerScene; ++k) {
      const std::string text = mutate(original);
      try {
        hdz::Scene s = hdz::Scene::from_string(text, name);
        (void)s.hash();  // the resolved scene can be echoed
        ++out.accepted;
      } catch (const hdz::SceneError& e) {
        ++out.refused;
        EXPECT_TRUE(std::regex_search(e.what(), prefix))
            << name << " mutation " << k << ": error without file:line: " << e.what() << "\n---\n"
            << show(text);
      } catch (const std::exception& e) {
        ADD_FAILURE() << name << " mutation " << k << ": not a SceneError: " << e.what() << "\n---\n"
                      << show(text);
      }
    }
  }
  std::printf("fuzz: %d mutated scenes, %d accepted, %d refused\n", out.accepted + out.refused, out.accepted,
              out.refused);
  // The mutations must reach past the parser: both outcomes occur.
  EXPECT_GT(out.accepted, 0);
  EXPECT_GT(out.refused, 0);
}

TEST(Fuzz, MutatedGrainFilesAreAcceptedOrRefusedWithFileLineAndColumn) {
  constexpr int kPerFile = 500;
  GrainImportOptions opt;
  opt.type_to_material = {{1, 0}, {2, 1}, {3, 0}};
  Outcome total;
  for (const char* f : {"known.data", "known.dump", "known.csv"}) {
    const std::string name = f;
    const std::string original = slurp(std::string(HDZ_IO_TEST_DATA) + "/" + name);
    ASSERT_FALSE(original.empty()) << name;
    const std::regex prefix("^" + escape_regex(name) + ":[0-9]+:[0-9]+: ");
    Mutator mutate(0xf11e0000u + static_cast<std::uint64_t>(original.size()));
    Outcome out;
    for (int k = 0; k < kPerFile; ++k) {
      const std::string text = mutate(original);
      // Every reader reads its input at most twice (the dump's two passes, plus the format
      // detection's first line): four times the size and a chunk's slack is generous.
      CountingBuf buf(text, 4 * text.size() + 256);
      std::istream in(&buf);
      try {
        auto g = hdz::io::import_grains(in, name, opt);
        EXPECT_FALSE(buf.over_budget()) << name << " mutation " << k << ": read past its byte budget";
        EXPECT_GT(g.size(), 0);
        ++out.accepted;
      } catch (const ImportError& e) {
        ++out.refused;
        EXPECT_FALSE(buf.over_budget()) << name << " mutation " << k << ": read past its byte budget";
        EXPECT_TRUE(std::regex_search(e.what(), prefix))
            << name << " mutation " << k << ": error without file:line:column: " << e.what() << "\n---\n"
            << show(text);
      } catch (const std::exception& e) {
        ADD_FAILURE() << name << " mutation " << k << ": not an ImportError: " << e.what() << "\n---\n"
                      << show(text);
      }
    }
    std::printf("fuzz: %d mutated %s, %d accepted, %d refused\n", out.accepted + out.refused, f, out.accepted,
                out.refused);
    EXPECT_GT(out.accepted, 0) << name;
    EXPECT_GT(out.refused, 0) << name;
    total.accepted += out.accepted;
    total.refused += out.refused;
  }
}

/// The case first found by hand: a header that declares 10^12 atoms must be refused at that
/// line before anything is allocated for them (it ended in std::bad_alloc).
TEST(Fuzz, DataFileDeclaringMoreAtomsThanItCanHoldIsRefusedAtTheHeader) {
  std::string text = slurp(std::string(HDZ_IO_TEST_DATA) + "/known.data");
  const auto at = text.find("4 atoms");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 1, "1000000000000");
  std::istringstream in(text);
  GrainImportOptions opt;
  opt.type_to_material = {{1, 0}, {2, 1}};
  try {
    hdz::io::import_grains(in, "big.data", opt);
    FAIL() << "accepted";
  } catch (const ImportError& e) {
    EXPECT_EQ(e.line(), 3) << e.what();
    EXPECT_EQ(e.column(), 1) << e.what();
    EXPECT_NE(e.message().find("1000000000000 atoms"), std::string::npos) << e.what();
  }
}

/// Scaled coordinates are fractions of a box, and a CSV file has none: refused at the header's
/// column (they were scaled by an absent box, an undefined read).
TEST(Fuzz, CsvWithScaledCoordinatesIsRefusedAtTheColumn) {
  std::istringstream in("id,type,xs,y,z,radius,density\n1,1,0.5,0.02,0.01,0.004,2650\n");
  GrainImportOptions opt;
  opt.type_to_material = {{1, 0}};
  try {
    hdz::io::import_grains(in, "scaled.csv", opt);
    FAIL() << "accepted";
  } catch (const ImportError& e) {
    EXPECT_EQ(e.line(), 1) << e.what();
    EXPECT_EQ(e.column(), 9) << e.what();
    EXPECT_EQ(e.text(), "xs") << e.what();
  }
}

}  // namespace
