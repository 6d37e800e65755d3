hdz_add_test_suite(test_analysis LIBS hdz::analysis
  SOURCES test_temperature.cpp test_zonation.cpp test_fabric.cpp test_sigmoid.cpp test_flow_energy.cpp test_tracers_time.cpp
          test_output.cpp test_derived.cpp test_front.cpp)
# The output test runs scripts/hdz_plot.py on the file it writes.
target_compile_definitions(test_analysis PRIVATE HDZ_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
