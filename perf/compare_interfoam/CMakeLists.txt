# hdz side of the interFoam comparison: the hbDamBreak3D scene as a program.
add_executable(hdz_hbdambreak ${CMAKE_CURRENT_SOURCE_DIR}/hdz_hbdambreak.cpp)
target_link_libraries(hdz_hbdambreak PRIVATE hdz::cfd hdz_warnings)
set_target_properties(hdz_hbdambreak PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/perf)
# Tiny smoke run (a coarse grid, a few steps) so the program never rots.
add_test(NAME hdz_hbdambreak_smoke COMMAND hdz_hbdambreak --nx 16 --ny 2 --nz 6 --steps 3)
set_tests_properties(hdz_hbdambreak_smoke PROPERTIES LABELS perf)
