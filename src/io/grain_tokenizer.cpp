// Tokenizer of the grain-file readers, see grain_tokenizer.hpp.
#include "src/io/grain_tokenizer.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace hdz::io::detail {

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::vector<Tok> split_ws(const std::string& line, bool strip_comment, int* comment_col) {
  std::vector<Tok> out;
  std::size_t end = line.size();
  if (comment_col) *comment_col = 0;
  if (strip_comment) {
    auto h = line.find('#');
    if (h != std::string::npos) {
      end = h;
      if (comment_col) *comment_col = static_cast<int>(h) + 1;
    }
  }
  std::size_t i = 0;
  while (i < end) {
    while (i < end && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i >= end) break;
    std::size_t j = i;
    while (j < end && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    out.push_back({line.substr(i, j - i), static_cast<int>(i) + 1});
    i = j;
  }
  return out;
}

std::vector<Tok> split_csv(const std::string& line) {
  std::vector<Tok> out;
  std::size_t i = 0;
  while (true) {
    std::size_t j = line.find(',', i);
    if (j == std::string::npos) j = line.size();
    std::size_t a = i, b = j;
    while (a < b && std::isspace(static_cast<unsigned char>(line[a]))) ++a;
    while (b > a && std::isspace(static_cast<unsigned char>(line[b - 1]))) --b;
    out.push_back({line.substr(a, b - a), static_cast<int>(a == b ? i : a) + 1});
    if (j == line.size()) break;
    i = j + 1;
  }
  return out;
}

bool is_blank(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isspace(static_cast<unsigned char>(c)); });
}

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::int64_t bytes_left(std::istream& in) {
  if (in.eof()) return 0;  // the last line had no newline: nothing is left
  const auto here = in.tellg();
  if (here < 0) return -1;
  in.seekg(0, std::ios::end);
  const auto end = in.tellg();
  in.clear();
  in.seekg(here);
  return end < here ? -1 : static_cast<std::int64_t>(end - here);
}

int past_end(const std::vector<Tok>& t) {
  return t.empty() ? 1 : t.back().col + static_cast<int>(t.back().text.size());
}

double parse_double(const LineReader& rd, int line, const Tok& t, const std::string& what) {
  double v = 0;
  const char* b = t.text.data();
  const char* e = b + t.text.size();
  if (b != e && *b == '+') ++b;  // from_chars refuses a leading '+', C's strtod and LAMMPS accept it
  auto [p, ec] = std::from_chars(b, e, v);
  if (t.text.empty()) rd.fail(line, t.col, "missing value for " + what, t.text);
  if (ec != std::errc() || p != e) rd.fail(line, t, "non-numeric value for " + what);
  if (!std::isfinite(v)) rd.fail(line, t, "non-finite value for " + what);
  return v;
}

std::int64_t parse_int(const LineReader& rd, int line, const Tok& t, const std::string& what) {
  std::int64_t v = 0;
  const char* b = t.text.data();
  const char* e = b + t.text.size();
  if (b != e && *b == '+') ++b;
  if (t.text.empty()) rd.fail(line, t.col, "missing value for " + what, t.text);
  auto [p, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || p != e) rd.fail(line, t, "non-integer value for " + what);
  return v;
}

}  // namespace hdz::io::detail
