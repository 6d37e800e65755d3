// The run's HDF5 file: groups created on demand, fixed arrays, extendible time series, attributes.
// A file is written as NAME.partial and renamed to NAME only by close(): a file without the
// suffix is always complete; an interrupted run leaves the .partial file (readable, flushed).
// Files are opened without HDF5's file locks and written with a version-2 superblock (no
// "open for writing" flags): a reader may open a running run's output at any time and sees it as
// of its last flush, and a file whose writer was killed opens again without repair. (SWMR is not
// used: HDF5 1.10 allows no new groups or datasets once SWMR writing has started.)
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace hdz::io {

class H5File {
 public:
  /// replace: like create, but an existing complete NAME stays until close() renames the new
  /// file over it (a checkpoint: a kill while writing leaves the previous one usable).
  enum class Mode { create, replace, append, read };

  H5File() = default;
  /// create: new NAME.partial (an existing one is replaced); append: reopen NAME.partial (or
  /// NAME, which is first renamed back to NAME.partial) to continue a resumed run; read: NAME.
  H5File(const std::string& path, Mode mode);
  ~H5File();
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  H5File(H5File&& o) noexcept;
  H5File& operator=(H5File&& o) noexcept;

  bool is_open() const { return file_ >= 0; }
  /// append: the file opened only once its superblock's status flags were cleared (a file of
  /// the earlier format left by a killed writer).
  bool repaired() const { return repaired_; }
  const std::string& path() const { return path_; }

  /// Attributes on a group (created if missing); "/" is the root.
  void write_attr(const std::string& group, const std::string& name, const std::string& value);
  void write_attr(const std::string& group, const std::string& name, double value);
  void write_attr(const std::string& group, const std::string& name, std::int64_t value);

  /// A fixed dataset at `path` ("/fields/100/T_s"), row-major with the given dims; replaced if
  /// it exists. Intermediate groups are created.
  void write_array(const std::string& path, const std::vector<double>& data,
                   const std::vector<std::uint64_t>& dims);
  void write_array(const std::string& path, const std::vector<std::int64_t>& data,
                   const std::vector<std::uint64_t>& dims);
  void write_string(const std::string& path, const std::string& text);

  /// Extendible time series: append one value to a 1-D dataset, or one row to a 2-D dataset
  /// (n_rows x row.size()), created on first use. Rows are held in memory and written together at
  /// the next flush(), close() or read of the file (one HDF5 extent change per series and flush
  /// instead of one per row): a reader of the growing file sees them from the next flush on.
  void append(const std::string& path, double value);
  void append_row(const std::string& path, const std::vector<double>& row);
  /// Cut an extendible dataset back to n rows (a resumed run drops rows past its checkpoint).
  void truncate(const std::string& path, std::uint64_t n_rows);
  std::uint64_t rows(const std::string& path) const;

  bool exists(const std::string& path) const;
  bool is_dataset(const std::string& path) const;
  /// Names of the members of a group (datasets and groups), sorted.
  std::vector<std::string> children(const std::string& group) const;
  std::vector<double> read_doubles(const std::string& path) const;
  std::vector<std::int64_t> read_ints(const std::string& path) const;
  std::vector<std::uint64_t> dims(const std::string& path) const;
  std::string read_string(const std::string& path) const;
  double read_attr_double(const std::string& group, const std::string& name) const;
  std::string read_attr_string(const std::string& group, const std::string& name) const;

  /// Flush to disk so readers (hdz plot) see what is written.
  void flush();
  /// Flush and fsync: what is written survives a power cut (before a checkpoint records it).
  void sync();
  /// Flush, close, and (for a written file) drop the .partial suffix: the file is complete.
  void close();

 private:
  struct PendingRows {
    std::uint64_t cols = 0;  // 0: a 1-D series
    std::vector<double> data;
  };
  mutable std::map<std::string, PendingRows> pending_;                    // series rows not yet in the file
  void write_pending() const;                                             // writes and clears pending_
  PendingRows& pending_for(const std::string& path, std::uint64_t cols);  // checks the shape
  std::int64_t file_ = -1;                                                // hid_t
  std::string path_;                                                      // final name
  bool writing_ = false;
  bool repaired_ = false;
  std::int64_t ensure_group(const std::string& group);
};

}  // namespace hdz::io
