# hdz side of the LIGGGHTS comparison: the dam-break scene of the LIGGGHTS anchor (in.dambreak).
add_executable(hdz_dambreak hdz_dambreak.cpp)
target_link_libraries(hdz_dambreak PRIVATE hdz::dem hdz_warnings)
set_target_properties(hdz_dambreak PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/perf)
# Tiny smoke run (a 10 x 6 x 10 lattice, 200 steps) so the program never rots.
add_test(NAME hdz_dambreak_smoke COMMAND hdz_dambreak --nsettle 100 --nmeasure 100 --lattice 10 6 10)
set_tests_properties(hdz_dambreak_smoke PROPERTIES LABELS perf)
