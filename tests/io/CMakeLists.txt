# Tests of the io component: grain import from LIGGGHTS/LAMMPS data and dump files and CSV. They
# link hdz::dem (which brings hdz::io) for the copy of an imported table into the DEM's storage.
hdz_add_test_suite(test_io LIBS hdz::dem SOURCES test_grain_import.cpp test_fuzz.cpp)
# Small reference files with known content live next to the tests: data/known.data, .dump and .csv
# were written by hand in the layouts of LIGGGHTS 3.8 write_data, a LIGGGHTS custom dump and hdz's
# CSV (not written by LIGGGHTS itself), all holding the same four grains. The seeded fuzz test
# (test_fuzz.cpp) mutates them and the scenes in inputs/.
target_compile_definitions(test_io PRIVATE HDZ_IO_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                           HDZ_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
