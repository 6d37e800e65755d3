# hdz side of the interFoam comparison: the hbDamBreak3D scene as a program.
add_executable(hdz_hbdambreak ${CMAKE_CURRENT_SOURCE_DIR}/hdz_hbdambreak.cpp)
target_link_libraries(hdz_hbdambreak PRIVATE hdz::cfd hdz_warnings)
set_target_properties(hdz_hbdambreak PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/perf)
# Tiny smoke run (a coarse grid, a few steps) so the program never rots.
# Checked, not only run (perf/check_smoke.cmake): the column height, the front and the largest
# speed where three steps leave them.
add_test(NAME hdz_hbdambreak_smoke
         COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:hdz_hbdambreak>;--nx;16;--ny;2;--nz;6;--steps;3"
                 "-DCHECKS=column_height=0.6000:1e-3;front=0.400000:1e-5;max_speed=0.0013:0.05"
                 -P ${CMAKE_SOURCE_DIR}/perf/check_smoke.cmake)
set_tests_properties(hdz_hbdambreak_smoke PROPERTIES LABELS perf)
# The slurry-only control of the wet scenes (docs/cfd.md, "Slurry-only control"): a scene's
# channel and slurry without grains, the fluid solver alone.
add_executable(hdz_slurry_channel ${CMAKE_CURRENT_SOURCE_DIR}/hdz_slurry_channel.cpp)
target_link_libraries(hdz_slurry_channel PRIVATE hdz::core hdz_warnings)
set_target_properties(hdz_slurry_channel PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/perf)
# Smoke run on 5 cm cells, three exchanges: the column and the front where they leave them.
add_test(NAME hdz_slurry_channel_smoke
         COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:hdz_slurry_channel>;--set;fluid.cell_size=0.05;--end;0.009;--every;1"
                 "-DCHECKS=column_height=0.5500:1e-3;front=0.400009:1e-4"
                 -P ${CMAKE_SOURCE_DIR}/perf/check_smoke.cmake)
set_tests_properties(hdz_slurry_channel_smoke PROPERTIES LABELS perf)
if(HDZ_ENABLE_MPI)
  target_link_libraries(hdz_hbdambreak PRIVATE hdz::parallel)  # decomposed under mpirun
  # The smoke run on 2 ranks: the same figures (the grid's slabs 8 cells each).
  add_test(NAME hdz_hbdambreak_smoke_np2
           COMMAND ${CMAKE_COMMAND}
                   "-DCMD=${MPIEXEC_EXECUTABLE};-np;2;--oversubscribe;--bind-to;none;$<TARGET_FILE:hdz_hbdambreak>;--nx;16;--ny;2;--nz;6;--steps;3"
                   "-DCHECKS=column_height=0.6000:1e-3;front=0.400000:1e-5;max_speed=0.0013:0.05"
                   -P ${CMAKE_SOURCE_DIR}/perf/check_smoke.cmake)
  set_tests_properties(hdz_hbdambreak_smoke_np2 PROPERTIES LABELS perf
                       ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
endif()
