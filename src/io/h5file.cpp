// HDF5 file wrapper: see h5file.hpp. Plain C API of HDF5, errors turned into exceptions.
#include "src/io/h5file.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace hdz::io {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& path) {
  throw std::runtime_error("HDF5: " + what + " '" + path + "'");
}

// Split "/a/b/c" into parent "/a/b" and leaf "c".
std::pair<std::string, std::string> split_path(const std::string& path) {
  auto pos = path.find_last_of('/');
  if (pos == std::string::npos) return {"/", path};
  std::string parent = path.substr(0, pos);
  return {parent.empty() ? "/" : parent, path.substr(pos + 1)};
}

struct Silence {  // HDF5 prints its own error stack unless told not to
  H5E_auto2_t func = nullptr;
  void* data = nullptr;
  Silence() {
    H5Eget_auto2(H5E_DEFAULT, &func, &data);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~Silence() { H5Eset_auto2(H5E_DEFAULT, func, data); }
};

bool link_exists(hid_t file, const std::string& path) {
  if (path == "/") return true;
  Silence quiet;
  // Check each component so that a missing parent does not raise.
  std::string cur;
  size_t start = 1;
  while (start <= path.size()) {
    size_t end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    cur += "/" + path.substr(start, end - start);
    if (H5Lexists(file, cur.c_str(), H5P_DEFAULT) <= 0) return false;
    start = end + 1;
  }
  return true;
}

// File access for every open: no file locks. HDF5 1.10.7+ takes a lock for the whole time a
// file is open, so a reader (h5py, hdz plot) of a running run's output would be refused; the
// output is made consistent by its flushes instead (see h5file.hpp).
hid_t access_list(bool clear_status_flags = false) {
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  H5Pset_file_locking(fapl, 0, 1);
  if (clear_status_flags) {
    // What h5clear does: a file-access property the library registers for it ("clear the
    // superblock's status flags on open"); set through the generic property API.
    hbool_t yes = 1;
    H5Pset(fapl, "clear_status_flags", &yes);
  }
  return fapl;
}

// fsync a file (or folder) by name: what is renamed into place must be on the disk first.
void sync_path(const std::string& path) {
  int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

H5File::H5File(const std::string& path, Mode mode) : path_(path) {
  const std::string partial = path + ".partial";
  namespace fs = std::filesystem;
  Silence quiet;
  if (mode == Mode::create || mode == Mode::replace) {
    std::error_code ec;
    fs::remove(partial, ec);
    if (mode == Mode::create) fs::remove(path, ec);
    // Superblock version 2 (format bounds from 1.8): it has no "open for writing" status flags,
    // which a killed writer would leave set and which make HDF5 refuse the file to every later
    // open (reader or writer) until h5clear has run.
    hid_t fapl = access_list();
    file_ = H5Fcreate(partial.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    H5Pclose(fapl);
    if (file_ < 0) fail("cannot create", partial);
    writing_ = true;
  } else if (mode == Mode::append) {
    if (!fs::exists(partial) && fs::exists(path)) fs::rename(path, partial);
    hid_t fapl = access_list();
    file_ = H5Fopen(partial.c_str(), H5F_ACC_RDWR, fapl);
    H5Pclose(fapl);
    if (file_ < 0) {
      // A file with a version-3 superblock (written by earlier hdz) left by a killed run.
      fapl = access_list(true);
      file_ = H5Fopen(partial.c_str(), H5F_ACC_RDWR, fapl);
      H5Pclose(fapl);
      if (file_ >= 0) repaired_ = true;
    }
    if (file_ < 0) fail("cannot reopen", partial);
    writing_ = true;
  } else {
    std::string p = fs::exists(path) ? path : partial;
    hid_t fapl = access_list();
    file_ = H5Fopen(p.c_str(), H5F_ACC_RDONLY, fapl);
    H5Pclose(fapl);
    if (file_ < 0) fail("cannot open", p);
  }
}

H5File::~H5File() {
  // Destruction without close() (an exception, a crash path): leave the .partial name so the
  // file is never mistaken for a complete one.
  if (file_ >= 0) {
    try {
      write_pending();
    } catch (...) {  // best effort on this path: the file stays NAME.partial anyway
    }
    H5Fclose(static_cast<hid_t>(file_));
  }
}

H5File::H5File(H5File&& o) noexcept
    : pending_(std::move(o.pending_)),
      file_(o.file_),
      path_(std::move(o.path_)),
      writing_(o.writing_),
      repaired_(o.repaired_) {
  o.file_ = -1;
  o.pending_.clear();
}
H5File& H5File::operator=(H5File&& o) noexcept {
  if (this != &o) {
    if (file_ >= 0) {
      try {
        write_pending();
      } catch (...) {
      }
      H5Fclose(static_cast<hid_t>(file_));
    }
    pending_ = std::move(o.pending_);
    o.pending_.clear();
    file_ = o.file_;
    path_ = std::move(o.path_);
    writing_ = o.writing_;
    repaired_ = o.repaired_;
    o.file_ = -1;
  }
  return *this;
}

std::int64_t H5File::ensure_group(const std::string& group) {
  hid_t f = static_cast<hid_t>(file_);
  if (group == "/" || group.empty()) return H5Gopen2(f, "/", H5P_DEFAULT);
  if (!link_exists(f, group)) {
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t g = H5Gcreate2(f, group.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT);
    H5Pclose(lcpl);
    if (g < 0) fail("cannot create group", group);
    return g;
  }
  hid_t g = H5Gopen2(f, group.c_str(), H5P_DEFAULT);
  if (g < 0) fail("cannot open group", group);
  return g;
}

namespace {
template <class T>
hid_t mem_type();
template <>
hid_t mem_type<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <>
hid_t mem_type<std::int64_t>() {
  return H5T_NATIVE_INT64;
}

void delete_if_exists(hid_t file, const std::string& path) {
  if (link_exists(file, path)) H5Ldelete(file, path.c_str(), H5P_DEFAULT);
}

template <class T>
void write_fixed(hid_t file, hid_t group, const std::string& leaf, const std::string& path,
                 const std::vector<T>& data, const std::vector<std::uint64_t>& dims) {
  std::vector<hsize_t> d(dims.begin(), dims.end());
  hsize_t n = 1;
  for (auto x : d) n *= x;
  if (n != data.size()) fail("size does not match dims for", path);
  delete_if_exists(file, path);
  hid_t space = H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr);
  hid_t dset = H5Dcreate2(group, leaf.c_str(), mem_type<T>(), space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (dset < 0) fail("cannot create dataset", path);
  if (n > 0 && H5Dwrite(dset, mem_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
    fail("cannot write", path);
  H5Dclose(dset);
  H5Sclose(space);
}
}  // namespace

void H5File::write_array(const std::string& path, const std::vector<double>& data,
                         const std::vector<std::uint64_t>& dims) {
  write_pending();
  auto [parent, leaf] = split_path(path);
  hid_t g = ensure_group(parent);
  write_fixed(static_cast<hid_t>(file_), g, leaf, path, data, dims);
  H5Gclose(g);
}

void H5File::write_array(const std::string& path, const std::vector<std::int64_t>& data,
                         const std::vector<std::uint64_t>& dims) {
  write_pending();
  auto [parent, leaf] = split_path(path);
  hid_t g = ensure_group(parent);
  write_fixed(static_cast<hid_t>(file_), g, leaf, path, data, dims);
  H5Gclose(g);
}

void H5File::write_string(const std::string& path, const std::string& text) {
  auto [parent, leaf] = split_path(path);
  hid_t f = static_cast<hid_t>(file_);
  hid_t g = ensure_group(parent);
  delete_if_exists(f, path);
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, text.empty() ? 1 : text.size());
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t dset = H5Dcreate2(g, leaf.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (dset < 0) fail("cannot create string", path);
  std::string buf = text.empty() ? std::string(1, '\0') : text;
  H5Dwrite(dset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
  H5Dclose(dset);
  H5Sclose(space);
  H5Tclose(type);
  H5Gclose(g);
}

std::string H5File::read_string(const std::string& path) const {
  hid_t dset = H5Dopen2(static_cast<hid_t>(file_), path.c_str(), H5P_DEFAULT);
  if (dset < 0) fail("no dataset", path);
  hid_t type = H5Dget_type(dset);
  size_t n = H5Tget_size(type);
  std::string s(n, '\0');
  H5Dread(dset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.data());
  H5Tclose(type);
  H5Dclose(dset);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

namespace {
void write_attr_raw(hid_t g, const std::string& name, hid_t type, const void* value) {
  if (H5Aexists(g, name.c_str()) > 0) H5Adelete(g, name.c_str());
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(g, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, type, value);
  H5Aclose(a);
  H5Sclose(space);
}
}  // namespace

void H5File::write_attr(const std::string& group, const std::string& name, const std::string& value) {
  hid_t g = ensure_group(group);
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.empty() ? 1 : value.size());
  std::string buf = value.empty() ? std::string(1, '\0') : value;
  write_attr_raw(g, name, type, buf.data());
  H5Tclose(type);
  H5Gclose(g);
}
void H5File::write_attr(const std::string& group, const std::string& name, double value) {
  hid_t g = ensure_group(group);
  write_attr_raw(g, name, H5T_NATIVE_DOUBLE, &value);
  H5Gclose(g);
}
void H5File::write_attr(const std::string& group, const std::string& name, std::int64_t value) {
  hid_t g = ensure_group(group);
  write_attr_raw(g, name, H5T_NATIVE_INT64, &value);
  H5Gclose(g);
}

double H5File::read_attr_double(const std::string& group, const std::string& name) const {
  hid_t a = H5Aopen_by_name(static_cast<hid_t>(file_), group.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) fail("no attribute " + name + " on", group);
  double v = 0;
  H5Aread(a, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(a);
  return v;
}
std::string H5File::read_attr_string(const std::string& group, const std::string& name) const {
  hid_t a = H5Aopen_by_name(static_cast<hid_t>(file_), group.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) fail("no attribute " + name + " on", group);
  hid_t type = H5Aget_type(a);
  size_t n = H5Tget_size(type);
  std::string s(n, '\0');
  H5Aread(a, type, s.data());
  H5Tclose(type);
  H5Aclose(a);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

namespace {
// Open or create an extendible dataset with `cols` columns (0: 1-D).
hid_t open_series(hid_t file, hid_t group, const std::string& leaf, const std::string& path, hsize_t cols) {
  if (link_exists(file, path)) return H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  int rank = cols == 0 ? 1 : 2;
  hsize_t dims[2] = {0, cols}, maxdims[2] = {H5S_UNLIMITED, cols};
  hsize_t chunk[2] = {cols == 0 ? 1024 : std::max<hsize_t>(1, 4096 / cols), cols};
  hid_t space = H5Screate_simple(rank, dims, maxdims);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, rank, chunk);
  hid_t dset = H5Dcreate2(group, leaf.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Pclose(dcpl);
  H5Sclose(space);
  if (dset < 0) fail("cannot create series", path);
  return dset;
}

// Appends n rows (cols values each; cols = 0: a 1-D series, one value per row).
void append_impl(hid_t file, hid_t group, const std::string& leaf, const std::string& path,
                 const double* rows, hsize_t cols, hsize_t n) {
  hid_t dset = open_series(file, group, leaf, path, cols);
  hid_t space = H5Dget_space(dset);
  int rank = H5Sget_simple_extent_ndims(space);
  hsize_t cur[2] = {0, 0};
  H5Sget_simple_extent_dims(space, cur, nullptr);
  H5Sclose(space);
  if ((rank == 1) != (cols == 0) || (rank == 2 && cur[1] != cols)) fail("row shape differs for", path);
  hsize_t next[2] = {cur[0] + n, cols};
  H5Dset_extent(dset, next);
  hid_t fspace = H5Dget_space(dset);
  hsize_t start[2] = {cur[0], 0}, count[2] = {n, cols};
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr);
  hsize_t mcount[1] = {n * (cols == 0 ? 1 : cols)};
  hid_t mspace = H5Screate_simple(1, mcount, nullptr);
  if (H5Dwrite(dset, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, rows) < 0)
    fail("cannot append to", path);
  H5Sclose(mspace);
  H5Sclose(fspace);
  H5Dclose(dset);
}
}  // namespace

// A row's shape is checked when it is appended (against the rows held, or the dataset in the file
// for the first row after a write), so that a mismatch fails at its call, not at a later flush.
H5File::PendingRows& H5File::pending_for(const std::string& path, std::uint64_t cols) {
  auto& p = pending_[path];
  if (p.data.empty() && link_exists(static_cast<hid_t>(file_), path)) {
    hid_t dset = H5Dopen2(static_cast<hid_t>(file_), path.c_str(), H5P_DEFAULT);
    hid_t space = H5Dget_space(dset);
    const int rank = H5Sget_simple_extent_ndims(space);
    hsize_t cur[2] = {0, 0};
    H5Sget_simple_extent_dims(space, cur, nullptr);
    H5Sclose(space);
    H5Dclose(dset);
    if ((rank == 1) != (cols == 0) || (rank == 2 && cur[1] != cols)) fail("row shape differs for", path);
  } else if (!p.data.empty() && p.cols != cols) {
    fail("row shape differs for", path);
  }
  p.cols = cols;
  return p;
}

void H5File::append(const std::string& path, double value) { pending_for(path, 0).data.push_back(value); }

void H5File::append_row(const std::string& path, const std::vector<double>& row) {
  if (row.empty()) fail("empty row for", path);
  auto& p = pending_for(path, row.size());
  p.data.insert(p.data.end(), row.begin(), row.end());
}

void H5File::write_pending() const {
  if (pending_.empty() || file_ < 0) return;
  auto pending = std::move(pending_);
  pending_.clear();
  auto* self = const_cast<H5File*>(this);  // the rows belong to the file's logical content
  for (auto& [path, p] : pending) {
    if (p.data.empty()) continue;
    auto [parent, leaf] = split_path(path);
    hid_t g = self->ensure_group(parent);
    const hsize_t n = p.cols == 0 ? p.data.size() : p.data.size() / p.cols;
    append_impl(static_cast<hid_t>(file_), g, leaf, path, p.data.data(), p.cols, n);
    H5Gclose(g);
  }
}

void H5File::truncate(const std::string& path, std::uint64_t n_rows) {
  write_pending();
  Silence quiet;
  hid_t dset = H5Dopen2(static_cast<hid_t>(file_), path.c_str(), H5P_DEFAULT);
  if (dset < 0) fail("no series", path);
  hid_t space = H5Dget_space(dset);
  hsize_t cur[2] = {0, 0};
  H5Sget_simple_extent_dims(space, cur, nullptr);
  H5Sclose(space);
  if (n_rows < cur[0]) {
    cur[0] = n_rows;
    H5Dset_extent(dset, cur);
  }
  H5Dclose(dset);
}

std::vector<std::uint64_t> H5File::dims(const std::string& path) const {
  write_pending();
  hid_t dset = H5Dopen2(static_cast<hid_t>(file_), path.c_str(), H5P_DEFAULT);
  if (dset < 0) fail("no dataset", path);
  hid_t space = H5Dget_space(dset);
  int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(static_cast<size_t>(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
  H5Sclose(space);
  H5Dclose(dset);
  return {d.begin(), d.end()};
}

std::uint64_t H5File::rows(const std::string& path) const {
  if (!exists(path)) return 0;
  auto d = dims(path);
  return d.empty() ? 1 : d[0];
}

std::vector<std::string> H5File::children(const std::string& group) const {
  write_pending();
  std::vector<std::string> out;
  if (!exists(group)) return out;
  hid_t g = H5Gopen2(static_cast<hid_t>(file_), group.c_str(), H5P_DEFAULT);
  H5G_info_t info;
  H5Gget_info(g, &info);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    ssize_t n = H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    std::string name(static_cast<size_t>(n), '\0');
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), static_cast<size_t>(n) + 1,
                       H5P_DEFAULT);
    out.push_back(name);
  }
  H5Gclose(g);
  return out;
}

bool H5File::is_dataset(const std::string& path) const {
  write_pending();
  if (!exists(path)) return false;
  Silence quiet;
  H5O_info_t info;
#if H5_VERSION_GE(1, 12, 0)
  if (H5Oget_info_by_name3(static_cast<hid_t>(file_), path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0)
    return false;
#else
  if (H5Oget_info_by_name(static_cast<hid_t>(file_), path.c_str(), &info, H5P_DEFAULT) < 0) return false;
#endif
  return info.type == H5O_TYPE_DATASET;
}

bool H5File::exists(const std::string& path) const {
  write_pending();
  return link_exists(static_cast<hid_t>(file_), path);
}

namespace {
template <class T>
std::vector<T> read_all(hid_t file, const std::string& path) {
  hid_t dset = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (dset < 0) fail("no dataset", path);
  hid_t space = H5Dget_space(dset);
  hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<T> out(static_cast<size_t>(n));
  if (n > 0 && H5Dread(dset, mem_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail("cannot read", path);
  H5Sclose(space);
  H5Dclose(dset);
  return out;
}
}  // namespace

std::vector<double> H5File::read_doubles(const std::string& path) const {
  write_pending();
  return read_all<double>(static_cast<hid_t>(file_), path);
}
std::vector<std::int64_t> H5File::read_ints(const std::string& path) const {
  write_pending();
  return read_all<std::int64_t>(static_cast<hid_t>(file_), path);
}

void H5File::flush() {
  write_pending();
  if (file_ >= 0) H5Fflush(static_cast<hid_t>(file_), H5F_SCOPE_GLOBAL);
}

void H5File::sync() {
  flush();
  if (file_ >= 0 && writing_) sync_path(path_ + ".partial");
}

void H5File::close() {
  write_pending();
  if (file_ < 0) return;
  H5Fflush(static_cast<hid_t>(file_), H5F_SCOPE_GLOBAL);
  H5Fclose(static_cast<hid_t>(file_));
  file_ = -1;
  if (writing_) {
    // The whole file on the disk before its name says so, and the rename itself after: a power
    // cut leaves the old file or the new, never a complete name on a half-written file.
    sync_path(path_ + ".partial");
    std::filesystem::rename(path_ + ".partial", path_);
    auto dir = std::filesystem::path(path_).parent_path();
    sync_path(dir.empty() ? "." : dir.string());
    writing_ = false;
  }
}

}  // namespace hdz::io
