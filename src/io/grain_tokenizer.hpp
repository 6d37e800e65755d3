// Tokenizer of the grain-file readers: a line source with 1-based line numbers (LineReader),
// whitespace and CSV fields with the column they start at (Tok), numbers parsed with the place of
// any error, and the small string helpers the readers share. Internal to src/io/grain_*.cpp.
#pragma once

#include <cstdint>
#include <istream>
#include <string>
#include <utility>
#include <vector>

#include "src/io/grain_import.hpp"

namespace hdz::io::detail {

/// A token of a line with its 1-based starting column.
struct Tok {
  std::string text;
  int col = 0;
};

std::string lower(std::string s);
/// %.6g, for messages.
std::string fmt(double v);

/// Whitespace tokens of `line`; with strip_comment, everything from '#' on is dropped (LAMMPS
/// data files allow comments anywhere). `comment_col` gets the column of '#' (0 if none).
std::vector<Tok> split_ws(const std::string& line, bool strip_comment, int* comment_col = nullptr);

/// Comma-separated fields of `line`, each trimmed of surrounding blanks; an empty field keeps the
/// column where it starts.
std::vector<Tok> split_csv(const std::string& line);

bool is_blank(const std::string& s);
std::string trim(const std::string& s);

/// Line source with 1-based line numbers; strips a trailing '\r' (files written on Windows).
class LineReader {
 public:
  LineReader(std::istream& in, std::string name) : in_(in), name_(std::move(name)) {}
  bool next(std::string& line) {
    if (!std::getline(in_, line)) return false;
    ++lineno_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }
  int lineno() const { return lineno_; }
  const std::string& name() const { return name_; }
  std::istream& stream() { return in_; }
  void seek(std::streampos pos, int lineno) {
    in_.clear();
    in_.seekg(pos);
    lineno_ = lineno;
  }

  [[noreturn]] void fail(int line, int col, const std::string& msg, const std::string& text) const {
    throw ImportError(name_, line, col, msg, text);
  }
  [[noreturn]] void fail(int line, const Tok& t, const std::string& msg) const {
    throw ImportError(name_, line, t.col, msg, t.text);
  }
  /// An error at the end of the input: the line after the last one, column 1.
  [[noreturn]] void fail_eof(const std::string& msg) const {
    throw ImportError(name_, lineno_ + 1, 1, msg, "end of file");
  }

 private:
  std::istream& in_;
  std::string name_;
  int lineno_ = 0;
};

/// Bytes from the stream's position to its end (-1 if the stream cannot tell), leaving the
/// position where it was; used to check declared counts before allocating for them.
std::int64_t bytes_left(std::istream& in);

/// The column just past the last token (where a missing field would start).
int past_end(const std::vector<Tok>& t);

/// The value of token t of line `line`; a missing, non-numeric or non-finite value throws
/// ImportError at the token, naming `what`.
double parse_double(const LineReader& rd, int line, const Tok& t, const std::string& what);
/// Same for an integer.
std::int64_t parse_int(const LineReader& rd, int line, const Tok& t, const std::string& what);

}  // namespace hdz::io::detail
