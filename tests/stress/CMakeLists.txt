# Hard cases, the fast versions (each well under 20 s at two threads); scripts/stress_long.sh runs
# the long ones (HDZ_STRESS_SCALE) and docs/stress.md gives their results.
hdz_add_test_suite(test_stress LIBS hdz::run SOURCES test_stress.cpp)
# The LIGGGHTS comparison's fixture (a hold-start state of the CDT pile, README there).
target_compile_definitions(test_stress PRIVATE HDZ_STRESS_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
