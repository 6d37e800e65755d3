hdz_add_test_suite(test_run LIBS hdz::run SOURCES test_simulation.cpp test_blowup.cpp)
target_compile_definitions(test_run PRIVATE HDZ_DRIVER_PATH="$<TARGET_FILE:hdz_driver>")
add_dependencies(test_run hdz_driver)
target_compile_definitions(test_run PRIVATE HDZ_IO_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/io/data")
