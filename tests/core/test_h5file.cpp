// HDF5 layer: arrays, extendible series, truncation on resume, and the .partial convention.
#include <gtest/gtest.h>

#include <filesystem>

#include "src/io/h5file.hpp"

using hdz::io::H5File;
namespace fs = std::filesystem;

TEST(H5File, PartialUntilClosed) {
  auto path = (fs::temp_directory_path() / "hdz_test_partial.h5").string();
  {
    H5File f(path, H5File::Mode::create);
    f.append("/timeseries/time", 0.5);
    f.flush();
    EXPECT_TRUE(fs::exists(path + ".partial"));
    EXPECT_FALSE(fs::exists(path));
    // destroyed without close(): an interrupted file keeps its .partial name
  }
  EXPECT_TRUE(fs::exists(path + ".partial"));
  EXPECT_FALSE(fs::exists(path));
  {
    H5File f(path, H5File::Mode::append);
    f.append("/timeseries/time", 1.5);
    f.close();
  }
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));
  H5File r(path, H5File::Mode::read);
  EXPECT_EQ(r.read_doubles("/timeseries/time"), (std::vector<double>{0.5, 1.5}));
  fs::remove(path);
}

TEST(H5File, ArraysRowsAttributesAndStrings) {
  auto path = (fs::temp_directory_path() / "hdz_test_arrays.h5").string();
  {
    H5File f(path, H5File::Mode::create);
    f.write_array("/fields/10/T_s", std::vector<double>{1, 2, 3, 4, 5, 6}, {2, 3});
    f.write_array("/ids", std::vector<std::int64_t>{7, 8}, {2});
    for (int i = 0; i < 5; ++i) f.append_row("/timeseries/xi_c", {double(i), double(2 * i), 1.0});
    f.write_attr("/", "version", std::string("x.y"));
    f.write_attr("/run", "dt", 5e-7);
    f.write_string("/scene/source", "[dem]\ntimestep = 1\n");
    EXPECT_THROW(f.append_row("/timeseries/xi_c", {1.0}), std::runtime_error);
    f.close();
  }
  H5File r(path, H5File::Mode::read);
  EXPECT_EQ(r.dims("/fields/10/T_s"), (std::vector<std::uint64_t>{2, 3}));
  EXPECT_EQ(r.read_doubles("/fields/10/T_s")[5], 6.0);
  EXPECT_EQ(r.read_ints("/ids")[1], 8);
  EXPECT_EQ(r.rows("/timeseries/xi_c"), 5u);
  EXPECT_EQ(r.read_doubles("/timeseries/xi_c")[3 * 4 + 1], 8.0);
  EXPECT_EQ(r.read_attr_string("/", "version"), "x.y");
  EXPECT_EQ(r.read_attr_double("/run", "dt"), 5e-7);
  EXPECT_EQ(r.read_string("/scene/source"), "[dem]\ntimestep = 1\n");
  EXPECT_FALSE(r.exists("/fields/20"));
  fs::remove(path);
}

TEST(H5File, TruncateDropsRowsPastACheckpoint) {
  auto path = (fs::temp_directory_path() / "hdz_test_trunc.h5").string();
  H5File f(path, H5File::Mode::create);
  for (int i = 0; i < 10; ++i) f.append("/timeseries/time", i);
  f.truncate("/timeseries/time", 4);
  f.append("/timeseries/time", 99);
  EXPECT_EQ(f.read_doubles("/timeseries/time"), (std::vector<double>{0, 1, 2, 3, 99}));
  f.close();
  fs::remove(path);
}

TEST(H5File, AppendedRowsAreHeldUntilTheNextFlushAndNeverLost) {
  // Rows are written together at a flush (one extent change per series): the writing handle sees
  // them at once, another reader from the flush on; a destruction without close() (an exception
  // path) still writes them; a row of the wrong shape fails at its append, also after a flush.
  auto path = (fs::temp_directory_path() / "hdz_test_pending.h5").string();
  {
    H5File f(path, H5File::Mode::create);
    f.append("/timeseries/time", 0.0);
    f.append_row("/timeseries/xi_c", {1.0, 2.0});
    f.flush();
    for (int i = 1; i < 4; ++i) {
      f.append("/timeseries/time", i);
      f.append_row("/timeseries/xi_c", {1.0 + i, 2.0 + i});
    }
    {
      H5File other(path + ".partial", H5File::Mode::read);  // a live reader of the growing file
      EXPECT_EQ(other.rows("/timeseries/time"), 1u);
    }
    EXPECT_EQ(f.rows("/timeseries/time"), 4u);  // the writer's own view includes the held rows
    EXPECT_EQ(f.read_doubles("/timeseries/xi_c"), (std::vector<double>{1, 2, 2, 3, 3, 4, 4, 5}));
    f.flush();
    {
      H5File other(path + ".partial", H5File::Mode::read);
      EXPECT_EQ(other.rows("/timeseries/time"), 4u);
    }
    EXPECT_THROW(f.append_row("/timeseries/xi_c", {1.0}), std::runtime_error);
    EXPECT_THROW(f.append_row("/timeseries/time", {1.0, 2.0}), std::runtime_error);
    f.append("/timeseries/time", 4.0);  // not flushed: written by the destructor
  }
  H5File r(path + ".partial", H5File::Mode::read);
  EXPECT_EQ(r.read_doubles("/timeseries/time"), (std::vector<double>{0, 1, 2, 3, 4}));
  fs::remove(path + ".partial");
}
