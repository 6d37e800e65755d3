# hdz side of the LIGGGHTS comparison: the dam-break scene of the LIGGGHTS anchor (in.dambreak).
add_executable(hdz_dambreak hdz_dambreak.cpp)
target_link_libraries(hdz_dambreak PRIVATE hdz::dem hdz_warnings)
if(HDZ_ENABLE_MPI)
  target_link_libraries(hdz_dambreak PRIVATE hdz::parallel)  # decomposed under mpirun
endif()
set_target_properties(hdz_dambreak PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/perf)
# Tiny smoke run (a 10 x 6 x 10 lattice, 200 steps) so the program never rots.
# The smoke runs check what they compute (perf/check_smoke.cmake): the grain count kept, the
# energies finite and at the values printed at 1 and 2 threads (identical there).
add_test(NAME hdz_dambreak_smoke
         COMMAND ${CMAKE_COMMAND} "-DCMD=$<TARGET_FILE:hdz_dambreak>;--nsettle;100;--nmeasure;100;--lattice;10;6;10"
                 "-DCHECKS=grains=600:0;ke=1.730118e-07:1e-5;rke=1.114794e-10:1e-5;contacts=856:0"
                 -P ${CMAKE_SOURCE_DIR}/perf/check_smoke.cmake)
set_tests_properties(hdz_dambreak_smoke PROPERTIES LABELS perf)
# The same smoke run decomposed over 2 and 3 ranks: the same energies to 1e-9 and the same counts
# (the values agree to all 13 digits printed at 1, 2 and 3 ranks and at 1 and 2 threads).
if(HDZ_ENABLE_MPI)
  foreach(np 2 3)
    add_test(NAME hdz_dambreak_smoke_np${np}
             COMMAND ${CMAKE_COMMAND}
                     "-DCMD=${MPIEXEC_EXECUTABLE};${MPIEXEC_NUMPROC_FLAG};${np};--oversubscribe;--bind-to;none;$<TARGET_FILE:hdz_dambreak>;--nsettle;100;--nmeasure;100;--lattice;10;6;10"
                     "-DCHECKS=grains=600:0;ke=1.730117690877e-07:1e-9;rke=1.114793527757e-10:1e-9;contacts=856:0;ranks=${np}:0"
                     -P ${CMAKE_SOURCE_DIR}/perf/check_smoke.cmake)
    set_tests_properties(hdz_dambreak_smoke_np${np} PROPERTIES LABELS perf
                         ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1;OMP_PROC_BIND=false")
  endforeach()
endif()

# Second comparison: both codes start from one LIGGGHTS data file of a random, moving,
# polydisperse packing (gen_imported writes it, in.imported and hdz_imported read it).
add_executable(gen_imported gen_imported.cpp)
target_link_libraries(gen_imported PRIVATE hdz::io hdz_warnings)
set_target_properties(gen_imported PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/perf)
add_executable(hdz_imported hdz_imported.cpp)
target_link_libraries(hdz_imported PRIVATE hdz::dem hdz::io hdz_warnings)
set_target_properties(hdz_imported PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/perf)
# Tiny smoke run (300 grains, 50 steps): generate, then import and run, so neither program rots.
add_test(NAME gen_imported_smoke
         COMMAND gen_imported --n 300 --seed 7 --out ${CMAKE_CURRENT_BINARY_DIR}/imported_smoke.data)
add_test(NAME hdz_imported_smoke
         COMMAND ${CMAKE_COMMAND}
                 "-DCMD=$<TARGET_FILE:hdz_imported>;--data;${CMAKE_CURRENT_BINARY_DIR}/imported_smoke.data;--nsteps;50"
                 "-DCHECKS=grains=300:0;ke0=1.53714554e-01:1e-8;ke=1.53711932e-01:1e-7;rke=5.07504615e-03:1e-7"
                 -P ${CMAKE_SOURCE_DIR}/perf/check_smoke.cmake)
set_tests_properties(gen_imported_smoke PROPERTIES LABELS perf FIXTURES_SETUP imported_smoke_data)
set_tests_properties(hdz_imported_smoke PROPERTIES LABELS perf FIXTURES_REQUIRED imported_smoke_data)

# Settled-pile comparison (run_pile.sh, in.pile): the hard case's pile settled and held by hdz,
# its states written for LIGGGHTS' read_data, and a state read back and held.
add_executable(hdz_pile hdz_pile.cpp)
target_link_libraries(hdz_pile PRIVATE hdz::dem hdz::io hdz_warnings)
set_target_properties(hdz_pile PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/perf)
